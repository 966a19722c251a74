//! The validated robot model the estimator and simulator work on.
//!
//! A [`Robot`] is built from a TOML description by [`crate::description`]; every
//! invariant listed there holds for every `Robot` value.

use crate::cable::{CableState, FrameAnchor, GeometryError, Parts};
use crate::error::{Error, Location};
use crate::pose::{Pose, PoseFrame, PoseVector};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;

/// One of the six pose coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coordinate {
    /// Position x (m).
    X,
    /// Position y (m).
    Y,
    /// Position z (m).
    Z,
    /// Roll (rad).
    Roll,
    /// Pitch (rad).
    Pitch,
    /// Yaw (rad).
    Yaw,
}

impl Coordinate {
    /// All six, in pose-vector order.
    pub const ALL: [Coordinate; 6] = [
        Coordinate::X,
        Coordinate::Y,
        Coordinate::Z,
        Coordinate::Roll,
        Coordinate::Pitch,
        Coordinate::Yaw,
    ];

    /// Position of this coordinate in the pose vector.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name used in files (`x`, ..., `yaw`).
    pub fn name(self) -> &'static str {
        crate::pose::COORDINATE_NAMES[self as usize]
    }

    /// Parses a file name of a coordinate.
    pub fn parse(s: &str) -> Option<Coordinate> {
        Coordinate::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// The robot's class, derived from its cables and the platform's six degrees of freedom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotClass {
    /// Fewer cables than degrees of freedom: some coordinates are set by statics.
    UnderActuated,
    /// As many cables as degrees of freedom.
    FullyActuated,
    /// More cables than degrees of freedom (redundantly constrained).
    OverConstrained,
}

impl fmt::Display for RobotClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RobotClass::UnderActuated => "under-actuated",
            RobotClass::FullyActuated => "fully actuated",
            RobotClass::OverConstrained => "over-constrained",
        })
    }
}

/// Mass properties of the platform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Platform {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity G in the platform frame (m).
    pub center_of_gravity: Vector3<f64>,
    /// Inertia about G in the platform frame (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// Winch encoder: `length = zero + sign * ratio * counts` (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Encoder {
    /// Transmission ratio (m per count).
    pub ratio: f64,
    /// +1 or -1: whether counts grow as the cable pays out.
    pub sign: f64,
    /// Cable length at zero counts (m), set by homing.
    pub zero: f64,
}

/// Encoder on a pulley's swivel axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwivelEncoder {
    /// Resolution (rad per count).
    pub resolution: f64,
}

/// Load cell measuring the cable tension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoadCell {
    /// Stated accuracy (N).
    pub accuracy: f64,
}

/// Laser distance sensor measuring the straight cable segment (DCLM paper, Eq. 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Laser {
    /// `l_off1 + l_off2` (m), set at the home pose: straight length = laser + offset.
    pub offset: f64,
    /// Repeatability, 1 sigma (m).
    pub repeatability: f64,
    /// Accuracy bound (m) for the range it applies to.
    pub accuracy: f64,
    /// Output period (s).
    pub period: f64,
}

/// Sensors fitted to one cable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CableSensors {
    /// Winch encoder (cable length).
    pub encoder: Option<Encoder>,
    /// Swivel-angle encoder (pulley anchors only).
    pub swivel_encoder: Option<SwivelEncoder>,
    /// Load cell (tension).
    pub load_cell: Option<LoadCell>,
    /// Laser direct cable-length sensor.
    pub laser: Option<Laser>,
}

/// One cable: where it leaves the frame, where it grips the platform, what it is made
/// of and what measures it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cable {
    /// Index, starting at 1 as in the papers.
    pub index: usize,
    /// Frame anchor (swivel pulley or point).
    pub anchor: FrameAnchor,
    /// Platform anchor a' in the platform frame (m).
    pub platform_anchor: Vector3<f64>,
    /// Axial stiffness EA (N).
    pub stiffness: f64,
    /// Weight per unit length (N/m).
    pub weight_per_length: f64,
    /// Smallest admissible tension (N).
    pub tension_min: f64,
    /// Largest admissible tension (N).
    pub tension_max: f64,
    /// Sensors on this cable.
    pub sensors: CableSensors,
}

