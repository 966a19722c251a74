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

use crate::envelope::Envelope;
pub use crate::perturbations::{CreepParams, PayloadParams, Perturbations, TensionNoiseParams};
pub use crate::signal::{ChannelGroup, Signal};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave_model::{Robot, rotation_rpy};
use std::fmt;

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
    /// says what is wrong and how to fix it (the caller adds where).
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String>;
}

fn per_cable<T>(robot: &Robot, v: &[T], key: &str) -> Result<(), String> {
    if v.len() == robot.cable_count() {
        Ok(())
    } else {
        Err(format!(
            "`{key}` has {} entries but robot `{}` has {} cables; give one value per cable, in index order",
            v.len(),
            robot.name,
            robot.cable_count()
        ))
    }
}

fn finite(v: &[f64], key: &str) -> Result<(), String> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(format!(
            "`{key}[{k}]` is not finite; give a finite value in SI units"
        )),
    }
}

fn nonneg(v: &[f64], key: &str) -> Result<(), String> {
    finite(v, key)?;
    match v.iter().position(|&x| x < 0.0) {
        None => Ok(()),
        Some(k) => Err(format!(
            "`{key}[{k}]` = {} is negative; give a value >= 0",
            v[k]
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
fn within(v: &[f64], key: &str, max: f64, unit: &str, why: &str) -> Result<(), String> {
    finite(v, key)?;
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    match v.iter().position(|x| x.abs() > max) {
        None => Ok(()),
        Some(k) => Err(format!(
            "`{key}[{k}]` = {}{unit} is outside the plausible range -{max}..{max}{unit} ({why}); give a value within it",
            show(v[k])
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
) -> Result<(), String> {
    for (k, (e, c)) in envelopes.iter().zip(&robot.cables).enumerate() {
        e.validate()?;
        for j in 0..=100 {
            let tau = c.tension_max * j as f64 / 100.0;
            let v = e.eval(tau);
            if !(v.is_finite() && v <= max) {
                return Err(format!(
                    "`{key}[{k}]` reaches {} {unit} at a tension of {tau} N (cable {} limits up to {} N), outside the plausible range 0..{max} {unit}; give coefficients that keep the envelope within it",
                    show(v),
                    c.index,
                    c.tension_max
                ));
            }
        }
    }
    Ok(())
}

/// Refuses a tension error (noise or offset) larger than the cable's `tension_max`
/// (assumed: such a load cell says nothing about the tension).
fn tension_scale(robot: &Robot, v: &[f64], key: &str) -> Result<(), String> {
    finite(v, key)?;
    for (k, (x, c)) in v.iter().zip(&robot.cables).enumerate() {
        if x.abs() > c.tension_max {
            return Err(format!(
                "`{key}[{k}]` = {} N is outside the plausible range -{t}..{t} N (cable {}'s `tension_max`; assumed: a larger error leaves no information on the tension); give a value within it",
                show(*x),
                c.index,
                t = c.tension_max
            ));
        }
    }
    Ok(())
}

fn nonzero_cables(robot: &Robot, v: &[f64], f: fn(usize) -> Signal) -> Vec<Signal> {
    robot
        .cables
        .iter()
        .zip(v)
        .filter(|(_, x)| **x != 0.0)
        .map(|(c, _)| f(c.index))
        .collect()
}

fn default_false() -> bool {
    false
}
fn default_true() -> bool {
    true
}

/// `elasticity`: cables stretch under load.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Elasticity {
    /// Axial stiffness EA per cable (N).
    pub stiffness: Vec<f64>,
    /// Optional toe-region strain per cable (-): the nonlinear stiffness option.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toe_strain: Option<Vec<f64>>,
    /// Tension over which the toe region settles, per cable (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toe_tension: Option<Vec<f64>>,
}

#[typetag::serde(name = "elasticity")]
impl Effect for Elasticity {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        Signal::physical(robot)
    }
    fn origin(&self) -> &'static str {
        "cables are elastic members: tension = EA/L0 * max(0, l - L0), optionally with the soft toe region of fibre ropes"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.stiffness, "stiffness")?;
        finite(&self.stiffness, "stiffness")?;
        if let Some(k) = self.stiffness.iter().position(|&x| x <= 0.0) {
            return Err(format!(
                "`stiffness[{k}]` must be positive (EA in N, e.g. 1e5)"
            ));
        }
        p.stiffness = Some(self.stiffness.clone());
        match (&self.toe_strain, &self.toe_tension) {
            (None, None) => {}
            (Some(s), Some(t)) => {
                per_cable(ctx.robot, s, "toe_strain")?;
                per_cable(ctx.robot, t, "toe_tension")?;
                nonneg(s, "toe_strain")?;
                finite(t, "toe_tension")?;
                if let Some(k) = t.iter().position(|&x| x <= 0.0) {
                    return Err(format!("`toe_tension[{k}]` must be positive (N)"));
                }
                p.toe = Some(s.iter().copied().zip(t.iter().copied()).collect());
            }
            _ => return Err("give both `toe_strain` and `toe_tension`, or neither".into()),
        }
        Ok(())
    }
}

/// `sag`: cables have weight and hang as elastic catenaries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sag {
    /// Weight per unstretched length per cable (N/m).
    pub weight_per_length: Vec<f64>,
}

#[typetag::serde(name = "sag")]
impl Effect for Sag {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        Signal::physical(robot)
    }
    fn origin(&self) -> &'static str {
        "cable weight makes each cable hang as Irvine's elastic catenary, changing the end forces on the platform"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.weight_per_length, "weight_per_length")?;
        nonneg(&self.weight_per_length, "weight_per_length")?;
        p.sag = Some(self.weight_per_length.clone());
        Ok(())
    }
}

