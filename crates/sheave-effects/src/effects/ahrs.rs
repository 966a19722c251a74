//! Effects of the platform's AHRS: misalignment, bias, noise and yaw drift.

use super::{
    ApplyContext, Effect, MAX_ANGLE_ERROR, MAX_YAW_DRIFT_RATE, Perturbations, Signal,
    check_correlation, finite, nonneg, within,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::{Robot, rotation_rpy};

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
    fn apply(&self, _ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, _ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
