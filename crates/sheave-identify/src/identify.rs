//! Error samples at the ground-truth pose (the tension-aware paper's Eq. 11) and the
//! identification of every channel's error models.

use crate::fit::{Bins, Fit, bin_peaks, fit_inverse, fit_linear, fit_polynomial, kde_weights};
use serde::Serialize;
use sheave_estimate::Dataset;
use sheave_estimate::channel::{
    AhrsPitch, AhrsRoll, AhrsYaw, Builtin, CableLength, Channel, EvalContext, LaserLength,
    ResidualKind, SwivelAngle,
};
use sheave_estimate::channel_set::PLAUSIBLE_ERROR;
use sheave_estimate::error_model::{Constant, ErrorModel, Inverse, Linear, Polynomial};
use sheave_model::{Error, Location, Signal};
use sheave_model::{PoseVector, Robot, wrap_angle};
use std::sync::Arc;

/// What a channel measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Encoder cable length (m).
    CableLength,
    /// Swivel angle (rad).
    SwivelAngle,
    /// AHRS roll, pitch or yaw (rad), axis 0..3.
    Ahrs(usize),
    /// Laser cable length (m), the DCLM paper's direct measurement.
    Laser,
    /// A channel a program defines (its own unit).
    User,
}

impl Quantity {
    /// The channel type name of the error-model files.
    pub fn channel_type(self) -> &'static str {
        match self {
            Quantity::CableLength => "cable_length",
            Quantity::SwivelAngle => "swivel_angle",
            Quantity::Ahrs(0) => "ahrs_roll",
            Quantity::Ahrs(1) => "ahrs_pitch",
            Quantity::Ahrs(_) => "ahrs_yaw",
            Quantity::Laser => "laser_length",
            Quantity::User => "user",
        }
    }

    /// SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::CableLength | Quantity::Laser => "m",
            Quantity::User => "(channel unit)",
            _ => "rad",
        }
    }

    /// The quantity of a channel, from its built-in kind.
    pub fn of(channel: &dyn Channel, robot: &Robot) -> (Quantity, Option<usize>) {
        match channel.builtin(robot) {
            Some(Builtin::CableLength(c)) => (Quantity::CableLength, Some(c)),
            Some(Builtin::SwivelAngle(c)) => (Quantity::SwivelAngle, Some(c)),
            Some(Builtin::Laser(c, _)) => (Quantity::Laser, Some(c)),
            Some(Builtin::Ahrs(a)) => (Quantity::Ahrs(a), None),
            None => (Quantity::User, None),
        }
    }
}

/// Error samples of one channel: `z - h(zeta_gt)` and the cable's tension.
#[derive(Clone, Debug, Serialize)]
pub struct ErrorSamples {
    /// Channel label (`l_1`, `sigma_2`, `roll`, ...).
    pub label: String,
    /// Cable (1-based) for cable channels.
    pub cable: Option<usize>,
    /// What is measured.
    pub quantity: Quantity,
    /// The estimator channel the samples are of (its prediction gave `h`).
    #[serde(skip)]
    pub channel: Arc<dyn Channel>,
    /// Signed errors `z - h(zeta_gt)` (wrapped for angles).
    pub signed: Vec<f64>,
    /// Tensions (N); empty for channels without a tension (the AHRS).
    pub tau: Vec<f64>,
}

/// The channels `fit-errors` identifies in a dataset: per cable its length `l_<i>`,
/// swivel angle `sigma_<i>` and laser length `laser_<i>` where those columns exist,
/// then the AHRS angles. A column whose channel the robot cannot have (a swivel angle
/// of a point anchor, a laser without `[cable.laser]`) is an error naming it.
pub fn dataset_channels(robot: &Robot, data: &Dataset) -> Result<Vec<Box<dyn Channel>>, Error> {
    let mut out: Vec<Box<dyn Channel>> = Vec::new();
    for c in robot.cables() {
        let cable = c.index;
        let candidates: [Box<dyn Channel>; 3] = [
            Box::new(CableLength { cable }),
            Box::new(SwivelAngle { cable }),
            Box::new(LaserLength {
                cable,
                offset: None,
            }),
        ];
        out.extend(
            candidates
                .into_iter()
                .filter(|ch| data.column(&ch.measurement_column()).is_some()),
        );
    }
    let ahrs: [Box<dyn Channel>; 3] = [
        Box::new(AhrsRoll {}),
        Box::new(AhrsPitch {}),
        Box::new(AhrsYaw {}),
    ];
    out.extend(
        ahrs.into_iter()
            .filter(|ch| data.column(&ch.measurement_column()).is_some()),
    );
    for ch in &out {
        if let Err(e) = ch.check(robot) {
            // The channel's check says what the robot lacks and how to fix it; the
            // dataset's column is where the channel came from.
            let col = ch.measurement_column();
            return Err(e.at(Location::table(data.source(), 1, None, Some(col))));
        }
    }
    Ok(out)
}

