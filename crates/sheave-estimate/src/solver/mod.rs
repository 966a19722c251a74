//! Weighted nonlinear least squares over the six pose coordinates:
//! `min f(zeta) = 1/2 sum_i w_i r_i(zeta)^2` with `w_i = 1 / e_i^2`.
//!
//! The tension-aware paper's Eq. (6) writes the weight matrix as `Q^-1` with
//! `q_i = e_i^-2`; read literally that weighs each residual by `e_i^2`, the opposite of
//! its stated intent that unreliable residuals weigh less. sheave uses `w_i = 1/e_i^2`
//! (docs/estimation.md).
//!
//! The normal equations are accumulated row by row into fixed 6x6 matrices, so the
//! residual count is a run-time number and a solve allocates nothing.

mod gauss_newton;
mod levenberg_marquardt;

pub use gauss_newton::GaussNewton;
pub use levenberg_marquardt::LevenbergMarquardt;

use crate::channel::EvalError;
use nalgebra::{Matrix6, Vector6};
use serde::{Deserialize, Serialize};
use sheave_model::{GeometryError, PoseVector, wrap_angle};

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

/// Why a solve stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every `|r_i| <= T_i` (criterion 4).
    ResidualsWithinTolerance,
    /// The step became negligible (criterion 2).
    StepSmall,
    /// The gradient became negligible (criterion 3).
    GradientSmall,
    /// Failure: the iteration limit was reached (criterion 1).
    IterationLimit,
    /// Failure: a residual, weight or Jacobian entry was not finite.
    NonFinite,
    /// Failure: the normal matrix `J^T W J` is not positive definite.
    RankDeficient,
    /// Failure: the cable geometry is undefined at an iterate
    /// ([`SolveReport::geometry_error`] says where).
    GeometryUndefined,
    /// Failure: a user-defined channel reported an error.
    ChannelFailed,
    /// Failure: Levenberg-Marquardt could not find a step that lowers the cost.
    NoDescent,
}

impl Status {
    /// `true` for the three convergence criteria.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Status::ResidualsWithinTolerance | Status::StepSmall | Status::GradientSmall
        )
    }

    /// Name used in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Status::ResidualsWithinTolerance => "residuals_within_tolerance",
            Status::StepSmall => "step_small",
            Status::GradientSmall => "gradient_small",
            Status::IterationLimit => "iteration_limit",
            Status::NonFinite => "non_finite",
            Status::RankDeficient => "rank_deficient",
            Status::GeometryUndefined => "geometry_undefined",
            Status::ChannelFailed => "channel_failed",
            Status::NoDescent => "no_descent",
        }
    }
}

/// What a solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Final pose, angles wrapped to (-pi, pi].
    pub pose: PoseVector,
    /// Why it stopped.
    pub status: Status,
    /// Steps taken (0 when the start already met a criterion).
    pub iterations: u32,
    /// Residual evaluations.
    pub evaluations: u32,
    /// Cost `f` at the start.
    pub initial_cost: f64,
    /// Cost `f` at the last point where the residuals were evaluated (after a
    /// Gauss-Newton `step_small` stop: the point before the final, negligible step).
    pub final_cost: f64,
    /// `|df/dp|` at that point (1/m).
    pub gradient_position: f64,
    /// `|df/deps|` at the end (1/rad).
    pub gradient_orientation: f64,
    /// `|dp|` of the last step (m).
    pub step_position: f64,
    /// `|deps|` of the last step (rad).
    pub step_orientation: f64,
    /// `(J^T W J)^-1` at the end, when asked for and the matrix is invertible.
    pub covariance: Option<Matrix6<f64>>,
    /// Numerical rank of `J^T W J` at the end, when the covariance was asked for.
    pub rank: Option<usize>,
    /// Which cable's geometry was undefined, for [`Status::GeometryUndefined`].
    pub geometry_error: Option<GeometryError>,
}

impl SolveReport {
    /// A one-screen summary in the manner of Ceres' `FullReport`.
    pub fn full_report(&self) -> String {
        format!(
            "status: {} ({})\niterations: {} (evaluations: {})\ncost: {:.6e} -> {:.6e}\n|grad_p| = {:.3e} 1/m, |grad_eps| = {:.3e} 1/rad\n|step_p| = {:.3e} m, |step_eps| = {:.3e} rad\npose: [{:.6}, {:.6}, {:.6}, {:.6}, {:.6}, {:.6}]{}",
            self.status.name(),
            if self.status.converged() {
                "converged"
            } else {
                "failed"
            },
            self.iterations,
            self.evaluations,
            self.initial_cost,
            self.final_cost,
            self.gradient_position,
            self.gradient_orientation,
            self.step_position,
            self.step_orientation,
            self.pose[0],
            self.pose[1],
            self.pose[2],
            self.pose[3],
            self.pose[4],
            self.pose[5],
            match self.rank {
                Some(r) => format!("\nrank of J^T W J: {r} of 6"),
                None => String::new(),
            }
        )
    }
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

/// The normal equations at one pose: `H = J^T W J`, `g = J^T W r`, `f = r^T W r / 2`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normal {
    pub h: Matrix6<f64>,
    pub g: Vector6<f64>,
    pub cost: f64,
    pub within_tolerance: bool,
    pub finite: bool,
}

