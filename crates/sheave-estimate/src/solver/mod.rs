//! Weighted nonlinear least squares over the six pose coordinates:
//! `min f(zeta) = 1/2 sum_i w_i r_i(zeta)^2` with `w_i = 1 / e_i^2`.
//!
//! The tension-aware paper's Eq. (6) writes the weight matrix as `Q^-1` with
//! `q_i = e_i^-2`; read literally that weighs each residual by `e_i^2`, the opposite of
//! its stated intent that unreliable residuals weigh less. sheave uses `w_i = 1/e_i^2`
//! (docs/estimation.md).
//!
//! The normal equations are formed from a fixed-size buffer of the evaluation's rows
//! into fixed-size arrays (the packed upper triangle of `J^T W J`, and `J^T W r`), so
//! the residual count is a run-time number and a solve allocates nothing
//! (docs/estimation.md, "Real-time design").

/// Runs `$body` with `$i` bound to 0, 1, ..., 5 in turn: every index below is then a
/// constant, so the 6x6 loops compile to straight-line code without bounds checks.
macro_rules! unroll6 {
    ($i:ident => $body:block) => {{
        {
            let $i: usize = 0;
            $body
        }
        {
            let $i: usize = 1;
            $body
        }
        {
            let $i: usize = 2;
            $body
        }
        {
            let $i: usize = 3;
            $body
        }
        {
            let $i: usize = 4;
            $body
        }
        {
            let $i: usize = 5;
            $body
        }
    }};
}

/// Entries of `H`'s packed upper triangle: row `a` from the even column at or before
/// its diagonal (rows of 6, 6, 4, 4, 2, 2 entries), so that each row is whole pairs
/// of columns `(0, 1)`, `(2, 3)`, `(4, 5)`, as the accumulation forms them two at a
/// time; the three entries below the diagonal it holds (`(1, 0)`, `(3, 2)`,
/// `(5, 4)`) are never read.
pub(crate) const PACKED: usize = 24;

/// Index of `H[(a, b)]`, `a <= b`, in the packed upper triangle ([`PACKED`]).
pub(crate) const fn packed(a: usize, b: usize) -> usize {
    const ROW_START: [usize; 6] = [0, 6, 12, 16, 20, 22];
    ROW_START[a] + b - (a & !1)
}

/// The 6 diagonal positions in the packed upper triangle.
pub(crate) const DIAGONAL: [usize; 6] = [
    packed(0, 0),
    packed(1, 1),
    packed(2, 2),
    packed(3, 3),
    packed(4, 4),
    packed(5, 5),
];

mod gauss_newton;
mod levenberg_marquardt;
mod newton;
mod normal;
mod pair;
mod report;
mod termination;

pub use gauss_newton::GaussNewton;
pub use levenberg_marquardt::LevenbergMarquardt;
pub use report::{SolveReport, Status};
pub use termination::Termination;

pub(crate) use newton::{damped_newton_step, newton_step};
pub(crate) use normal::{Normal, Rows};
pub(crate) use report::{covariance, failed, report};
pub(crate) use termination::{step_small, stop_before_step};

use crate::channel::EvalError;
use serde::{Deserialize, Serialize};
use sheave_model::PoseVector;

/// One weighted residual and its Jacobian row.
#[derive(Clone, Copy, Debug)]
pub struct Residual {
    /// `r_i` (already wrapped for angles).
    pub value: f64,
    /// `w_i = 1 / e_i^2`.
    pub weight: f64,
    /// Termination tolerance `T_i` on `|r_i|`.
    pub tolerance: f64,
    /// `d r_i / d zeta`.
    pub row: [f64; 6],
}

/// A least-squares problem in the pose.
pub trait PoseProblem {
    /// Evaluates every residual at `x`, handing each to `sink`.
    /// Generic over the sink so the accumulation inlines: no dynamic call per residual.
    fn evaluate<F: FnMut(Residual)>(&mut self, x: &PoseVector, sink: F) -> Result<(), EvalError>;
}

/// A pose solver.
pub trait Solver: Send + Sync {
    /// Solves from the start `x0`.
    fn solve<P: PoseProblem>(&self, problem: &mut P, x0: &PoseVector) -> SolveReport;
}

/// The solvers shipped with sheave, as one statically dispatched value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum AnySolver {
    /// Gauss-Newton.
    GaussNewton(GaussNewton),
    /// Levenberg-Marquardt.
    LevenbergMarquardt(LevenbergMarquardt),
}

impl Solver for AnySolver {
    fn solve<P: PoseProblem>(&self, problem: &mut P, x0: &PoseVector) -> SolveReport {
        match self {
            AnySolver::GaussNewton(s) => s.solve(problem, x0),
            AnySolver::LevenbergMarquardt(s) => s.solve(problem, x0),
        }
    }
}