/// Computes the error samples of every cable-length, swivel-angle, laser and AHRS
/// channel whose columns are in `rows` of the dataset ([`dataset_channels`]). Needs
/// `gt_*`; a cable channel needs its `tau_<i>`. Every empty or unusable cell is an
/// error naming row and column.
pub fn error_samples(
    robot: &Robot,
    data: &Dataset,
    rows: &[usize],
) -> Result<Vec<ErrorSamples>, Error> {
    channel_error_samples(robot, data, rows, dataset_channels(robot, data)?)
}

/// The error samples (the tension-aware paper's Eq. 11) of the given channels in
/// `rows` of the dataset: `z - h(zeta_gt)`, `h` each channel's own prediction
/// (`Channel::predict`) at the ground-truth pose, so built-in, laser and a program's
/// channels are identified alike. A channel with a tension column needs it.
pub fn channel_error_samples(
    robot: &Robot,
    data: &Dataset,
    rows: &[usize],
    channels: Vec<Box<dyn Channel>>,
) -> Result<Vec<ErrorSamples>, Error> {
    let gt = data.pose_columns(Signal::Truth).ok_or_else(|| {
        data.missing_column(
            &Signal::Truth(0).column(),
            "error identification (Eq. 11 needs the ground-truth pose gt_x ... gt_yaw)",
        )
    })?;
    let mut out = Vec::new();
    let mut cols = Vec::new();
    for ch in channels {
        let name = ch.label();
        let mcol = ch.measurement_column();
        let col = data
            .column(&mcol)
            .ok_or_else(|| data.missing_column(&mcol, &format!("the error samples of `{name}`")))?;
        let tcol = match ch.aux_column() {
            Some(tc) => Some(data.column(&tc).ok_or_else(|| {
                data.missing_column(&tc, &format!("the error samples of `{name}`"))
            })?),
            None => None,
        };
        let (quantity, cable) = Quantity::of(ch.as_ref(), robot);
        cols.push((col, tcol, ch.residual_kind()));
        out.push(ErrorSamples {
            label: name,
            cable,
            quantity,
            channel: Arc::from(ch),
            signed: Vec::new(),
            tau: Vec::new(),
        });
    }
    let mut cache = vec![None; robot.cable_count()];
    for &row in rows {
        let gv = PoseVector::from_fn(|k, _| data.value(row, gt[k]));
        if let Some(k) = (0..6).find(|&k| gv[k].is_nan()) {
            return Err(data.error_at(
                row,
                Some(gt[k]),
                "the ground-truth cell is empty".into(),
                "fill it, or leave this row out of the identification data",
            ));
        }
        let mut ctx = EvalContext::new(robot, &gv, &mut cache);
        for ((col, tcol, kind), s) in cols.iter().zip(out.iter_mut()) {
            let z = data.value(row, *col);
            if z.is_nan() {
                return Err(data.error_at(
                    row,
                    Some(*col),
                    "the measurement cell is empty".into(),
                    "fill it, or leave this row out",
                ));
            }
            let (h, _) = s.channel.predict(&mut ctx).map_err(|e| {
                data.error_at(
                    row,
                    Some(gt[0]),
                    format!("at the ground-truth pose: {e}"),
                    "check the ground truth and the robot geometry",
                )
            })?;
            let e = match kind {
                ResidualKind::Angle => wrap_angle(z - h),
                ResidualKind::Linear => z - h,
            };
            if e.is_nan() || e.abs() > PLAUSIBLE_ERROR[1] {
                return Err(data.error_at(
                    row,
                    Some(*col),
                    format!(
                        "the error of `{}` at the ground-truth pose is {e:e} {}, beyond any plausible measurement error ({:e})",
                        s.label,
                        s.quantity.unit(),
                        PLAUSIBLE_ERROR[1]
                    ),
                    "check the gt_* cells of this row: the pose must lie in the robot's workspace",
                ));
            }
            s.signed.push(e);
            if let Some(tc) = tcol {
                let tau = data.value(row, *tc);
                if tau.is_nan() {
                    return Err(data.error_at(
                        row,
                        Some(*tc),
                        "the tension cell is empty".into(),
                        "fill it, or leave this row out",
                    ));
                }
                s.tau.push(tau);
            }
        }
    }
    Ok(out)
}

/// Options of the identification.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Options {
    /// Tension bin width (N); the paper uses 1 N.
    pub bin: f64,
    /// Degree of the polynomial model.
    pub degree: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            bin: 1.0,
            degree: 2,
        }
    }
}

