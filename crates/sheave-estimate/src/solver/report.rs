//! What a solve reports: why it stopped ([`Status`]), the final pose, costs, norms and
//! optionally the covariance ([`SolveReport`]).

use super::Normal;
use super::termination::step_norms;
use crate::channel::EvalError;
use nalgebra::Matrix6;
use serde::{Deserialize, Serialize};
use sheave_model::{GeometryError, PoseVector, wrap_angle};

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
    last_step: &[f64; 6],
    want_covariance: bool,
) -> SolveReport {
    let (gp, go) = last
        .map(|n| n.gradient_norms())
        .unwrap_or((f64::NAN, f64::NAN));
    let (sp, so) = step_norms(last_step);
    let (cov, rank) = match (want_covariance, last) {
        (true, Some(n)) if n.finite => {
            let (c, r) = covariance(&n.matrix());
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
    last_step: &[f64; 6],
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