/// `transmission_ratio`: the winch's metres per count differ from the nominal ratio.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransmissionRatio {
    /// Relative ratio error per cable (e.g. 0.014 for +1.4 %).
    pub errors: Vec<f64>,
    /// `false` (default): only the length reading is wrong (the reading's change since
    /// homing is scaled by `1 + error`); `true`: the error is inside the position
    /// loop (the drive pays out `1 + error` times the commanded change, the reading
    /// agrees with the command).
    #[serde(default = "default_false")]
    pub in_drive: bool,
}

#[typetag::serde(name = "transmission_ratio")]
impl Effect for TransmissionRatio {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        if self.in_drive {
            Signal::physical(robot)
        } else {
            nonzero_cables(robot, &self.errors, Signal::Length)
        }
    }
    fn origin(&self) -> &'static str {
        "the drum/gear kinematics differ from the nominal metres-per-count (the Bologna lab once found 1.4-2.6 %)"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.errors, "errors")?;
        finite(&self.errors, "errors")?;
        if let Some(k) = self.errors.iter().position(|&x| x <= -0.5 || x >= 0.5) {
            return Err(format!(
                "`errors[{k}]` = {} is not a plausible relative ratio error; give a fraction like 0.02",
                self.errors[k]
            ));
        }
        let t = if self.in_drive {
            &mut p.ratio_drive
        } else {
            &mut p.ratio_sensor
        };
        for (a, b) in t.iter_mut().zip(&self.errors) {
            *a += b;
        }
        Ok(())
    }
}

/// `homing_offset`: the encoder zero set at homing is off by a constant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomingOffset {
    /// Offset per cable (m): reading minus true length change.
    pub offsets: Vec<f64>,
    /// As for `transmission_ratio`: `true` puts the offset inside the position loop.
    #[serde(default = "default_false")]
    pub in_drive: bool,
}

#[typetag::serde(name = "homing_offset")]
impl Effect for HomingOffset {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        if self.in_drive {
            Signal::physical(robot)
        } else {
            nonzero_cables(robot, &self.offsets, Signal::Length)
        }
    }
    fn origin(&self) -> &'static str {
        "the home pose used to zero the encoders is not exactly where the platform was"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.offsets, "offsets")?;
        within(
            &self.offsets,
            "offsets",
            MAX_LENGTH_ERROR,
            "m",
            "assumed: homing errors of a real machine are millimetres",
        )?;
        let t = if self.in_drive {
            &mut p.homing_drive
        } else {
            &mut p.homing_sensor
        };
        for (a, b) in t.iter_mut().zip(&self.offsets) {
            *a += b;
        }
        Ok(())
    }
}

