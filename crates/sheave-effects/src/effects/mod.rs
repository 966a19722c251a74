//! The library of unmodelled effects: what makes the simulated machine differ from
//! the estimator's simple model (massless, inextensible, straight cables, perfect
//! sensors).
//!
//! Each effect is a serialisable value with a `type` tag (typetag); a scenario lists
//! them in `[[effect]]` tables. An effect states the dataset channels it perturbs
//! ([`Effect::signals`]), its physical origin ([`Effect::origin`]) and folds its
//! parameters into the [`Perturbations`] the simulator runs on ([`Effect::apply`]).
//! Parameters are explicit (per-cable arrays have one entry per cable, in index order)
//! and SI. The same vocabulary of tags is shared with the estimator's model
//! augmentations for the sim-to-real diagnosis.
//!
//! | file | effects |
//! |---|---|
//! | `cable.rs` | `elasticity`, `sag`, `creep` |
//! | `encoder.rs` | `transmission_ratio`, `homing_offset` |
//! | `geometry.rs` | `frame_anchor`, `platform_anchor`, `pulley_radius` |
//! | `swivel.rs` | `swivel_offset`, `swivel_friction` |
//! | `ahrs.rs` | `ahrs_misalignment`, `ahrs_bias`, `ahrs_noise`, `yaw_drift` |
//! | `load_cell.rs` | `load_cell_offset`, `load_cell_gain`, `load_cell_noise` |
//! | `noise.rs` | `tracker_noise`, `tension_noise` |
//! | `latency.rs` | `latency` |
//! | `payload.rs` | `payload` |
//!
//! This module holds the [`Effect`] trait, the list of tags ([`TAGS`]) and the
//! parameter checks the effects share.

use crate::envelope::Envelope;
pub use crate::perturbations::{CreepParams, PayloadParams, Perturbations, TensionNoiseParams};
pub use sheave_model::signal::{ChannelGroup, Signal};
use sheave_model::{Error, Robot};
use std::fmt;

mod ahrs;
mod cable;
mod encoder;
mod geometry;
mod latency;
mod load_cell;
mod noise;
mod payload;
mod swivel;

pub use ahrs::{AhrsBias, AhrsMisalignment, AhrsNoise, YawDrift};
pub use cable::{Creep, CreepStart, Elasticity, Sag};
pub use encoder::{HomingOffset, TransmissionRatio};
pub use geometry::{FrameAnchorError, PlatformAnchorError, PulleyRadiusError};
pub use latency::Latency;
pub use load_cell::{LoadCellGain, LoadCellNoise, LoadCellOffset};
pub use noise::{TensionNoise, TrackerNoise};
pub use payload::Payload;
pub use swivel::{SwivelFriction, SwivelOffset};

/// Context an effect is applied in.
pub struct ApplyContext<'a> {
    /// The nominal robot.
    pub robot: &'a Robot,
    /// The effect's position in the scenario (its random stream id).
    pub stream: u64,
}

/// One unmodelled effect.
#[typetag::serde(tag = "type")]
pub trait Effect: fmt::Debug + Send + Sync {
    /// The dataset channels this effect perturbs on `robot`; every other channel is
    /// left exactly as without it.
    fn signals(&self, robot: &Robot) -> Vec<Signal>;
    /// Its physical origin, one sentence.
    fn origin(&self) -> &'static str;
    /// Validates the parameters against the robot and folds them into `p`. The error
    /// says what is wrong and how to fix it, unplaced: the scenario places it at the
    /// effect's `[[effect]]` table ([`Error::at`]).
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error>;
}

/// The hint of a parameter error that has no better one.
pub const PARAMS_HINT: &str = "see docs/effects.md for the effect's parameters";

/// A bad parameter: what is wrong and how to fix it, unplaced (the scenario places it).
fn bad(what: impl Into<String>, fix: impl Into<String>) -> Error {
    Error::unplaced(what, fix)
}

fn per_cable<T>(robot: &Robot, v: &[T], key: &str) -> Result<(), Error> {
    if v.len() == robot.cable_count() {
        Ok(())
    } else {
        Err(bad(
            format!(
                "`{key}` has {} entries but robot `{}` has {} cables",
                v.len(),
                robot.name(),
                robot.cable_count()
            ),
            "give one value per cable, in index order",
        ))
    }
}

fn finite(v: &[f64], key: &str) -> Result<(), Error> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(bad(
            format!("`{key}[{k}]` is not finite"),
            "give a finite value in SI units",
        )),
    }
}

fn nonneg(v: &[f64], key: &str) -> Result<(), Error> {
    finite(v, key)?;
    match v.iter().position(|&x| x < 0.0) {
        None => Ok(()),
        Some(k) => Err(bad(
            format!("`{key}[{k}]` = {} is negative", v[k]),
            "give a value >= 0",
        )),
    }
}