/// Everything identified for one channel.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelModels {
    /// The samples.
    pub samples: ErrorSamples,
    /// Standard deviation of the signed errors (the `constant` model).
    pub std: f64,
    /// Bin peaks (cable channels).
    pub bins: Option<Bins>,
    /// Density weight of each bin.
    pub weights: Vec<f64>,
    /// KDE bandwidth (N).
    pub bandwidth: f64,
    /// `linear` fit.
    pub linear: Option<Fit>,
    /// `inverse` fit.
    pub inverse: Option<Fit>,
    /// `polynomial` fit.
    pub polynomial: Option<Fit>,
    /// Smallest error the tension models give: the smallest bin peak.
    pub floor: f64,
}

impl ChannelModels {
    /// The linear model as the paper prints it, `a - |b| tau`, in units of `1/scale`
    /// of SI (`scale` = 100 for cm, 180/pi for degrees); `-` when there is none.
    pub fn linear_text(&self, scale: f64) -> String {
        self.linear
            .as_ref()
            .map(|f| {
                format!(
                    "{:.4} - {:.4} tau",
                    f.coefficients[0] * scale,
                    -f.coefficients[1] * scale
                )
            })
            .unwrap_or_else(|| "-".into())
    }

    /// The inverse model as the paper prints it, `d + c/tau`, scaled as
    /// [`ChannelModels::linear_text`].
    pub fn inverse_text(&self, scale: f64) -> String {
        self.inverse
            .as_ref()
            .map(|f| {
                format!(
                    "{:.4} + {:.4}/tau",
                    f.coefficients[1] * scale,
                    f.coefficients[0] * scale
                )
            })
            .unwrap_or_else(|| "-".into())
    }
}

/// Identifies constant, linear, inverse and polynomial models of every channel.
pub fn identify(samples: Vec<ErrorSamples>, opt: &Options) -> Vec<ChannelModels> {
    samples
        .into_iter()
        .map(|s| {
            let n = s.signed.len().max(1) as f64;
            let mean = s.signed.iter().sum::<f64>() / n;
            let std = (s.signed.iter().map(|e| (e - mean).powi(2)).sum::<f64>()
                / (n - 1.0).max(1.0))
            .sqrt();
            if s.tau.is_empty() {
                return ChannelModels {
                    samples: s,
                    std,
                    bins: None,
                    weights: vec![],
                    bandwidth: 0.0,
                    linear: None,
                    inverse: None,
                    polynomial: None,
                    floor: std,
                };
            }
            let abs: Vec<f64> = s.signed.iter().map(|e| e.abs()).collect();
            let bins = bin_peaks(&s.tau, &abs, opt.bin);
            let (weights, bandwidth) = kde_weights(&s.tau, &bins.tau);
            let floor = bins
                .peak
                .iter()
                .cloned()
                .filter(|&p| p > 0.0)
                .fold(f64::INFINITY, f64::min);
            let floor = if floor.is_finite() { floor } else { 1e-9 };
            ChannelModels {
                linear: fit_linear(&bins, &weights),
                inverse: fit_inverse(&bins, &weights),
                polynomial: fit_polynomial(&bins, &weights, opt.degree),
                samples: s,
                std,
                bins: Some(bins),
                weights,
                bandwidth,
                floor,
            }
        })
        .collect()
}

/// Checks that every identified figure is finite; the error (unplaced: the caller
/// adds the data file) names the channel.
pub fn check_finite(models: &[ChannelModels]) -> Result<(), Error> {
    for m in models {
        let mut values = vec![("std", m.std), ("floor", m.floor)];
        for (name, f) in [
            ("linear", &m.linear),
            ("inverse", &m.inverse),
            ("polynomial", &m.polynomial),
        ] {
            if let Some(f) = f {
                values.extend(f.coefficients.iter().map(|c| (name, *c)));
            }
        }
        if let Some((name, v)) = values.into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::unplaced(
                format!(
                    "the identified `{name}` model of `{}` is not finite ({v})",
                    m.samples.label
                ),
                "check the measurements, tensions and gt_* columns for extreme values",
            ));
        }
    }
    Ok(())
}

/// The model kinds written as files.
pub const KINDS: [&str; 4] = ["constant", "linear", "inverse", "polynomial"];

/// `x` rounded to 7 significant digits: the precision the model files carry.
fn g(x: f64) -> f64 {
    format!("{x:.6e}").parse().unwrap_or(x)
}

/// A comment line's text: one line, control characters escaped (a path may hold a
/// newline).
fn comment(text: &str) -> String {
    text.chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect()
}

/// `v` as an inline TOML value (a string quoted and escaped, a table `{ ... }`).
fn value<T: Serialize + ?Sized>(v: &T) -> Result<String, toml::ser::Error> {
    let mut out = String::new();
    v.serialize(toml::ser::ValueSerializer::new(&mut out))?;
    Ok(out)
}