fn vec3s(robot: &Robot, v: &[[f64; 3]], key: &str) -> Result<Vec<Vector3<f64>>, String> {
    per_cable(robot, v, key)?;
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    finite(&flat, key)?;
    within(
        &flat,
        key,
        MAX_LENGTH_ERROR,
        "m",
        "assumed: anchor calibration errors are millimetres",
    )?;
    Ok(v.iter().map(|a| Vector3::new(a[0], a[1], a[2])).collect())
}

/// `frame_anchor`: the pulleys (frame anchors) are not where the robot file says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameAnchorError {
    /// Position error of D per cable (m, world frame).
    pub offsets: Vec<[f64; 3]>,
}

#[typetag::serde(name = "frame_anchor")]
impl Effect for FrameAnchorError {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        Signal::physical(robot)
    }
    fn origin(&self) -> &'static str {
        "frame-anchor (pulley entry point) positions are known only to the accuracy of the geometric calibration"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        for (a, b) in p
            .frame_anchor
            .iter_mut()
            .zip(vec3s(ctx.robot, &self.offsets, "offsets")?)
        {
            *a += b;
        }
        Ok(())
    }
}

/// `platform_anchor`: the platform anchors are not where the robot file says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformAnchorError {
    /// Position error of a' per cable (m, platform frame).
    pub offsets: Vec<[f64; 3]>,
}

#[typetag::serde(name = "platform_anchor")]
impl Effect for PlatformAnchorError {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        Signal::physical(robot)
    }
    fn origin(&self) -> &'static str {
        "platform-anchor positions are known only to the accuracy of the platform's manufacture and calibration"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        for (a, b) in p
            .platform_anchor
            .iter_mut()
            .zip(vec3s(ctx.robot, &self.offsets, "offsets")?)
        {
            *a += b;
        }
        Ok(())
    }
}

/// `pulley_radius`: the effective pulley radius differs from the nominal one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulleyRadiusError {
    /// Radius error per cable (m), added to the nominal radius.
    pub errors: Vec<f64>,
}

#[typetag::serde(name = "pulley_radius")]
impl Effect for PulleyRadiusError {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        Signal::physical(robot)
    }
    fn origin(&self) -> &'static str {
        "the cable's centre line runs at a radius set by groove wear and cable diameter, not the drawing's"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.errors, "errors")?;
        finite(&self.errors, "errors")?;
        for (k, c) in ctx.robot.cables.iter().enumerate() {
            let r = c.anchor.radius();
            if self.errors[k] != 0.0 && r == 0.0 {
                return Err(format!(
                    "cable {} has a point anchor (no pulley); set `errors[{k}] = 0`",
                    c.index
                ));
            }
            if r + p.pulley_radius[k] + self.errors[k] <= 0.0 {
                return Err(format!(
                    "`errors[{k}]` makes the radius of cable {} non-positive; give an error above -{r} m",
                    c.index
                ));
            }
        }
        for (a, b) in p.pulley_radius.iter_mut().zip(&self.errors) {
            *a += b;
        }
        Ok(())
    }
}

/// `swivel_offset`: the swivel encoder's zero is off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwivelOffset {
    /// Offset per cable (rad), added to the reading.
    pub offsets: Vec<f64>,
}

#[typetag::serde(name = "swivel_offset")]
impl Effect for SwivelOffset {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        nonzero_cables(robot, &self.offsets, Signal::Swivel)
    }
    fn origin(&self) -> &'static str {
        "the swivel encoder is mounted with its zero not exactly at the pulley frame's i axis"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.offsets, "offsets")?;
        finite(&self.offsets, "offsets")?;
        for (a, b) in p.swivel_offset.iter_mut().zip(&self.offsets) {
            *a += b;
        }
        Ok(())
    }
}

