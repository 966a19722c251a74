//! # sheave-control
//!
//! Controllers of cable-driven parallel robots, run in closed loop with the simulator
//! (the DCLM paper, *Accuracy improvement for CDPRs based on direct cable length measurement sensors*):
//!
//! | piece | module |
//! |---|---|
//! | SICK DL50 laser distance sensor, first-order low-pass LPF1 | [`laser`] |
//! | forward kinematics of redundant robots (least squares, springs, cold start) | [`fk`] |
//! | standard IK controller, DCLM correction controller (Fig. 3, Eq. 3) | [`controller`] |
//! | static-grid experiment and trajectory tracking with the simulator | [`closed_loop`] |
//!
//! All quantities are SI (m, rad, s, N, kg). See `docs/reproductions/dclm.md`.
#![deny(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod closed_loop;
pub mod controller;
pub mod fk;
pub mod laser;

pub use closed_loop::{
    GridPlan, GridPoseResult, TrackingPlan, TrackingResult, run_grid, run_tracking,
};
pub use controller::{DclmConfig, DclmController, StandardController};
pub use fk::{FkSolution, ForwardKinematics, LengthModel, StraightLineLength, bounding_box_center};
pub use laser::{Dl50, LaserBias, Lpf1};