/// AHRS (inclinometer) on the platform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ahrs {
    /// Sensor model, informative.
    pub model: String,
    /// Stated accuracy of roll, pitch, yaw (rad).
    pub accuracy: Vector3<f64>,
}

/// External tracker providing ground truth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tracker {
    /// Tracker model, informative.
    pub model: String,
    /// Position accuracy (m).
    pub position_accuracy: f64,
    /// Rotation accuracy (rad).
    pub rotation_accuracy: f64,
}

/// A validated cable-driven parallel robot.
///
/// A `Robot` can only be made valid: by [`Robot::load`] or [`Robot::from_toml_str`]
/// from a description file (`docs/robots.md`), which check every value at its file
/// position, or from a valid robot by [`Robot::with_geometry_offsets`], which checks
/// the perturbed geometry again. Its fields are read through accessors, so no later
/// code can break what validation established (cables in index order, finite values in
/// their plausible ranges, a home pose where every cable's geometry is defined).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) platform: Platform,
    pub(crate) actuated: Vec<Coordinate>,
    pub(crate) cables: Vec<Cable>,
    pub(crate) ahrs: Option<Ahrs>,
    pub(crate) tracker: Option<Tracker>,
    pub(crate) home: Pose,
}

/// Offsets of a robot's geometry from its description, per cable in index order (the
/// geometry effects of `docs/effects.md`): a platform-anchor offset in the platform
/// frame, a frame-anchor offset (the pulley centre `d`, or a point anchor's position)
/// in the world frame, and a pulley-radius offset (ignored for point anchors), all m.
#[derive(Clone, Copy, Debug)]
pub struct GeometryOffsets<'a> {
    /// Platform-anchor offsets `a'` (m).
    pub platform_anchor: &'a [Vector3<f64>],
    /// Frame-anchor offsets (m).
    pub frame_anchor: &'a [Vector3<f64>],
    /// Pulley-radius offsets (m).
    pub pulley_radius: &'a [f64],
}

impl Robot {
    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Platform mass properties.
    pub fn platform(&self) -> &Platform {
        &self.platform
    }

    /// The coordinates the winches control (all six unless under-actuated).
    pub fn actuated(&self) -> &[Coordinate] {
        &self.actuated
    }

    /// Cables, in index order (`cables()[k].index == k + 1`).
    pub fn cables(&self) -> &[Cable] {
        &self.cables
    }

    /// AHRS, if fitted.
    pub fn ahrs(&self) -> Option<&Ahrs> {
        self.ahrs.as_ref()
    }

    /// External tracker, if present.
    pub fn tracker(&self) -> Option<&Tracker> {
        self.tracker.as_ref()
    }

    /// Home pose: where encoders are zeroed, the default pose of summaries and the
    /// estimator's documented cold-start guess.
    pub fn home(&self) -> &Pose {
        &self.home
    }

