//! Noise effects not tied to one sensor's calibration: the ground-truth tracker's
//! noise and noise whose bound follows a tension-dependent envelope.

use super::{
    ApplyContext, ChannelGroup, Effect, MAX_ANGLE_ERROR, MAX_LENGTH_ERROR, Perturbations, Signal,
    TensionNoiseParams, check_correlation, envelope_within, nonneg, per_cable, within,
};
use super::{PARAMS_HINT, bad};
use crate::envelope::Envelope;
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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

#[typetag::serde(name = "tension_noise")]
impl Effect for TensionNoise {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        self.channel.channels(robot)
    }
    fn origin(&self) -> &'static str {
        "at low tension, sag and backlash degrade cable-length and swivel-angle readings (the tension-aware paper)"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        if !matches!(
            self.channel,
            ChannelGroup::Length | ChannelGroup::Swivel | ChannelGroup::Laser
        ) {
            return Err(bad(
                "`channel` must be `length`, `swivel` or `laser`",
                PARAMS_HINT,
            ));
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