/// The error-model file (TOML, SI) of one kind: tension models for cable channels,
/// constants for the AHRS (and for any channel whose fit failed, with a comment).
/// Keys and values are serialised (never formatted by hand), so any robot name or
/// data path gives a valid file; numbers carry 7 significant digits. A standard
/// deviation below the plausible range of the error-model files (noise-free data) is
/// written as its lower end, [`PLAUSIBLE_ERROR`]`[0]`.
pub fn model_file(
    robot: &Robot,
    models: &[ChannelModels],
    kind: &str,
    opt: &Options,
    source: &str,
) -> Result<String, Error> {
    let ser = |e: toml::ser::Error| {
        Error::unplaced(
            format!("cannot serialise the {kind} error models: {e}"),
            "report this as a bug",
        )
    };
    let mut s = format!(
        "# Error models identified by `sheave fit-errors` from {}\n# kind: {kind}; bins of {} N, bin peaks fitted by KDE-weighted least squares.\n# SI units: m for cable lengths, rad for angles, N for tensions.\n",
        comment(source),
        opt.bin
    );
    s += &format!(
        "robot = {}\ndescription = {}\n",
        value(&robot.name()).map_err(ser)?,
        value(&format!("{kind} error models identified from {source}")).map_err(ser)?
    );
    let min_e = PLAUSIBLE_ERROR[0];
    for m in models {
        let constant: Box<dyn ErrorModel> = Box::new(Constant {
            std: g(m.std.max(min_e)),
        });
        let floor = g(m.floor.max(min_e));
        let (error, note): (Box<dyn ErrorModel>, String) = match (kind, m.bins.is_some()) {
            (_, false) | ("constant", _) => (
                constant,
                format!("std of {} samples", m.samples.signed.len()),
            ),
            ("linear", true) => match &m.linear {
                Some(f) => (
                    Box::new(Linear {
                        a: g(f.coefficients[0]),
                        b: g(f.coefficients[1]),
                        floor,
                    }),
                    quality(f),
                ),
                None => (constant, "linear fit failed: constant std instead".into()),
            },
            ("inverse", true) => match &m.inverse {
                Some(f) => (
                    Box::new(Inverse {
                        c: g(f.coefficients[0]),
                        d: g(f.coefficients[1]),
                        floor,
                    }),
                    quality(f),
                ),
                None => (constant, "inverse fit failed: constant std instead".into()),
            },
            (_, true) => match &m.polynomial {
                Some(f) => (
                    Box::new(Polynomial {
                        coefficients: f.coefficients.iter().map(|c| g(*c)).collect(),
                        floor,
                    }),
                    quality(f),
                ),
                None => (
                    constant,
                    "polynomial fit failed: constant std instead".into(),
                ),
            },
        };
        s += &format!(
            "\n# {}: {}\n[[channel]]\nmeasure = {}\nerror = {}\n",
            m.samples.label,
            comment(&note),
            value(m.samples.channel.as_ref()).map_err(ser)?,
            value(error.as_ref()).map_err(ser)?
        );
    }
    Ok(s)
}

fn quality(f: &Fit) -> String {
    let mut q = format!("RMSE {:.3e}, R^2 {:.3} on the bin peaks", f.rmse, f.r2);
    if let Some(n) = &f.note {
        q += &format!("; note: {n}");
    }
    q
}

/// The paper's Table 1 (cm and degrees, as the paper prints it) for the cable channels,
/// plus the AHRS constants.
pub fn table1(models: &[ChannelModels]) -> String {
    let mut s = String::new();
    for (q, head, scale, u) in [
        (
            Quantity::CableLength,
            "Cable-length error models",
            100.0,
            "cm",
        ),
        (
            Quantity::SwivelAngle,
            "Swivel-angle error models",
            180.0 / std::f64::consts::PI,
            "deg",
        ),
    ] {
        if !models.iter().any(|m| m.samples.quantity == q) {
            continue;
        }
        s += &format!(
            "{head} [{u}]:\n{:<6} {:>10}  {:<28} {:<28}\n",
            "cable", "StD", "linear", "inverse"
        );
        for m in models.iter().filter(|m| m.samples.quantity == q) {
            let (lin, inv) = (m.linear_text(scale), m.inverse_text(scale));
            s += &format!(
                "{:<6} {:>10.4}  {:<28} {:<28}\n",
                m.samples.cable.unwrap_or(0),
                m.std * scale,
                lin,
                inv
            );
        }
    }
    let ahrs: Vec<String> = models
        .iter()
        .filter(|m| matches!(m.samples.quantity, Quantity::Ahrs(_)))
        .map(|m| format!("e_{} = {:.3} deg", m.samples.label, m.std.to_degrees()))
        .collect();
    if !ahrs.is_empty() {
        s += &format!("AHRS constant StDs: {}\n", ahrs.join(", "));
    }
    s
}
