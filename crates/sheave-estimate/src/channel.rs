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
use sheave_model::{CableState, Error, GeometryError, Parts, PoseFrame, PoseVector, Robot, Signal};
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
    /// The state's parts to compute, per cable; a cable past its end gets all.
    parts: &'a [Parts],
}

impl<'a> EvalContext<'a> {
    /// A context at pose `x`; `cache` must hold one slot per cable and is cleared here.
    pub fn new(
        robot: &'a Robot,
        x: &PoseVector,
        cache: &'a mut [Option<(CableState, Vector3<f64>)>],
    ) -> Self {
        Self::with_parts(robot, x, cache, &[])
    }

    /// A context whose cable `k` (1-based) computes only the parts `parts[k - 1]` of
    /// its state ([`Parts`]; the others read as NaN), every part for a cable past the
    /// end of `parts`. For a problem whose channels are known to read no more (the
    /// estimator's built-in channels; [`Builtin::parts`]).
    pub fn with_parts(
        robot: &'a Robot,
        x: &PoseVector,
        cache: &'a mut [Option<(CableState, Vector3<f64>)>],
        parts: &'a [Parts],
    ) -> Self {
        cache.iter_mut().for_each(|c| *c = None);
        EvalContext {
            robot,
            frame: PoseFrame::new(x),
            x: *x,
            cache,
            parts,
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
    ///
    /// An index the robot does not have (0, or above its cable count) is
    /// [`GeometryError::NoSuchCable`], never a panic: a channel's `check` should refuse
    /// it at load, and one that does not still cannot crash a solve.
    #[inline]
    pub fn cable(&mut self, index: usize) -> Result<CableView<'_>, GeometryError> {
        let k = index.wrapping_sub(1);
        if k >= self.cache.len() {
            return Err(GeometryError::NoSuchCable {
                cable: index,
                count: self.robot.cable_count(),
            });
        }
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
        let Some(cable) = self.robot.cables().get(k) else {
            // A cache with more slots than the robot has cables.
            return Err(GeometryError::NoSuchCable {
                cable: k + 1,
                count: self.robot.cable_count(),
            });
        };
        let slot = &mut self.cache[k];
        // One inlined copy of the evaluation per set of parts a built-in channel
        // asks for, so that each is compiled with its parts constant (no tests); a
        // cable read by channels asking for different parts gets every part.
        let f = &self.frame;
        *slot = Some(match self.parts.get(k).copied().unwrap_or(Parts::ALL) {
            Parts::NONE => cable.evaluate_parts(f, Parts::NONE),
            Parts::SWIVEL => cable.evaluate_parts(f, Parts::SWIVEL),
            Parts::STRAIGHT_GRADIENT => cable.evaluate_parts(f, Parts::STRAIGHT_GRADIENT),
            _ => cable.evaluate_parts(f, Parts::ALL),
        }?);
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

/// The cable-state parts (per cable, in cable order) that the built-in channels
/// `channels` read: what [`EvalContext::with_parts`] needs to evaluate for them.
///
/// ```
/// use sheave_estimate::channel::{Builtin, parts_read};
/// use sheave_model::Parts;
/// let parts = parts_read([Builtin::CableLength(1), Builtin::SwivelAngle(2), Builtin::Ahrs(0)], 3);
/// assert_eq!(parts, [Parts::NONE, Parts::SWIVEL, Parts::NONE]);
/// ```
pub fn parts_read(channels: impl IntoIterator<Item = Builtin>, cables: usize) -> Vec<Parts> {
    let mut parts = vec![Parts::NONE; cables];
    for (cable, p) in channels.into_iter().filter_map(|b| b.parts()) {
        if let Some(slot) = parts.get_mut(cable.wrapping_sub(1)) {
            *slot = slot.with(p);
        }
    }
    parts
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
    /// The cable (1-based) whose state this channel reads and the optional parts of
    /// that state it needs ([`Parts`]); `None` for a channel that reads no cable.
    pub fn parts(&self) -> Option<(usize, Parts)> {
        match *self {
            Builtin::CableLength(c) => Some((c, Parts::NONE)),
            Builtin::SwivelAngle(c) => Some((c, Parts::SWIVEL)),
            Builtin::Laser(c, _) => Some((c, Parts::STRAIGHT_GRADIENT)),
            Builtin::Ahrs(_) => None,
        }
    }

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

    /// Checks that the robot has what this channel needs (cable, sensor, pulley). The
    /// error says what is missing and how to fix it, unplaced
    /// ([`Error::unplaced`]): the loader of an error-model file places it at the
    /// channel's `measure` entry.
    fn check(&self, robot: &Robot) -> Result<(), Error>;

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

/// Checks that `robot` has cable `cable` (1-based), for a channel's
/// [`Channel::check`]; `what` names the channel type.
pub fn check_cable(robot: &Robot, cable: usize, what: &str) -> Result<(), Error> {
    if robot.cable(cable).is_none() {
        return Err(Error::unplaced(
            format!(
                "{what} names cable {cable}, but robot `{}` has cables 1 to {}",
                robot.name(),
                robot.cable_count()
            ),
            "name a cable by its `index` in the robot file (docs/error-models.md)",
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
        Signal::Length(self.cable).column()
    }
    fn measurement_column(&self) -> String {
        self.label()
    }
    fn aux_column(&self) -> Option<String> {
        Some(Signal::Tension(self.cable).column())
    }
    fn check(&self, robot: &Robot) -> Result<(), Error> {
        check_cable(robot, self.cable, "cable_length")?;
        if robot
            .cable(self.cable)
            .is_some_and(|c| c.sensors.encoder.is_none())
        {
            return Err(Error::unplaced(
                format!(
                    "cable {} has no [cable.encoder] in the robot file",
                    self.cable
                ),
                "add the cable's [cable.encoder] to the robot file, or drop the channel",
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
        Signal::Swivel(self.cable).column()
    }
    fn residual_kind(&self) -> ResidualKind {
        ResidualKind::Angle
    }
    fn measurement_column(&self) -> String {
        self.label()
    }
    fn aux_column(&self) -> Option<String> {
        Some(Signal::Tension(self.cable).column())
    }
    fn check(&self, robot: &Robot) -> Result<(), Error> {
        check_cable(robot, self.cable, "swivel_angle")?;
        let c = robot.cable(self.cable).expect("checked");
        if c.sensors.swivel_encoder.is_none() {
            return Err(Error::unplaced(
                format!(
                    "cable {} has no [cable.swivel_encoder] in the robot file (a point anchor has none)",
                    self.cable
                ),
                "add the cable's [cable.swivel_encoder] to the robot file, or drop the channel",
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
        Signal::Laser(self.cable).column()
    }
    fn measurement_column(&self) -> String {
        self.label()
    }
    fn aux_column(&self) -> Option<String> {
        Some(Signal::Tension(self.cable).column())
    }
    fn check(&self, robot: &Robot) -> Result<(), Error> {
        check_cable(robot, self.cable, "laser_length")?;
        if self.offset.is_none()
            && robot
                .cable(self.cable)
                .is_some_and(|c| c.sensors.laser.is_none())
        {
            return Err(Error::unplaced(
                format!(
                    "cable {} has no [cable.laser] in the robot file and the channel gives no offset",
                    self.cable
                ),
                "add the cable's [cable.laser] to the robot file, or give the channel an `offset` (m)",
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
    ($name:ident, $tag:literal, $axis:expr, $doc:literal) => {
        #[doc = $doc]
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {}

        #[typetag::serde(name = $tag)]
        impl Channel for $name {
            fn label(&self) -> String {
                Signal::AHRS[$axis].column()
            }
            fn residual_kind(&self) -> ResidualKind {
                ResidualKind::Angle
            }
            fn measurement_column(&self) -> String {
                self.label()
            }
            fn check(&self, robot: &Robot) -> Result<(), Error> {
                if robot.ahrs().is_none() {
                    return Err(Error::unplaced(
                        format!("robot `{}` has no [ahrs] table", robot.name()),
                        "add an [ahrs] table to the robot file, or drop the channel",
                    ));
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
    0,
    "AHRS roll (column `roll`): the platform's roll angle."
);
ahrs_channel!(
    AhrsPitch,
    "ahrs_pitch",
    1,
    "AHRS pitch (column `pitch`): the platform's pitch angle."
);
ahrs_channel!(
    AhrsYaw,
    "ahrs_yaw",
    2,
    "AHRS yaw (column `yaw`): the platform's yaw angle."
);

#[cfg(test)]
mod tests {
    use super::*;

    /// A channel asking for cable 0, or one past the last, gets a typed error, not a
    /// panic (the index is 1-based; a user channel may get it wrong).
    #[test]
    fn a_cable_the_robot_lacks_is_an_error_not_a_panic() {
        let robot = Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/irma4u.toml"
        ))
        .unwrap();
        let n = robot.cable_count();
        let x = robot.home().to_vector();
        let mut cache = vec![None; n];
        let mut ctx = EvalContext::new(&robot, &x, &mut cache);
        for bad in [0, n + 1, usize::MAX] {
            let e = ctx.cable(bad).map(|_| ()).unwrap_err();
            assert_eq!(
                e,
                GeometryError::NoSuchCable {
                    cable: bad,
                    count: n
                }
            );
            assert!(
                e.to_string().contains(&format!("cables are 1 to {n}")),
                "{e}"
            );
        }
        assert!(ctx.cable(n).is_ok() && ctx.cable(1).is_ok());
        // A cache longer than the robot's cables.
        let mut long = vec![None; n + 2];
        let mut ctx = EvalContext::new(&robot, &x, &mut long);
        let e = ctx.cable(n + 1).map(|_| ()).unwrap_err();
        assert_eq!(
            e,
            GeometryError::NoSuchCable {
                cable: n + 1,
                count: n
            }
        );
    }

    /// Every built-in channel predicts bit for bit the same with only the parts
    /// `parts_read` asks for as with every part, on each shipped robot (pulleys and
    /// point anchors), and a part left out reads as NaN, so a channel that read one
    /// it did not declare would fail loudly (a non-finite residual), never silently.
    #[test]
    fn the_parts_a_channel_declares_are_the_parts_it_reads() {
        for name in ["irma4u", "ipanema3", "robocrane"] {
            let robot = Robot::load(format!(
                "{}/../../robots/{name}.toml",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap();
            let n = robot.cable_count();
            let pulleys: Vec<bool> = robot
                .cables()
                .iter()
                .map(|c| c.anchor.radius() > 0.0)
                .collect();
            let mut channels = vec![Builtin::Ahrs(0), Builtin::Ahrs(1), Builtin::Ahrs(2)];
            for c in 1..=n {
                channels.push(Builtin::CableLength(c));
                channels.push(Builtin::Laser(c, 0.01));
                if pulleys[c - 1] {
                    channels.push(Builtin::SwivelAngle(c));
                }
            }
            let home = robot.home().to_vector();
            for (k, d) in [[0.0; 6], [0.05, -0.03, 0.02, 0.04, -0.03, 0.1]]
                .iter()
                .enumerate()
            {
                let x = home + PoseVector::from_row_slice(d);
                let (mut full_cache, mut lean_cache) = (vec![None; n], vec![None; n]);
                let mut full = EvalContext::new(&robot, &x, &mut full_cache);
                for b in &channels {
                    let parts = parts_read([*b], n);
                    let mut lean = EvalContext::with_parts(&robot, &x, &mut lean_cache, &parts);
                    let (hf, rf) = b.predict(&mut full).unwrap();
                    let (hl, rl) = b.predict(&mut lean).unwrap();
                    assert_eq!(hf.to_bits(), hl.to_bits(), "{name} pose {k} {b:?}");
                    assert_eq!(rf.map(f64::to_bits), rl.map(f64::to_bits), "{name} {b:?}");
                    if let Some((c, p)) = b.parts() {
                        let st = *lean.cable(c).unwrap().state;
                        if pulleys[c - 1] {
                            assert_eq!(
                                st.exit_point.x.is_nan(),
                                !p.contains(Parts::POINTS),
                                "{name} {b:?}"
                            );
                            assert_eq!(
                                st.straight_gradient.x.is_nan(),
                                !p.contains(Parts::STRAIGHT_GRADIENT)
                            );
                            assert_eq!(
                                st.swivel_angle.is_some_and(f64::is_nan),
                                !p.contains(Parts::SWIVEL)
                            );
                        } else {
                            // A point anchor computes everything.
                            assert_eq!(st, *full.cable(c).unwrap().state);
                        }
                    }
                }
            }
        }
    }
}
