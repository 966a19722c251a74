//! # sheave-diagnose
//!
//! The sim-to-real gap diagnosis (`docs/diagnosis.md`): on a log with ground truth,
//! where the model departs from the machine (a gap map of residual excess over
//! data-estimated noise floors, by channel and driver), which effect of the
//! vocabulary explains it (candidates fitted at the ground-truth poses, selected on
//! held-out data, with uncertainties and ambiguity sets), and how far the gap shrinks
//! once it is added (residuals, effect-aware pose estimation and, with commands,
//! the simulator replay).

#![deny(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod candidates;
pub mod diagnose;
pub mod gapmap;
pub mod replay;
pub mod report;
pub mod residuals;
pub mod result;

pub use diagnose::{Options, Outcome, diagnose};
pub use result::{Diagnosis, Verdict};