/// `swivel_friction`: the pulley sticks within a dead band that widens at low tension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwivelFriction {
    /// Dead-band half-width per cable (rad) as a function of tension: the reported
    /// angle follows the true one only when they differ by more than `e(tau)`
    /// (a backlash / play operator).
    pub envelopes: Vec<Envelope>,
}

#[typetag::serde(name = "swivel_friction")]
impl Effect for SwivelFriction {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        robot
            .cables
            .iter()
            .map(|c| Signal::Swivel(c.index))
            .collect()
    }
    fn origin(&self) -> &'static str {
        "bearing friction and backlash of the swivel axis: a slack cable cannot turn the pulley, so the angle lags"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.envelopes, "envelopes")?;
        envelope_within(
            ctx.robot,
            &self.envelopes,
            "envelopes",
            std::f64::consts::PI,
            "rad",
        )?;
        p.swivel_friction = Some(self.envelopes.clone());
        Ok(())
    }
}

/// `ahrs_misalignment`: the AHRS is mounted rotated on the platform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AhrsMisalignment {
    /// Roll, pitch, yaw of the sensor frame in the platform frame (rad).
    pub rpy: [f64; 3],
}

#[typetag::serde(name = "ahrs_misalignment")]
impl Effect for AhrsMisalignment {
    fn signals(&self, _robot: &Robot) -> Vec<Signal> {
        vec![Signal::Roll, Signal::Pitch, Signal::Yaw]
    }
    fn origin(&self) -> &'static str {
        "the AHRS housing is not aligned with the platform frame: it reports R R_m instead of R"
    }
    fn apply(&self, _ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        finite(&self.rpy, "rpy")?;
        p.ahrs_misalignment *= rotation_rpy(self.rpy[0], self.rpy[1], self.rpy[2]);
        Ok(())
    }
}

/// `ahrs_bias`: constant offsets of the AHRS angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AhrsBias {
    /// Roll, pitch, yaw bias (rad).
    pub bias: [f64; 3],
}

fn axes(v: &[f64; 3]) -> Vec<Signal> {
    [Signal::Roll, Signal::Pitch, Signal::Yaw]
        .into_iter()
        .zip(v)
        .filter(|(_, x)| **x != 0.0)
        .map(|(c, _)| c)
        .collect()
}

#[typetag::serde(name = "ahrs_bias")]
impl Effect for AhrsBias {
    fn signals(&self, _robot: &Robot) -> Vec<Signal> {
        axes(&self.bias)
    }
    fn origin(&self) -> &'static str {
        "gyro and accelerometer biases of the AHRS filter leave constant angle offsets"
    }
    fn apply(&self, _ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        finite(&self.bias, "bias")?;
        p.ahrs_bias += Vector3::from(self.bias);
        Ok(())
    }
}

/// `ahrs_noise`: white Gaussian noise on the AHRS angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AhrsNoise {
    /// Standard deviation of roll, pitch, yaw (rad).
    pub std: [f64; 3],
    /// Correlation time (s). Absent: white noise, independent every sample. Present: a
    /// first-order Gauss-Markov process `x_k = phi x_{k-1} + sqrt(1 - phi^2) std z`,
    /// `phi = exp(-dt / correlation_time)`, with the same stationary standard deviation:
    /// an AHRS's error is dominated by slowly varying bias, not by white noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation_time: Option<f64>,
}

#[typetag::serde(name = "ahrs_noise")]
impl Effect for AhrsNoise {
    fn signals(&self, _robot: &Robot) -> Vec<Signal> {
        axes(&self.std)
    }
    fn origin(&self) -> &'static str {
        "sensor noise of the AHRS (the tension-aware paper's constant StDs 0.30, 0.16, 0.35 deg)"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        nonneg(&self.std, "std")?;
        within(
            &self.std,
            "std",
            MAX_ANGLE_ERROR,
            "rad",
            "assumed: beyond a radian the AHRS says nothing",
        )?;
        check_correlation(self.correlation_time)?;
        p.ahrs_noise = Some((Vector3::from(self.std), ctx.stream));
        p.ahrs_noise_correlation = self.correlation_time;
        Ok(())
    }
}