/// `v` for a message: plain when of everyday size, in exponent form otherwise (a
/// value of 1e308 is not printed as 309 digits).
pub fn show(v: f64) -> String {
    if v == 0.0 || (1e-4..1e9).contains(&v.abs()) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Refuses a magnitude beyond the plausible range `|v| <= max` (docs/effects.md,
/// "Plausible ranges"): the error names the entry, the range and why.
fn within(v: &[f64], key: &str, max: f64, unit: &str, why: &str) -> Result<(), Error> {
    finite(v, key)?;
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    match v.iter().position(|x| x.abs() > max) {
        None => Ok(()),
        Some(k) => Err(bad(
            format!(
                "`{key}[{k}]` = {}{unit} is outside the plausible range -{max}..{max}{unit} ({why})",
                show(v[k])
            ),
            "give a value within it",
        )),
    }
}

/// The largest plausible noise standard deviation or offset of an angle (rad).
/// Assumed: one radian; beyond, the sensor says nothing about the orientation.
pub const MAX_ANGLE_ERROR: f64 = 1.0;

/// The largest plausible length error of a channel or geometry offset (m). Assumed:
/// one metre; calibration and sensor errors of a real machine are millimetres.
pub const MAX_LENGTH_ERROR: f64 = 1.0;

/// The largest plausible yaw drift rate (rad/s). Assumed: 0.1 rad/s (6 deg/s), a
/// hundred times a poor MEMS gyro's bias.
pub const MAX_YAW_DRIFT_RATE: f64 = 0.1;

/// Checks that an envelope stays finite and within `max` over the cables' tension
/// range `0..tension_max` (sampled at 101 points and at the ends).
fn envelope_within(
    robot: &Robot,
    envelopes: &[Envelope],
    key: &str,
    max: f64,
    unit: &str,
) -> Result<(), Error> {
    for (k, (e, c)) in envelopes.iter().zip(robot.cables()).enumerate() {
        e.validate()
            .map_err(|err| bad(format!("`{key}[{k}]`: {}", err.message), err.hint))?;
        for j in 0..=100 {
            let tau = c.tension_max * j as f64 / 100.0;
            let v = e.eval(tau);
            if !(v.is_finite() && v <= max) {
                return Err(bad(
                    format!(
                        "`{key}[{k}]` reaches {} {unit} at a tension of {tau} N (cable {} limits up to {} N), outside the plausible range 0..{max} {unit}",
                        show(v),
                        c.index,
                        c.tension_max
                    ),
                    "give coefficients that keep the envelope within it",
                ));
            }
        }
    }
    Ok(())
}

/// Refuses a tension error (noise or offset) larger than the cable's `tension_max`
/// (assumed: such a load cell says nothing about the tension).
fn tension_scale(robot: &Robot, v: &[f64], key: &str) -> Result<(), Error> {
    finite(v, key)?;
    for (k, (x, c)) in v.iter().zip(robot.cables()).enumerate() {
        if x.abs() > c.tension_max {
            return Err(bad(
                format!(
                    "`{key}[{k}]` = {} N is outside the plausible range -{t}..{t} N (cable {}'s `tension_max`; assumed: a larger error leaves no information on the tension)",
                    show(*x),
                    c.index,
                    t = c.tension_max
                ),
                "give a value within it",
            ));
        }
    }
    Ok(())
}

fn nonzero_cables(robot: &Robot, v: &[f64], f: fn(usize) -> Signal) -> Vec<Signal> {
    robot
        .cables()
        .iter()
        .zip(v)
        .filter(|(_, x)| **x != 0.0)
        .map(|(c, _)| f(c.index))
        .collect()
}

fn check_correlation(t: Option<f64>) -> Result<(), Error> {
    match t {
        Some(t) if !(t.is_finite() && t > 0.0) => Err(bad(
            format!(
                "`correlation_time` = {t} must be a positive time in s (omit it for white noise)"
            ),
            PARAMS_HINT,
        )),
        _ => Ok(()),
    }
}

/// Every type tag, in the order of `docs/simulator.md`, section 3.
pub const TAGS: [&str; 21] = [
    "elasticity",
    "sag",
    "transmission_ratio",
    "homing_offset",
    "frame_anchor",
    "platform_anchor",
    "pulley_radius",
    "swivel_offset",
    "swivel_friction",
    "ahrs_misalignment",
    "ahrs_bias",
    "ahrs_noise",
    "yaw_drift",
    "load_cell_offset",
    "load_cell_gain",
    "load_cell_noise",
    "tracker_noise",
    "creep",
    "latency",
    "tension_noise",
    "payload",
];
