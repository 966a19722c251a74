//! Effects of the cable as a member: elasticity (with the toe region of fibre
//! ropes), sag under its own weight, and creep under load (docs/effects.md).

use super::{ApplyContext, CreepParams, Effect, Perturbations, Signal, finite, nonneg, per_cable};
use super::{PARAMS_HINT, bad};
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        per_cable(ctx.robot, &self.stiffness, "stiffness")?;
        finite(&self.stiffness, "stiffness")?;
        if let Some(k) = self.stiffness.iter().position(|&x| x <= 0.0) {
            return Err(bad(
                format!("`stiffness[{k}]` must be positive (EA in N, e.g. 1e5)"),
                PARAMS_HINT,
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
                    return Err(bad(
                        format!("`toe_tension[{k}]` must be positive (N)"),
                        PARAMS_HINT,
                    ));
                }
                p.toe = Some(s.iter().copied().zip(t.iter().copied()).collect());
            }
            _ => {
                return Err(bad(
                    "give both `toe_strain` and `toe_tension`, or neither",
                    PARAMS_HINT,
                ));
            }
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        per_cable(ctx.robot, &self.weight_per_length, "weight_per_length")?;
        nonneg(&self.weight_per_length, "weight_per_length")?;
        p.sag = Some(self.weight_per_length.clone());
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        per_cable(ctx.robot, &self.compliance, "compliance")?;
        per_cable(ctx.robot, &self.retardation_time, "retardation_time")?;
        nonneg(&self.compliance, "compliance")?;
        finite(&self.retardation_time, "retardation_time")?;
        if let Some(k) = self.retardation_time.iter().position(|&t| t <= 0.0) {
            return Err(bad(
                format!("`retardation_time[{k}]` must be positive (s)"),
                PARAMS_HINT,
            ));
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
