//! Measurement channels: what a sensor reads, the model's prediction of it at a pose,
//! and the prediction's pose-Jacobian row.
//!
//! Built in: [`CableLength`] (winch encoder, D to A, wrap included), [`SwivelAngle`],
//! [`AhrsRoll`], [`AhrsPitch`], [`AhrsYaw`] and [`LaserLength`] (the DCLM paper's
//! Eq. 2). The built-ins are lowered to [`Builtin`] so that the solve dispatches them
//! statically; a channel a user defines (implement [`Channel`] with
//! `#[typetag::serde]`, see `tests/custom_channel.rs`) is called through the trait.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave_model::{CableState, GeometryError, PoseFrame, PoseVector, Robot};
use std::fmt::Debug;

/// How a residual is formed from prediction and measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ResidualKind {
    /// `r = h - z`.
    Linear,
    /// `r = wrap(h - z)` into (-pi, pi].
    Angle,
}

/// A prediction failed: the geometry is undefined at the pose, or a user channel
/// reported its own failure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// Cable geometry undefined.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A user channel's own failure.
    #[error("channel `{channel}`: {message}")]
    Channel {
        /// Channel label.
        channel: String,
        /// What went wrong.
        message: String,
    },
}

/// Cable states at one pose, computed on first use and shared by every channel that
/// reads the same cable (length and swivel angle share one evaluation).
pub struct EvalContext<'a> {
    robot: &'a Robot,
    frame: PoseFrame,
    x: PoseVector,
    cache: &'a mut [Option<(CableState, Vector3<f64>)>],
}

impl<'a> EvalContext<'a> {
    /// A context at pose `x`; `cache` must hold one slot per cable and is cleared here.
    pub fn new(
        robot: &'a Robot,
        x: &PoseVector,
        cache: &'a mut [Option<(CableState, Vector3<f64>)>],
    ) -> Self {
        cache.iter_mut().for_each(|c| *c = None);
        EvalContext {
            robot,
            frame: PoseFrame::new(x),
            x: *x,
            cache,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        self.robot
    }

    /// The pose vector.
    pub fn pose(&self) -> &PoseVector {
        &self.x
    }

    /// Rotation and rate axes at the pose.
    pub fn frame(&self) -> &PoseFrame {
        &self.frame
    }

    /// State of cable `index` (1-based), computed on first use, read in place.
    #[inline]
    pub fn cable(&mut self, index: usize) -> Result<CableView<'_>, GeometryError> {
        let k = index - 1;
        // A cached cable (every channel of a cable but the first) is read inlined in
        // the caller; the two indexings below share one bounds check and one test of
        // the slot. The first channel of a cable evaluates it out of line (it is large;
        // docs/estimation.md, "Performance").
        if self.cache[k].is_some() {
            let Some((state, offset)) = &self.cache[k] else {
                unreachable!("tested above")
            };
            return Ok(CableView {
                state,
                offset,
                frame: &self.frame,
            });
        }
        self.fill(k)
    }

    #[inline(never)]
    fn fill(&mut self, k: usize) -> Result<CableView<'_>, GeometryError> {
        let slot = &mut self.cache[k];
        *slot = Some(self.robot.cables[k].evaluate(&self.frame)?);
        let Some((state, offset)) = slot else {
            unreachable!("filled above")
        };
        Ok(CableView {
            state,
            offset,
            frame: &self.frame,
        })
    }

    /// Pose-Jacobian row of a scalar of the platform point with offset `offset`.
    #[inline]
    pub fn row(&self, gradient: &Vector3<f64>, offset: &Vector3<f64>) -> [f64; 6] {
        self.frame.point_gradient_row(gradient, offset)
    }
}

/// One cable's state at the context's pose, borrowed from the context's cache.
#[derive(Clone, Copy, Debug)]
pub struct CableView<'c> {
    /// The cable's kinematic state.
    pub state: &'c CableState,
    /// Rotated platform-anchor offset `R a'`.
    pub offset: &'c Vector3<f64>,
    frame: &'c PoseFrame,
}

impl CableView<'_> {
    /// Pose-Jacobian row of a scalar of this cable's anchor with gradient `g`.
    #[inline]
    pub fn row(&self, g: &Vector3<f64>) -> [f64; 6] {
        self.frame.point_gradient_row(g, self.offset)
    }
}

