//! The `[[cable]]` tables: numbering, each cable's properties and sensors, and the
//! checks that involve several cables.

use super::Error;
use super::anchor::frame_anchor;
use super::checker::{Checker, show};
use super::limits::*;
use super::schema::CableFile;
use crate::cable::FrameAnchor;
use crate::robot::{Cable, CableSensors, Encoder, Laser, LoadCell, SwivelEncoder};
use std::ops::Range;
use toml::Spanned;

/// Distance below which two points count as the same (m). Assumed: far below any
/// manufacturing tolerance of a frame or platform.
pub const SAME_POINT: f64 = 1e-9;

/// The validated cables with where their tables are, for checks across cables.
pub(super) struct CheckedCables {
    /// Cables in index order.
    pub cables: Vec<Cable>,
    /// Span of each cable's `index` (same order).
    pub index_spans: Vec<Range<usize>>,
    /// Span of each cable's `platform_anchor` (same order).
    pub platform_anchor_spans: Vec<Range<usize>>,
}

/// Validates every cable table: indices `1..n` without gaps or repeats, then each
/// cable, then the checks across cables.
pub(super) fn cables(
    raw: Spanned<Vec<CableFile>>,
    ck: &Checker<'_>,
) -> Result<CheckedCables, Error> {
    let cables_span = raw.span();
    let mut cables_raw = raw.into_inner();
    if cables_raw.is_empty() {
        return Err(ck.err(
            cables_span,
            "cable",
            "the robot has no cables".into(),
            "add [[cable]] tables",
        ));
    }
    let n = cables_raw.len();
    for c in &cables_raw {
        let ix = *c.index.get_ref();
        if ix < 1 || ix as usize > n {
            return Err(ck.err(
                c.index.span(),
                "cable.index",
                format!("index {ix} is outside 1..={n}"),
                &format!("number the {n} cables 1 to {n} without gaps"),
            ));
        }
    }
    cables_raw.sort_by_key(|c| *c.index.get_ref());
    for w in cables_raw.windows(2) {
        if w[0].index.get_ref() == w[1].index.get_ref() {
            return Err(ck.err(
                w[1].index.span(),
                "cable.index",
                format!("cable index {} is used twice", w[1].index.get_ref()),
                &format!("number the {n} cables 1 to {n}, each once"),
            ));
        }
    }
    let index_spans = cables_raw.iter().map(|c| c.index.span()).collect();
    let platform_anchor_spans = cables_raw
        .iter()
        .map(|c| c.platform_anchor.span())
        .collect();
    let cables = cables_raw
        .into_iter()
        .map(|c| cable(c, ck))
        .collect::<Result<Vec<_>, _>>()?;
    let out = CheckedCables {
        cables,
        index_spans,
        platform_anchor_spans,
    };
    no_duplicate(&out, ck)?;
    platform_anchors_spread(&out, ck)?;
    Ok(out)
}

/// One cable table.
fn cable(c: CableFile, ck: &Checker<'_>) -> Result<Cable, Error> {
    let ix = *c.index.get_ref() as usize;
    let key = |k: &str| format!("cable[{ix}].{k}");
    let anchor = frame_anchor(c.anchor.get_ref(), ix, ck)?;
    let platform_anchor = ck.point(&c.platform_anchor, &key("platform_anchor"))?;
    let stiffness = ck.positive_at_most(
        &c.stiffness,
        &key("stiffness"),
        "N (axial stiffness EA)",
        MAX_STIFFNESS,
        "N",
    )?;
    let weight_per_length = ck.non_negative_at_most(
        &c.weight_per_length,
        &key("weight_per_length"),
        "N/m",
        MAX_WEIGHT_PER_LENGTH,
        "N/m",
    )?;
    let tension_min =
        ck.non_negative_at_most(&c.tension_min, &key("tension_min"), "N", MAX_TENSION, "N")?;
    let tension_max =
        ck.positive_at_most(&c.tension_max, &key("tension_max"), "N", MAX_TENSION, "N")?;
    if tension_max <= tension_min {
        return Err(ck.err(
            c.tension_max.span(),
            &key("tension_max"),
            format!("tension_max = {tension_max} N is not above tension_min = {tension_min} N"),
            "give tension_min < tension_max",
        ));
    }
    let sensors = sensors(&c, &anchor, ix, ck)?;
    Ok(Cable {
        index: ix,
        anchor,
        platform_anchor,
        stiffness,
        weight_per_length,
        tension_min,
        tension_max,
        sensors,
    })
}