impl Normal {
    /// Accumulates the problem at `x`; `Err` on an undefined geometry.
    pub(crate) fn at<P: PoseProblem>(problem: &mut P, x: &PoseVector) -> Result<Normal, EvalError> {
        // Plain arrays: the upper triangle of H packed row by row (21 entries), g, cost.
        let mut hu = [0.0_f64; 21];
        let mut g = [0.0_f64; 6];
        let mut cost = 0.0;
        let mut within_tolerance = true;
        problem.evaluate(x, |r: Residual| {
            let j = &r.row;
            let mut wj = [0.0; 6];
            for a in 0..6 {
                wj[a] = r.weight * j[a];
            }
            let mut k = 0;
            for a in 0..6 {
                for jb in &j[a..] {
                    hu[k] += wj[a] * jb;
                    k += 1;
                }
                g[a] += wj[a] * r.value;
            }
            cost += 0.5 * r.weight * r.value * r.value;
            within_tolerance &= r.value.abs() <= r.tolerance;
        })?;
        let mut h = Matrix6::zeros();
        let mut k = 0;
        for a in 0..6 {
            for b in a..6 {
                h[(a, b)] = hu[k];
                h[(b, a)] = hu[k];
                k += 1;
            }
        }
        let finite = cost.is_finite() && g.iter().chain(hu.iter()).all(|v| v.is_finite());
        Ok(Normal {
            h,
            g: Vector6::from(g),
            cost,
            within_tolerance,
            finite,
        })
    }

    pub(crate) fn gradient_norms(&self) -> (f64, f64) {
        (
            self.g.fixed_rows::<3>(0).norm(),
            self.g.fixed_rows::<3>(3).norm(),
        )
    }
}

pub(crate) fn step_norms(dx: &Vector6<f64>) -> (f64, f64) {
    (dx.fixed_rows::<3>(0).norm(), dx.fixed_rows::<3>(3).norm())
}

/// The criteria checked at every iterate before a step is taken, in the paper's order
/// of precedence: non-finite values, residuals within tolerance (criterion 4, also at
/// the start), small gradient (3), iteration limit (1).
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

pub(crate) fn gradient_small(t: &Termination, n: &Normal) -> bool {
    let (gp, go) = n.gradient_norms();
    matches!((t.gradient_position, t.gradient_orientation), (Some(a), Some(b)) if gp <= a && go <= b)
}

pub(crate) fn step_small(t: &Termination, dx: &Vector6<f64>) -> bool {
    let (sp, so) = step_norms(dx);
    matches!((t.step_position, t.step_orientation), (Some(a), Some(b)) if sp <= a && so <= b)
}

/// Wraps the angles of a pose vector to (-pi, pi].
pub(crate) fn wrap_pose(x: &PoseVector) -> PoseVector {
    let mut y = *x;
    for k in 3..6 {
        y[k] = wrap_angle(y[k]);
    }
    y
}

/// Covariance `(J^T W J)^-1` and numerical rank (eigenvalues above `6 eps max`).
pub(crate) fn covariance(h: &Matrix6<f64>) -> (Option<Matrix6<f64>>, usize) {
    let eig = h.symmetric_eigen();
    let max = eig.eigenvalues.iter().cloned().fold(0.0_f64, f64::max);
    let rank = eig
        .eigenvalues
        .iter()
        .filter(|&&e| e > 6.0 * f64::EPSILON * max)
        .count();
    let cov = if rank == 6 {
        h.cholesky().map(|c| c.inverse())
    } else {
        None
    };
    (cov, rank)
}

/// The final report fields shared by both solvers.
#[allow(clippy::too_many_arguments)]
pub(crate) fn report(
    x: &PoseVector,
    status: Status,
    iterations: u32,
    evaluations: u32,
    initial_cost: f64,
    last: Option<&Normal>,
    last_step: &Vector6<f64>,
    want_covariance: bool,
) -> SolveReport {
    let (gp, go) = last
        .map(|n| n.gradient_norms())
        .unwrap_or((f64::NAN, f64::NAN));
    let (sp, so) = step_norms(last_step);
    let (cov, rank) = match (want_covariance, last) {
        (true, Some(n)) if n.finite => {
            let (c, r) = covariance(&n.h);
            (c, Some(r))
        }
        _ => (None, None),
    };
    SolveReport {
        pose: wrap_pose(x),
        status,
        iterations,
        evaluations,
        initial_cost,
        final_cost: last.map(|n| n.cost).unwrap_or(f64::NAN),
        gradient_position: gp,
        gradient_orientation: go,
        step_position: sp,
        step_orientation: so,
        covariance: cov,
        rank,
        geometry_error: None,
    }
}

/// The report of a solve stopped by an evaluation error at `x`.
pub(crate) fn failed(
    x: &PoseVector,
    err: EvalError,
    iterations: u32,
    evaluations: u32,
    initial_cost: f64,
    last_step: &Vector6<f64>,
) -> SolveReport {
    let (status, geometry_error) = match err {
        EvalError::Geometry(g) => (Status::GeometryUndefined, Some(g)),
        EvalError::Channel { .. } => (Status::ChannelFailed, None),
    };
    let mut r = report(
        x,
        status,
        iterations,
        evaluations,
        initial_cost,
        None,
        last_step,
        false,
    );
    r.geometry_error = geometry_error;
    r
}