/// Built-in channel kinds, evaluated by a `match` inside the solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Builtin {
    /// Cable length D to A of cable (1-based).
    CableLength(usize),
    /// Swivel angle of cable (1-based).
    SwivelAngle(usize),
    /// Laser: straight segment minus the offset of cable (1-based).
    Laser(usize, f64),
    /// AHRS angle: 0 roll, 1 pitch, 2 yaw.
    Ahrs(usize),
}

impl Builtin {
    /// Prediction and Jacobian row.
    #[inline(always)]
    pub fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), GeometryError> {
        match *self {
            Builtin::CableLength(c) => {
                let v = ctx.cable(c)?;
                Ok((v.state.length, v.row(&v.state.length_gradient)))
            }
            Builtin::SwivelAngle(c) => {
                let v = ctx.cable(c)?;
                // Validation guarantees a pulley anchor, so the angle exists.
                Ok((
                    v.state.swivel_angle.unwrap_or(0.0),
                    v.row(&v.state.swivel_gradient),
                ))
            }
            Builtin::Laser(c, offset) => {
                let v = ctx.cable(c)?;
                Ok((
                    v.state.straight_length - offset,
                    v.row(&v.state.straight_gradient),
                ))
            }
            Builtin::Ahrs(axis) => {
                let mut row = [0.0; 6];
                row[3 + axis] = 1.0;
                Ok((ctx.pose()[3 + axis], row))
            }
        }
    }
}

/// A measurement channel.
#[typetag::serde(tag = "type")]
pub trait Channel: Send + Sync + Debug {
    /// Short label for reports, e.g. `l_1`.
    fn label(&self) -> String;

    /// How the residual is formed.
    fn residual_kind(&self) -> ResidualKind {
        ResidualKind::Linear
    }

    /// Dataset column holding the measurement.
    fn measurement_column(&self) -> String;

    /// Dataset column holding the auxiliary signal for the error model (the cable's
    /// tension), if any.
    fn aux_column(&self) -> Option<String> {
        None
    }

    /// Checks that the robot has what this channel needs (cable, sensor, pulley).
    fn check(&self, robot: &Robot) -> Result<(), String>;

    /// Predicted measurement at the context's pose, and its pose-Jacobian row
    /// `d h / d [x, y, z, roll, pitch, yaw]`.
    fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError>;

    /// The built-in kind, if this is a built-in channel (for static dispatch inside
    /// the solve); `robot` supplies constants such as the laser offset.
    fn builtin(&self, robot: &Robot) -> Option<Builtin> {
        let _ = robot;
        None
    }
}

fn check_cable(robot: &Robot, cable: usize, what: &str) -> Result<(), String> {
    if robot.cable(cable).is_none() {
        return Err(format!(
            "{what} names cable {cable}, but robot `{}` has cables 1 to {}",
            robot.name,
            robot.cable_count()
        ));
    }
    Ok(())
}

/// Cable length from D to A (wrap included), as read from the winch encoder (column
/// `l_<cable>`); its error model reads the tension `tau_<cable>`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableLength {
    /// Cable index (1-based).
    pub cable: usize,
}

#[typetag::serde(name = "cable_length")]
impl Channel for CableLength {
    fn label(&self) -> String {
        format!("l_{}", self.cable)
    }
    fn measurement_column(&self) -> String {
        self.label()
    }
    fn aux_column(&self) -> Option<String> {
        Some(format!("tau_{}", self.cable))
    }
    fn check(&self, robot: &Robot) -> Result<(), String> {
        check_cable(robot, self.cable, "cable_length")?;
        if robot
            .cable(self.cable)
            .is_some_and(|c| c.sensors.encoder.is_none())
        {
            return Err(format!(
                "cable {} has no [cable.encoder] in the robot file",
                self.cable
            ));
        }
        Ok(())
    }
    fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError> {
        Ok(Builtin::CableLength(self.cable).predict(ctx)?)
    }
    fn builtin(&self, _robot: &Robot) -> Option<Builtin> {
        Some(Builtin::CableLength(self.cable))
    }
}

/// Swivel-pulley angle from its encoder (column `sigma_<cable>`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwivelAngle {
    /// Cable index (1-based).
    pub cable: usize,
}

