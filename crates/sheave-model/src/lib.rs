//! # sheave-model
//!
//! Robot descriptions, validation and kinematics for cable-driven parallel robots
//! (CDPRs): the bottom layer of sheave. See `docs/kinematics.md` for the mathematics.
//!
//! - [`pose`]: pose, roll-pitch-yaw rotation, angle wrapping, pose-Jacobian helpers.
//! - [`cable`]: the swivel-pulley model and the point anchor for one cable.
//! - [`robot`]: the validated robot model.
//! - [`description`]: the TOML schema of `robots/*.toml` and its validation.
//! - [`error`]: the one located error (what, where, how to fix) of every crate.
//! - [`signal`]: the dataset signals (what a log's column holds) and channel groups.
//! - [`tension_law`]: the four forms of a function of cable tension, shared by the
//!   simulator's noise envelopes and the estimator's error models.
//! - [`dataset`]: the one columnar dataset (CSV reader, in-memory builder, writer).
//! - [`interference`]: the closest approach of every pair of cables at a pose.
//! - [`jacobian_check`]: analytic derivatives against central finite differences.

#![deny(missing_docs)]

pub mod cable;
pub mod dataset;
pub mod description;
pub mod error;
pub mod interference;
pub mod jacobian_check;
pub mod pose;
pub mod robot;
pub mod signal;
pub mod tension_law;

pub use cable::{CableState, FrameAnchor, GeometryError, Parts, PointAnchor, SwivelPulley};
pub use dataset::Dataset;
pub use error::{Error, Location};
pub use interference::{CABLE_CLEARANCE, CablePair, CableSegment};
pub use pose::{
    COORDINATE_NAMES, Pose, PoseFrame, PoseParseError, PoseVector, rotation_angle, rotation_rpy,
    rpy_from_rotation, wrap_angle,
};
pub use robot::{
    Ahrs, Cable, CableSensors, Coordinate, Encoder, GeometryOffsets, Laser, LoadCell, Platform,
    Robot, RobotClass, SwivelEncoder, Tracker,
};
pub use signal::{ChannelGroup, Signal};
pub use tension_law::TensionLaw;
