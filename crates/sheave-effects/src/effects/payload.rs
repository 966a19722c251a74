//! A payload added to the platform.

use super::bad;
use super::{
    ApplyContext, Effect, PayloadParams, Perturbations, Signal, finite, nonneg, show, within,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

fn default_true() -> bool {
    true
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        nonneg(&[self.mass], "mass")?;
        finite(&self.center_of_gravity, "center_of_gravity")?;
        let carry: f64 = ctx
            .robot
            .cables()
            .iter()
            .map(|c| c.tension_max)
            .sum::<f64>()
            / 9.80665;
        if self.mass > carry {
            return Err(bad(
                format!(
                    "`mass` = {} kg is more than the {carry:.1} kg all cables at their `tension_max` could hold (plausible range 0..{carry:.1} kg)",
                    show(self.mass)
                ),
                "give the payload in kg",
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
            return Err(bad(
                "a scenario takes one `payload` effect",
                "merge them into one",
            ));
        }
        p.payload = Some(PayloadParams {
            mass: self.mass,
            center_of_gravity: Vector3::from(self.center_of_gravity),
            after_homing: self.after_homing,
        });
        Ok(())
    }
}