#[typetag::serde(name = "swivel_angle")]
impl Channel for SwivelAngle {
    fn label(&self) -> String {
        format!("sigma_{}", self.cable)
    }
    fn residual_kind(&self) -> ResidualKind {
        ResidualKind::Angle
    }
    fn measurement_column(&self) -> String {
        self.label()
    }
    fn aux_column(&self) -> Option<String> {
        Some(format!("tau_{}", self.cable))
    }
    fn check(&self, robot: &Robot) -> Result<(), String> {
        check_cable(robot, self.cable, "swivel_angle")?;
        let c = robot.cable(self.cable).expect("checked");
        if c.sensors.swivel_encoder.is_none() {
            return Err(format!(
                "cable {} has no [cable.swivel_encoder] in the robot file (a point anchor has none)",
                self.cable
            ));
        }
        Ok(())
    }
    fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError> {
        Ok(Builtin::SwivelAngle(self.cable).predict(ctx)?)
    }
    fn builtin(&self, _robot: &Robot) -> Option<Builtin> {
        Some(Builtin::SwivelAngle(self.cable))
    }
}

/// Direct cable length from a laser distance sensor (the DCLM paper's Eq. 2):
/// `l = r beta + (l_off1 + l_off2) + laser`. With the wrap taken at the current
/// estimate, the residual `l(zeta) - l_hat` is `|a - b|(zeta) - offset - laser`, so the
/// channel predicts the raw laser reading `|a - b| - offset` (column `laser_<cable>`,
/// offset from `[cable.laser]`). The beam is taken parallel to the straight segment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserLength {
    /// Cable index (1-based).
    pub cable: usize,
    /// Offset override (m); the robot file's `laser.offset` when absent.
    #[serde(default)]
    pub offset: Option<f64>,
}

impl LaserLength {
    fn resolved_offset(&self, robot: &Robot) -> f64 {
        self.offset
            .or_else(|| {
                robot
                    .cable(self.cable)
                    .and_then(|c| c.sensors.laser.as_ref())
                    .map(|l| l.offset)
            })
            .unwrap_or(0.0)
    }
}

#[typetag::serde(name = "laser_length")]
impl Channel for LaserLength {
    fn label(&self) -> String {
        format!("laser_{}", self.cable)
    }
    fn measurement_column(&self) -> String {
        self.label()
    }
    fn aux_column(&self) -> Option<String> {
        Some(format!("tau_{}", self.cable))
    }
    fn check(&self, robot: &Robot) -> Result<(), String> {
        check_cable(robot, self.cable, "laser_length")?;
        if self.offset.is_none()
            && robot
                .cable(self.cable)
                .is_some_and(|c| c.sensors.laser.is_none())
        {
            return Err(format!(
                "cable {} has no [cable.laser] in the robot file and the channel gives no offset",
                self.cable
            ));
        }
        Ok(())
    }
    fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError> {
        let offset = self.resolved_offset(ctx.robot());
        Ok(Builtin::Laser(self.cable, offset).predict(ctx)?)
    }
    fn builtin(&self, robot: &Robot) -> Option<Builtin> {
        Some(Builtin::Laser(self.cable, self.resolved_offset(robot)))
    }
}

macro_rules! ahrs_channel {
    ($name:ident, $tag:literal, $col:literal, $axis:expr, $doc:literal) => {
        #[doc = $doc]
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {}

        #[typetag::serde(name = $tag)]
        impl Channel for $name {
            fn label(&self) -> String {
                $col.into()
            }
            fn residual_kind(&self) -> ResidualKind {
                ResidualKind::Angle
            }
            fn measurement_column(&self) -> String {
                $col.into()
            }
            fn check(&self, robot: &Robot) -> Result<(), String> {
                if robot.ahrs.is_none() {
                    return Err(format!("robot `{}` has no [ahrs] table", robot.name));
                }
                Ok(())
            }
            fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError> {
                Ok(Builtin::Ahrs($axis).predict(ctx)?)
            }
            fn builtin(&self, _robot: &Robot) -> Option<Builtin> {
                Some(Builtin::Ahrs($axis))
            }
        }
    };
}

ahrs_channel!(
    AhrsRoll,
    "ahrs_roll",
    "roll",
    0,
    "AHRS roll (column `roll`): the platform's roll angle."
);
ahrs_channel!(
    AhrsPitch,
    "ahrs_pitch",
    "pitch",
    1,
    "AHRS pitch (column `pitch`): the platform's pitch angle."
);
ahrs_channel!(
    AhrsYaw,
    "ahrs_yaw",
    "yaw",
    2,
    "AHRS yaw (column `yaw`): the platform's yaw angle."
);