/// `yaw_drift`: the AHRS yaw (magnetometer-free heading) drifts over time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawDrift {
    /// Deterministic drift rate (rad/s).
    pub rate: f64,
    /// Random-walk intensity (rad/sqrt(s)); 0 for a pure ramp.
    #[serde(default)]
    pub random_walk: f64,
}

#[typetag::serde(name = "yaw_drift")]
impl Effect for YawDrift {
    fn signals(&self, _robot: &Robot) -> Vec<Signal> {
        vec![Signal::Yaw]
    }
    fn origin(&self) -> &'static str {
        "integrated gyro bias makes the heading drift when the magnetometer is disturbed or disabled"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        within(
            &[self.rate],
            "rate",
            MAX_YAW_DRIFT_RATE,
            "rad/s",
            "assumed: a hundred times a poor MEMS gyro's bias",
        )?;
        nonneg(&[self.random_walk], "random_walk")?;
        within(
            &[self.random_walk],
            "random_walk",
            MAX_ANGLE_ERROR,
            "rad/sqrt(s)",
            "assumed: a radian of heading lost in one second",
        )?;
        p.yaw_drift = Some((self.rate, self.random_walk, ctx.stream));
        Ok(())
    }
}

/// `load_cell_offset`: load-cell zero offsets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadCellOffset {
    /// Offset per cable (N).
    pub offsets: Vec<f64>,
}

#[typetag::serde(name = "load_cell_offset")]
impl Effect for LoadCellOffset {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        nonzero_cables(robot, &self.offsets, Signal::Tension)
    }
    fn origin(&self) -> &'static str {
        "load-cell zero drift (temperature, mounting preload)"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.offsets, "offsets")?;
        tension_scale(ctx.robot, &self.offsets, "offsets")?;
        for (a, b) in p.load_cell_offset.iter_mut().zip(&self.offsets) {
            *a += b;
        }
        Ok(())
    }
}

/// `load_cell_gain`: load-cell sensitivity errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadCellGain {
    /// Relative gain error per cable (reading = (1 + error) tension).
    pub errors: Vec<f64>,
}

#[typetag::serde(name = "load_cell_gain")]
impl Effect for LoadCellGain {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        nonzero_cables(robot, &self.errors, Signal::Tension)
    }
    fn origin(&self) -> &'static str {
        "load-cell calibration factor error and the pulley's deflection geometry"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.errors, "errors")?;
        within(
            &self.errors,
            "errors",
            0.5,
            "",
            "assumed: a load cell half off its calibration is broken, not miscalibrated",
        )?;
        for (a, b) in p.load_cell_gain.iter_mut().zip(&self.errors) {
            *a += b;
        }
        Ok(())
    }
}

/// `load_cell_noise`: white Gaussian noise on the tensions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadCellNoise {
    /// Standard deviation per cable (N).
    pub std: Vec<f64>,
}

#[typetag::serde(name = "load_cell_noise")]
impl Effect for LoadCellNoise {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        nonzero_cables(robot, &self.std, Signal::Tension)
    }
    fn origin(&self) -> &'static str {
        "electrical noise and vibration on the load-cell bridge (IRMA4U: ~5 N accuracy)"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.std, "std")?;
        nonneg(&self.std, "std")?;
        tension_scale(ctx.robot, &self.std, "std")?;
        p.load_cell_noise = Some((self.std.clone(), ctx.stream));
        Ok(())
    }
}

/// `tracker_noise`: noise of the external ground-truth tracker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerNoise {
    /// Position standard deviation per axis (m).
    pub position_std: f64,
    /// Rotation standard deviation per angle (rad).
    pub rotation_std: f64,
}

