//! A cable's frame anchor: a point, or a swivel pulley with its orthonormal frame.

use super::checker::Checker;
use super::limits::MAX_PULLEY_RADIUS;
use super::schema::{AnchorFile, SArr};
use super::{Error, FRAME_TOLERANCE};
use crate::cable::{FrameAnchor, PointAnchor, SwivelPulley};

/// Validates the anchor table `a` of cable `ix`.
pub(super) fn frame_anchor(
    a: &AnchorFile,
    ix: usize,
    ck: &Checker<'_>,
) -> Result<FrameAnchor, Error> {
    let key = |k: &str| format!("cable[{ix}].{k}");
    let need = |v: &Option<SArr>, nm: &str| required(a, ix, ck, v, nm);
    match a.kind.get_ref().as_str() {
        "point" => {
            for (v, nm) in [(&a.d, "d"), (&a.i, "i"), (&a.j, "j"), (&a.k, "k")] {
                if let Some(v) = v {
                    return Err(ck.err(
                        v.span(),
                        &key(&format!("anchor.{nm}")),
                        format!("`{nm}` belongs to a swivel_pulley, not a point anchor"),
                        "remove it, or set type = \"swivel_pulley\"",
                    ));
                }
            }
            if let Some(r) = &a.r {
                return Err(ck.err(
                    r.span(),
                    &key("anchor.r"),
                    "a point anchor has no radius".into(),
                    "remove r, or set type = \"swivel_pulley\"",
                ));
            }
            Ok(FrameAnchor::Point(PointAnchor {
                position: ck.point(&need(&a.position, "position")?, &key("anchor.position"))?,
            }))
        }
        "swivel_pulley" => swivel_pulley(a, ix, ck).map(FrameAnchor::SwivelPulley),
        other => Err(ck.err(
            a.kind.span(),
            &key("anchor.type"),
            format!("unknown anchor type `{other}`"),
            "use type = \"swivel_pulley\" or type = \"point\"",
        )),
    }
}

/// The anchor key `nm` that the anchor's `type` requires, or the error naming it.
fn required(
    a: &AnchorFile,
    ix: usize,
    ck: &Checker<'_>,
    v: &Option<SArr>,
    nm: &str,
) -> Result<SArr, Error> {
    v.clone().ok_or_else(|| {
        ck.err(
            a.kind.span(),
            &format!("cable[{ix}].anchor"),
            format!("a {} anchor needs `{nm}`", a.kind.get_ref()),
            &format!("add `{nm}` to the anchor table"),
        )
    })
}

/// The swivel pulley of cable `ix`: entry point `d`, frame `(i, j, k)`, radius `r`.
fn swivel_pulley(a: &AnchorFile, ix: usize, ck: &Checker<'_>) -> Result<SwivelPulley, Error> {
    let key = |k: &str| format!("cable[{ix}].{k}");
    let need = |v: &Option<SArr>, nm: &str| required(a, ix, ck, v, nm);
    if let Some(v) = &a.position {
        return Err(ck.err(
            v.span(),
            &key("anchor.position"),
            "a swivel_pulley is placed by `d`, not `position`".into(),
            "rename position to d",
        ));
    }
    let (d, i, j, k) = (
        need(&a.d, "d")?,
        need(&a.i, "i")?,
        need(&a.j, "j")?,
        need(&a.k, "k")?,
    );
    let r = a.r.clone().ok_or_else(|| {
        ck.err(
            a.kind.span(),
            &key("anchor"),
            "a swivel_pulley anchor needs `r`".into(),
            "add the pulley radius r (m)",
        )
    })?;
    let dv = ck.point(&d, &key("anchor.d"))?;
    let iv = ck.vec3(&i, &key("anchor.i"))?;
    let jv = ck.vec3(&j, &key("anchor.j"))?;
    let kv = ck.vec3(&k, &key("anchor.k"))?;
    let rv = ck.positive_at_most(
        &r,
        &key("anchor.r"),
        "m (the pulley radius to the cable's centre line)",
        MAX_PULLEY_RADIUS,
        "m",
    )?;
    for (v, s, nm) in [(&iv, &i, "i"), (&jv, &j, "j"), (&kv, &k, "k")] {
        if (v.norm() - 1.0).abs() > FRAME_TOLERANCE {
            return Err(ck.err(
                s.span(),
                &key(&format!("anchor.{nm}")),
                format!(
                    "the swivel frame is not orthonormal: |{nm}| = {:.9}",
                    v.norm()
                ),
                "give unit vectors i, j, k, mutually orthogonal, with i x j = k",
            ));
        }
    }
    for (x, y, s, nm) in [
        (&iv, &jv, &j, "i.j"),
        (&iv, &kv, &k, "i.k"),
        (&jv, &kv, &k, "j.k"),
    ] {
        if x.dot(y).abs() > FRAME_TOLERANCE {
            return Err(ck.err(
                s.span(),
                &key("anchor"),
                format!(
                    "the swivel frame is not orthonormal: {nm} = {:.3e}",
                    x.dot(y)
                ),
                "give unit vectors i, j, k, mutually orthogonal, with i x j = k",
            ));
        }
    }
    if iv.cross(&jv).dot(&kv) < 0.0 {
        return Err(ck.err(
            k.span(),
            &key("anchor.k"),
            "the swivel frame is left-handed (i x j = -k)".into(),
            "flip k (or swap i and j) so that i x j = k",
        ));
    }
    Ok(SwivelPulley {
        d: dv,
        i: iv,
        j: jv,
        k: kv,
        r: rv,
    })
}