    /// This robot with its geometry moved by `offsets`, checked again: every offset
    /// finite, one per cable, every moved point within [`MAX_COORDINATE`], every pulley
    /// radius positive and within [`MAX_PULLEY_RADIUS`], no two cables between the
    /// same points, the platform anchors not all at one point (the same checks and
    /// messages as the robot file's), and the geometry defined at the home pose. `what` names the source of the offsets in errors (an effects
    /// file, "the effect parameters").
    ///
    /// [`MAX_COORDINATE`]: crate::description::limits::MAX_COORDINATE
    /// [`MAX_PULLEY_RADIUS`]: crate::description::limits::MAX_PULLEY_RADIUS
    ///
    /// ```
    /// # let robot = sheave_model::Robot::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/irma4u.toml")).unwrap();
    /// use nalgebra::Vector3;
    /// let n = robot.cable_count();
    /// let mut d = vec![Vector3::zeros(); n];
    /// d[0].z = 0.002; // the first pulley 2 mm higher
    /// let zero = vec![Vector3::zeros(); n];
    /// let moved = robot
    ///     .with_geometry_offsets(&sheave_model::GeometryOffsets {
    ///         platform_anchor: &zero,
    ///         frame_anchor: &d,
    ///         pulley_radius: &vec![0.0; n],
    ///     }, "a test")
    ///     .unwrap();
    /// assert!(moved.cables()[0].anchor.entry_point().z > robot.cables()[0].anchor.entry_point().z);
    /// ```
    pub fn with_geometry_offsets(
        &self,
        offsets: &GeometryOffsets<'_>,
        what: &str,
    ) -> Result<Robot, Error> {
        use crate::description::limits::{MAX_COORDINATE, MAX_PULLEY_RADIUS};
        let n = self.cables.len();
        let place = || Location::other(format!("{what}, robot `{}`", self.name));
        let lists = [
            ("platform-anchor", offsets.platform_anchor.len()),
            ("frame-anchor", offsets.frame_anchor.len()),
            ("pulley-radius", offsets.pulley_radius.len()),
        ];
        if let Some((which, m)) = lists.iter().find(|(_, m)| *m != n) {
            return Err(Error::new(
                place(),
                format!("{m} {which} offsets for a robot of {n} cables"),
                "give one offset per cable, in index order",
            ));
        }
        let far = |v: &Vector3<f64>| !v.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE);
        let mut moved = self.clone();
        for (k, c) in moved.cables.iter_mut().enumerate() {
            let i = c.index;
            c.platform_anchor += offsets.platform_anchor[k];
            if far(&c.platform_anchor) {
                return Err(Error::new(
                    place(),
                    format!(
                        "the platform anchor of cable {i} moves to {:?} m, not a finite point within {MAX_COORDINATE} m",
                        c.platform_anchor.as_slice()
                    ),
                    "give finite platform-anchor offsets of a real machine's size (m)",
                ));
            }
            let point = match &mut c.anchor {
                FrameAnchor::SwivelPulley(sp) => {
                    sp.d += offsets.frame_anchor[k];
                    sp.r += offsets.pulley_radius[k];
                    if !(sp.r > 0.0 && sp.r <= MAX_PULLEY_RADIUS) {
                        return Err(Error::new(
                            place(),
                            format!(
                                "the pulley radius of cable {i} becomes {} m (offset {} m), outside (0, {MAX_PULLEY_RADIUS}] m",
                                sp.r, offsets.pulley_radius[k]
                            ),
                            "keep the pulley-radius offset above minus the nominal radius",
                        ));
                    }
                    sp.d
                }
                FrameAnchor::Point(pa) => {
                    pa.position += offsets.frame_anchor[k];
                    pa.position
                }
            };
            if far(&point) {
                return Err(Error::new(
                    place(),
                    format!(
                        "the frame anchor of cable {i} moves to {:?} m, not a finite point within {MAX_COORDINATE} m",
                        point.as_slice()
                    ),
                    "give finite frame-anchor offsets of a real machine's size (m)",
                ));
            }
        }
        // The checks of the file that offsets can break (docs/robots.md): no two cables
        // between the same points, platform anchors not all at one point.
        use crate::description::{
            coincide_message, duplicate_cables, duplicate_message, platform_anchors_coincide,
        };
        if let Some((a, b)) = duplicate_cables(&moved.cables) {
            return Err(Error::new(
                place(),
                duplicate_message(&moved.cables[a], &moved.cables[b]),
                "give offsets that keep every cable's anchors apart",
            ));
        }
        if platform_anchors_coincide(&moved.cables) {
            return Err(Error::new(
                place(),
                coincide_message(&moved.cables),
                "give platform-anchor offsets that keep the anchors spread",
            ));
        }
        if let Err(e) = moved.inverse_kinematics(&moved.home) {
            return Err(Error::new(
                place(),
                format!("the geometry is undefined at the home pose once moved: {e}"),
                "give smaller geometry offsets",
            ));
        }
        Ok(moved)
    }

    /// The region a pose of this robot can plausibly lie in, as the lower and upper
    /// corners of an axis-aligned box (m): the box of the frame anchors' entry points
    /// and the home position, grown by its largest side on every side. Assumed: a
    /// platform farther from its frame than the frame's own size is not a pose of
    /// this robot (a wrong file, a wrong unit, a diverged solve). The estimator flags
    /// estimates outside it; trajectories are refused when they leave it.
    pub fn plausible_region(&self) -> [Vector3<f64>; 2] {
        let mut lo = self.home.position;
        let mut hi = lo;
        for c in &self.cables {
            let d = c.anchor.entry_point();
            lo = lo.inf(&d);
            hi = hi.sup(&d);
        }
        let grow = (hi - lo).max();
        [lo.add_scalar(-grow), hi.add_scalar(grow)]
    }

    /// The robot's class, from its cable count against the platform's six DoF.
    pub fn class(&self) -> RobotClass {
        match self.cables.len() {
            n if n < 6 => RobotClass::UnderActuated,
            6 => RobotClass::FullyActuated,
            _ => RobotClass::OverConstrained,
        }
    }

    /// Number of cables.
    pub fn cable_count(&self) -> usize {
        self.cables.len()
    }

    /// The cable with 1-based index `index`.
    pub fn cable(&self, index: usize) -> Option<&Cable> {
        index.checked_sub(1).and_then(|k| self.cables.get(k))
    }

    /// Inverse kinematics of every cable at `pose`.
    pub fn inverse_kinematics(&self, pose: &Pose) -> Result<Vec<CableState>, GeometryError> {
        let frame = PoseFrame::new(&pose.to_vector());
        self.cables
            .iter()
            .map(|c| c.evaluate(&frame).map(|(s, _)| s))
            .collect()
    }

    /// Cable lengths (D to A) at `pose`.
    pub fn cable_lengths(&self, pose: &Pose) -> Result<Vec<f64>, GeometryError> {
        Ok(self
            .inverse_kinematics(pose)?
            .into_iter()
            .map(|s| s.length)
            .collect())
    }

    /// World position of the platform's centre of gravity at `pose`.
    pub fn center_of_gravity(&self, pose: &Pose) -> Vector3<f64> {
        pose.transform_point(&self.platform.center_of_gravity)
    }
}