#[typetag::serde(name = "tracker_noise")]
impl Effect for TrackerNoise {
    fn signals(&self, _robot: &Robot) -> Vec<Signal> {
        let mut v = Vec::new();
        if self.position_std != 0.0 {
            v.extend((0..3).map(Signal::Truth));
        }
        if self.rotation_std != 0.0 {
            v.extend((3..6).map(Signal::Truth));
        }
        v
    }
    fn origin(&self) -> &'static str {
        "the ground truth is itself a measurement (Vicon markers +-0.2 mm, Leica AT960 +-(15 um + 6 um/m))"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        nonneg(&[self.position_std], "position_std")?;
        nonneg(&[self.rotation_std], "rotation_std")?;
        within(
            &[self.position_std],
            "position_std",
            MAX_LENGTH_ERROR,
            "m",
            "assumed: trackers are accurate to millimetres",
        )?;
        within(
            &[self.rotation_std],
            "rotation_std",
            MAX_ANGLE_ERROR,
            "rad",
            "assumed: beyond a radian the tracker says nothing",
        )?;
        p.tracker_noise = Some((self.position_std, self.rotation_std, ctx.stream));
        Ok(())
    }
}

/// How creep starts at homing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CreepStart {
    /// The cables were loaded long before homing: creep strain is `J tau_home`.
    Steady,
    /// Fresh cables: zero creep strain at homing.
    Relaxed,
}

/// `creep`: cables elongate over time under load (Kelvin-Voigt element).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Creep {
    /// Creep compliance `J` per cable (1/N): steady creep strain per newton.
    pub compliance: Vec<f64>,
    /// Retardation time per cable (s).
    pub retardation_time: Vec<f64>,
    /// State at homing (default `steady`).
    #[serde(default = "default_steady")]
    pub start: CreepStart,
}

fn default_steady() -> CreepStart {
    CreepStart::Steady
}

#[typetag::serde(name = "creep")]
impl Effect for Creep {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        Signal::physical(robot)
    }
    fn origin(&self) -> &'static str {
        "visco-elastic creep of (fibre) cables: the unstretched length grows with time under load"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        per_cable(ctx.robot, &self.compliance, "compliance")?;
        per_cable(ctx.robot, &self.retardation_time, "retardation_time")?;
        nonneg(&self.compliance, "compliance")?;
        finite(&self.retardation_time, "retardation_time")?;
        if let Some(k) = self.retardation_time.iter().position(|&t| t <= 0.0) {
            return Err(format!("`retardation_time[{k}]` must be positive (s)"));
        }
        p.creep = Some((
            self.compliance
                .iter()
                .zip(&self.retardation_time)
                .map(|(&compliance, &retardation_time)| CreepParams {
                    compliance,
                    retardation_time,
                })
                .collect(),
            self.start == CreepStart::Steady,
        ));
        Ok(())
    }
}

/// `latency`: a channel group is reported late (sample-and-hold of older values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Latency {
    /// The delayed channel group.
    pub channel: ChannelGroup,
    /// Delay (s): the group reports at `t` what was true at `t - delay`. Negative
    /// values (a group early against the others) are accepted by the estimator only.
    pub delay: f64,
}

#[typetag::serde(name = "latency")]
impl Effect for Latency {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        if self.delay > 0.0 {
            self.channel.channels(robot)
        } else {
            Vec::new()
        }
    }
    fn origin(&self) -> &'static str {
        "bus and filter delays: a sensor's value is reported some time after it was true"
    }
    fn apply(&self, _ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        // Either sign: the estimator models a group that is early against the others
        // (the simulator, which cannot read the future, refuses a negative delay).
        finite(&[self.delay], "delay")?;
        if self.delay.abs() > 10.0 {
            return Err(format!(
                "`delay` = {} s is not a plausible latency; give a delay within +-10 s",
                self.delay
            ));
        }
        p.latency.push((self.channel, self.delay));
        Ok(())
    }
}

