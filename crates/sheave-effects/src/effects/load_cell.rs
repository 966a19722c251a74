//! Effects of the load cells: zero offset, gain error and noise.

use super::{
    ApplyContext, Effect, Perturbations, Signal, nonneg, nonzero_cables, per_cable, tension_scale,
    within,
};
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        per_cable(ctx.robot, &self.std, "std")?;
        nonneg(&self.std, "std")?;
        tension_scale(ctx.robot, &self.std, "std")?;
        p.load_cell_noise = Some((self.std.clone(), ctx.stream));
        Ok(())
    }
}
