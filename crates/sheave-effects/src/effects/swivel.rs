//! Effects of the swivel-angle encoder: a zero offset and friction (a dead band).

use super::{
    ApplyContext, Effect, Perturbations, Signal, envelope_within, finite, nonzero_cables, per_cable,
};
use crate::envelope::Envelope;
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
            .cables()
            .iter()
            .map(|c| Signal::Swivel(c.index))
            .collect()
    }
    fn origin(&self) -> &'static str {
        "bearing friction and backlash of the swivel axis: a slack cable cannot turn the pulley, so the angle lags"
    }
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