/// `tension_noise`: noise whose bound follows a tension-dependent envelope.
///
/// Distribution: uniform in `[-e(tau), e(tau)]` with `tau` the true tension of the
/// cable, so the per-bin peaks of `|error|` recover `e(tau)` (the tension-aware paper's
/// identification keeps the maximum error per tension bin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensionNoise {
    /// The channel group: `length`, `swivel` or `laser`.
    pub channel: ChannelGroup,
    /// Envelope per cable (m for lengths and lasers, rad for swivel angles).
    pub envelopes: Vec<Envelope>,
    /// Correlation time (s). Absent: the noise is `e(tau) u` with `u` uniform in
    /// [-1, 1], independent every sample. Present: `u = sin(theta)` with `theta` a
    /// random walk of diffusion `2 / correlation_time` (started uniform in [0, 2 pi)),
    /// so the error varies smoothly, as errors from sag, coiling and backlash do along
    /// a quasi-static path, and still reaches the envelope `+-e(tau)` (the arcsine
    /// law of `sin(theta)` has its mass at +-1, so bin peaks recover `e`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation_time: Option<f64>,
}

fn check_correlation(t: Option<f64>) -> Result<(), String> {
    match t {
        Some(t) if !(t.is_finite() && t > 0.0) => Err(format!(
            "`correlation_time` = {t} must be a positive time in s (omit it for white noise)"
        )),
        _ => Ok(()),
    }
}

#[typetag::serde(name = "tension_noise")]
impl Effect for TensionNoise {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        self.channel.channels(robot)
    }
    fn origin(&self) -> &'static str {
        "at low tension, sag and backlash degrade cable-length and swivel-angle readings (the tension-aware paper)"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        if !matches!(
            self.channel,
            ChannelGroup::Length | ChannelGroup::Swivel | ChannelGroup::Laser
        ) {
            return Err("`channel` must be `length`, `swivel` or `laser`".into());
        }
        per_cable(ctx.robot, &self.envelopes, "envelopes")?;
        let (max, unit) = if self.channel == ChannelGroup::Swivel {
            (std::f64::consts::PI, "rad")
        } else {
            (MAX_LENGTH_ERROR, "m")
        };
        envelope_within(ctx.robot, &self.envelopes, "envelopes", max, unit)?;
        check_correlation(self.correlation_time)?;
        p.tension_noise.push(TensionNoiseParams {
            group: self.channel,
            envelopes: self.envelopes.clone(),
            stream: ctx.stream,
            correlation_time: self.correlation_time,
        });
        Ok(())
    }
}

/// `payload`: a mass added to the platform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity in the platform frame (m).
    pub center_of_gravity: [f64; 3],
    /// `true` (default): added after homing, as in the DCLM experiment.
    #[serde(default = "default_true")]
    pub after_homing: bool,
}

#[typetag::serde(name = "payload")]
impl Effect for Payload {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        let mut v = Signal::physical(robot);
        v.push(Signal::Payload);
        v
    }
    fn origin(&self) -> &'static str {
        "an external load on the platform (the DCLM experiment's 73 kg) changes every tension and stretches the cables"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), String> {
        nonneg(&[self.mass], "mass")?;
        finite(&self.center_of_gravity, "center_of_gravity")?;
        let carry: f64 = ctx.robot.cables.iter().map(|c| c.tension_max).sum::<f64>() / 9.80665;
        if self.mass > carry {
            return Err(format!(
                "`mass` = {} kg is more than the {carry:.1} kg all cables at their `tension_max` could hold (plausible range 0..{carry:.1} kg); give the payload in kg",
                show(self.mass)
            ));
        }
        within(
            &self.center_of_gravity,
            "center_of_gravity",
            10.0,
            "m",
            "assumed: a payload's centre of gravity lies within metres of the platform",
        )?;
        if p.payload.is_some() {
            return Err("a scenario takes one `payload` effect; merge them into one".into());
        }
        p.payload = Some(PayloadParams {
            mass: self.mass,
            center_of_gravity: Vector3::from(self.center_of_gravity),
            after_homing: self.after_homing,
        });
        Ok(())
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