/// The sensors fitted to cable `ix`.
fn sensors(
    c: &CableFile,
    anchor: &FrameAnchor,
    ix: usize,
    ck: &Checker<'_>,
) -> Result<CableSensors, Error> {
    let key = |k: &str| format!("cable[{ix}].{k}");
    let mut sensors = CableSensors::default();
    if let Some(e) = &c.encoder {
        let ratio = ck.positive_at_most(
            &e.ratio,
            &key("encoder.ratio"),
            "m per count",
            MAX_ENCODER_RATIO,
            "m per count",
        )?;
        let sign = ck.finite(&e.sign, &key("encoder.sign"))?;
        if sign != 1.0 && sign != -1.0 {
            return Err(ck.err(
                e.sign.span(),
                &key("encoder.sign"),
                format!("sign must be 1 or -1, got {sign}"),
                "give 1 if counts grow as the cable pays out, else -1",
            ));
        }
        let zero = ck.finite_at_most(&e.zero, &key("encoder.zero"), MAX_COORDINATE, "m")?;
        sensors.encoder = Some(Encoder { ratio, sign, zero });
    }
    if let Some(s) = &c.swivel_encoder {
        if matches!(anchor, FrameAnchor::Point(_)) {
            return Err(ck.err(
                s.span(),
                &key("swivel_encoder"),
                "a point anchor has no swivel axis to measure".into(),
                "remove swivel_encoder or make the anchor a swivel_pulley",
            ));
        }
        let resolution = ck.positive_at_most(
            &s.get_ref().resolution,
            &key("swivel_encoder.resolution"),
            "rad",
            MAX_SWIVEL_RESOLUTION,
            "rad",
        )?;
        sensors.swivel_encoder = Some(SwivelEncoder { resolution });
    }
    if let Some(l) = &c.load_cell {
        sensors.load_cell = Some(LoadCell {
            accuracy: ck.non_negative_at_most(
                &l.accuracy,
                &key("load_cell.accuracy"),
                "N",
                MAX_TENSION,
                "N",
            )?,
        });
    }
    if let Some(l) = &c.laser {
        sensors.laser = Some(Laser {
            offset: ck.finite_at_most(&l.offset, &key("laser.offset"), MAX_COORDINATE, "m")?,
            repeatability: ck.non_negative_at_most(
                &l.repeatability,
                &key("laser.repeatability"),
                "m",
                MAX_LENGTH_ERROR,
                "m",
            )?,
            accuracy: ck.non_negative_at_most(
                &l.accuracy,
                &key("laser.accuracy"),
                "m",
                MAX_LENGTH_ERROR,
                "m",
            )?,
            period: ck.positive_at_most(&l.period, &key("laser.period"), "s", MAX_PERIOD, "s")?,
        });
    }
    Ok(sensors)
}

/// Two cables between the same pair of points are one cable described twice (a
/// copy-paste slip): they would make the length Jacobian rank-deficient. The first
/// such pair, as (earlier, later) positions in `cables`.
pub(crate) fn duplicate_cables(cables: &[Cable]) -> Option<(usize, usize)> {
    (0..cables.len()).find_map(|b| {
        let cb = &cables[b];
        (0..b)
            .find(|&a| {
                let ca = &cables[a];
                (ca.anchor.entry_point() - cb.anchor.entry_point()).norm() < SAME_POINT
                    && (ca.platform_anchor - cb.platform_anchor).norm() < SAME_POINT
            })
            .map(|a| (a, b))
    })
}

/// The message of a duplicate pair found by [`duplicate_cables`].
pub(crate) fn duplicate_message(ca: &Cable, cb: &Cable) -> String {
    format!(
        "cable {} runs between the same frame and platform anchors as cable {}",
        cb.index, ca.index
    )
}

fn no_duplicate(c: &CheckedCables, ck: &Checker<'_>) -> Result<(), Error> {
    if let Some((a, b)) = duplicate_cables(&c.cables) {
        return Err(ck.err(
            c.index_spans[b].clone(),
            &format!("cable[{}]", c.cables[b].index),
            duplicate_message(&c.cables[a], &c.cables[b]),
            "give each cable its own frame or platform anchor, or remove the duplicate",
        ));
    }
    Ok(())
}

/// With all platform anchors at one point, turning the platform about the axis through
/// that point and its centre of gravity changes neither a cable length nor the
/// potential energy: the stiffness is zero in that direction (usually yaw) at every
/// pose, so no pose can be estimated or simulated (`docs/robots.md`).
pub(crate) fn platform_anchors_coincide(cables: &[Cable]) -> bool {
    cables.len() >= 2
        && cables
            .iter()
            .all(|cb| (cb.platform_anchor - cables[0].platform_anchor).norm() < SAME_POINT)
}

/// The message of coinciding platform anchors found by [`platform_anchors_coincide`].
pub(crate) fn coincide_message(cables: &[Cable]) -> String {
    let p = cables[0]
        .platform_anchor
        .iter()
        .map(|v| show(*v))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "all {} platform anchors coincide at [{p}]: turning the platform about that point changes no cable length, so the cables cannot hold its orientation (zero stiffness, the robot is singular at every pose)",
        cables.len()
    )
}

fn platform_anchors_spread(c: &CheckedCables, ck: &Checker<'_>) -> Result<(), Error> {
    if platform_anchors_coincide(&c.cables) {
        let n = c.cables.len();
        return Err(ck.err(
            c.platform_anchor_spans[n - 1].clone(),
            &format!("cable[{n}].platform_anchor"),
            coincide_message(&c.cables),
            "spread the platform anchors over the platform (to hold all six coordinates, at least three points not on one line; docs/robots.md)",
        ));
    }
    Ok(())
}
