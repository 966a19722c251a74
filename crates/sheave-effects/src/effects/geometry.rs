//! Geometry calibration effects: frame anchors (pulleys), platform anchors and
//! pulley radii not where the robot file says.

use super::bad;
use super::{
    ApplyContext, Effect, MAX_LENGTH_ERROR, Perturbations, Signal, finite, per_cable, within,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

fn vec3s(robot: &Robot, v: &[[f64; 3]], key: &str) -> Result<Vec<Vector3<f64>>, Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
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
    fn apply(&self, ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        per_cable(ctx.robot, &self.errors, "errors")?;
        finite(&self.errors, "errors")?;
        for (k, c) in ctx.robot.cables().iter().enumerate() {
            let r = c.anchor.radius();
            if self.errors[k] != 0.0 && r == 0.0 {
                return Err(bad(
                    format!("cable {} has a point anchor (no pulley)", c.index),
                    format!("set `errors[{k}] = 0`"),
                ));
            }
            if r + p.pulley_radius[k] + self.errors[k] <= 0.0 {
                return Err(bad(
                    format!(
                        "`errors[{k}]` makes the radius of cable {} non-positive",
                        c.index
                    ),
                    format!("give an error above -{r} m"),
                ));
            }
        }
        for (a, b) in p.pulley_radius.iter_mut().zip(&self.errors) {
            *a += b;
        }
        Ok(())
    }
}
