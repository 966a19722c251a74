//! The termination criteria of the tension-aware paper's Section 3 and their tests
//! at an iterate.

use super::{Normal, Status};
use serde::{Deserialize, Serialize};

/// Termination criteria of the tension-aware paper's Section 3, each optional.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Termination {
    /// Iteration limit (paper: 100).
    pub max_iterations: u32,
    /// Stop when `|dp| <= step_position` (m) and `|d eps| <= step_orientation` (rad);
    /// `None` disables.
    pub step_position: Option<f64>,
    /// See `step_position`.
    pub step_orientation: Option<f64>,
    /// Stop when `|df/dp| <= gradient_position` (1/m) and `|df/deps| <=
    /// gradient_orientation` (1/rad); `None` disables.
    pub gradient_position: Option<f64>,
    /// See `gradient_position`.
    pub gradient_orientation: Option<f64>,
    /// Stop when every `|r_i| <= T_i`, checked before the first step too.
    pub residual_tolerance: bool,
}

impl Termination {
    /// The paper's criteria without the residual-tolerance stop (criterion 4): each
    /// solve runs to its step and gradient criteria, i.e. to the least-squares
    /// optimum, for accuracy studies rather than real-time use.
    pub fn to_optimum() -> Self {
        Termination {
            residual_tolerance: false,
            ..Termination::default()
        }
    }
}

impl Default for Termination {
    fn default() -> Self {
        Termination {
            max_iterations: 100,
            step_position: Some(1e-6),
            step_orientation: Some(1e-6),
            gradient_position: Some(1e-6),
            gradient_orientation: Some(1e-6),
            residual_tolerance: true,
        }
    }
}

pub(crate) fn step_norms(dx: &[f64; 6]) -> (f64, f64) {
    (
        (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt(),
        (dx[3] * dx[3] + dx[4] * dx[4] + dx[5] * dx[5]).sqrt(),
    )
}

/// The criteria checked at every iterate before a step is taken, in the paper's order
/// of precedence: non-finite values, residuals within tolerance (criterion 4, also at
/// the start), small gradient (3), iteration limit (1).
#[inline]
pub(crate) fn stop_before_step(t: &Termination, n: &Normal, iterations: u32) -> Option<Status> {
    if !n.finite {
        Some(Status::NonFinite)
    } else if t.residual_tolerance && n.within_tolerance {
        Some(Status::ResidualsWithinTolerance)
    } else if gradient_small(t, n) {
        Some(Status::GradientSmall)
    } else if iterations >= t.max_iterations {
        Some(Status::IterationLimit)
    } else {
        None
    }
}

#[inline]
pub(crate) fn gradient_small(t: &Termination, n: &Normal) -> bool {
    match (t.gradient_position, t.gradient_orientation) {
        (Some(a), Some(b)) => {
            let (gp, go) = n.gradient_norms();
            gp <= a && go <= b
        }
        _ => false,
    }
}

#[inline]
pub(crate) fn step_small(t: &Termination, dx: &[f64; 6]) -> bool {
    match (t.step_position, t.step_orientation) {
        (Some(a), Some(b)) => {
            let (sp, so) = step_norms(dx);
            sp <= a && so <= b
        }
        _ => false,
    }
}