impl Cable {
    /// Evaluates this cable at a pose frame; also returns the rotated platform-anchor
    /// offset `R a'` that pose-Jacobian rows need (see [`PoseFrame::point_gradient_row`]).
    #[inline(always)]
    pub fn evaluate(&self, frame: &PoseFrame) -> Result<(CableState, Vector3<f64>), GeometryError> {
        self.evaluate_parts(frame, Parts::ALL)
    }

    /// [`Cable::evaluate`] computing only `parts` of the state's optional parts (the
    /// others are NaN; [`Parts`]).
    #[inline(always)]
    pub fn evaluate_parts(
        &self,
        frame: &PoseFrame,
        parts: Parts,
    ) -> Result<(CableState, Vector3<f64>), GeometryError> {
        let (a, offset) = frame.point(&self.platform_anchor);
        self.anchor
            .evaluate_parts(&a, self.index, parts)
            .map(|s| (s, offset))
    }

    /// Cable length and its pose-Jacobian row at pose `x`.
    pub fn length_and_jacobian(&self, x: &PoseVector) -> Result<(f64, [f64; 6]), GeometryError> {
        let frame = PoseFrame::new(x);
        let (st, off) = self.evaluate(&frame)?;
        Ok((
            st.length,
            frame.point_gradient_row(&st.length_gradient, &off),
        ))
    }

    /// Swivel angle and its pose-Jacobian row at pose `x`; `None` for a point anchor.
    pub fn swivel_and_jacobian(
        &self,
        x: &PoseVector,
    ) -> Result<Option<(f64, [f64; 6])>, GeometryError> {
        let frame = PoseFrame::new(x);
        let (st, off) = self.evaluate(&frame)?;
        Ok(st
            .swivel_angle
            .map(|s| (s, frame.point_gradient_row(&st.swivel_gradient, &off))))
    }

    /// Straight segment `|a - b|` and its pose-Jacobian row at pose `x`.
    pub fn straight_and_jacobian(&self, x: &PoseVector) -> Result<(f64, [f64; 6]), GeometryError> {
        let frame = PoseFrame::new(x);
        let (st, off) = self.evaluate(&frame)?;
        Ok((
            st.straight_length,
            frame.point_gradient_row(&st.straight_gradient, &off),
        ))
    }

    /// Wrap angle and its pose-Jacobian row at pose `x` (zero row for a point anchor).
    pub fn wrap_and_jacobian(&self, x: &PoseVector) -> Result<(f64, [f64; 6]), GeometryError> {
        let frame = PoseFrame::new(x);
        let (st, off) = self.evaluate(&frame)?;
        let g = st.wrap_gradient(self.anchor.radius());
        Ok((st.wrap_angle, frame.point_gradient_row(&g, &off)))
    }
}
