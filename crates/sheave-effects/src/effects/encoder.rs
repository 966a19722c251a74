//! Effects of the winch and its encoder: the transmission ratio and the homing
//! offset, each either in the reading or inside the position loop.

use super::bad;
use super::{
    ApplyContext, Effect, MAX_LENGTH_ERROR, Perturbations, Signal, finite, nonzero_cables,
    per_cable, within,
};
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

fn default_false() -> bool {
    false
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        per_cable(ctx.robot, &self.errors, "errors")?;
        finite(&self.errors, "errors")?;
        if let Some(k) = self.errors.iter().position(|&x| x <= -0.5 || x >= 0.5) {
            return Err(bad(
                format!(
                    "`errors[{k}]` = {} is not a plausible relative ratio error",
                    self.errors[k]
                ),
                "give a fraction like 0.02",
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
