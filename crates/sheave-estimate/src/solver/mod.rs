//! Weighted nonlinear least squares over the six pose coordinates:
//! `min f(zeta) = 1/2 sum_i w_i r_i(zeta)^2` with `w_i = 1 / e_i^2`.
//!
//! The tension-aware paper's Eq. (6) writes the weight matrix as `Q^-1` with
//! `q_i = e_i^-2`; read literally that weighs each residual by `e_i^2`, the opposite of
//! its stated intent that unreliable residuals weigh less. sheave uses `w_i = 1/e_i^2`
//! (docs/estimation.md).
//!
//! The normal equations are accumulated row by row into fixed-size arrays (the packed
//! upper triangle of `J^T W J`, and `J^T W r`), so the residual count is a run-time
//! number and a solve allocates nothing (docs/estimation.md, "Real-time design").

mod gauss_newton;
mod levenberg_marquardt;

pub use gauss_newton::GaussNewton;
pub use levenberg_marquardt::LevenbergMarquardt;

use crate::channel::EvalError;
use nalgebra::Matrix6;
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

/// Index of `H[(a, b)]`, `a <= b`, in the upper triangle packed row by row.
const fn packed(a: usize, b: usize) -> usize {
    6 * a - a * (a + 1) / 2 + b
}

/// The 6 diagonal positions in the packed upper triangle.
const DIAGONAL: [usize; 6] = [
    packed(0, 0),
    packed(1, 1),
    packed(2, 2),
    packed(3, 3),
    packed(4, 4),
    packed(5, 5),
];

/// The normal equations at one pose: `H = J^T W J` (its upper triangle packed row by
/// row, 21 entries), `g = J^T W r`, `f = r^T W r / 2`. Plain arrays filled in place:
/// a solve keeps one (Gauss-Newton) or two (Levenberg-Marquardt) on its stack.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normal {
    pub h: [f64; 21],
    pub g: [f64; 6],
    pub cost: f64,
    pub within_tolerance: bool,
    pub finite: bool,
}

impl Normal {
    /// All bytes zero (the flags `false` too), so it is set by a few vector stores
    /// rather than copied from a constant; [`Normal::accumulate`] sets every field.
    pub(crate) const ZERO: Normal = Normal {
        h: [0.0; 21],
        g: [0.0; 6],
        cost: 0.0,
        within_tolerance: false,
        finite: false,
    };

    /// Accumulates the problem at `x` into `self`; `Err` on an undefined geometry.
    // Index loops on purpose: with `unroll6!` every index is a constant.
    #[allow(clippy::needless_range_loop)]
    #[inline]
    pub(crate) fn accumulate<P: PoseProblem>(
        &mut self,
        problem: &mut P,
        x: &PoseVector,
    ) -> Result<(), EvalError> {
        self.h = [0.0; 21];
        self.g = [0.0; 6];
        self.cost = 0.0;
        self.within_tolerance = true;
        let n = &mut *self;
        problem.evaluate(x, |r: Residual| {
            let j = &r.row;
            let wj: [f64; 6] = std::array::from_fn(|a| r.weight * j[a]);
            if j[0] == 0.0 && j[1] == 0.0 && j[2] == 0.0 {
                // An orientation-only row (an AHRS angle) adds to the orientation
                // block alone: 9 entries instead of 27.
                for a in 3..6 {
                    for b in a..6 {
                        n.h[packed(a, b)] += wj[a] * j[b];
                    }
                    n.g[a] += wj[a] * r.value;
                }
            } else {
                unroll6!(a => {
                    for b in a..6 {
                        n.h[packed(a, b)] += wj[a] * j[b];
                    }
                    n.g[a] += wj[a] * r.value;
                });
            }
            // The 1/2 is applied once at the end: halving is exact, so the sum is the
            // same bit for bit.
            n.cost += r.weight * r.value * r.value;
            n.within_tolerance &= r.value.abs() <= r.tolerance;
        })?;
        self.cost *= 0.5;
        // `v * 0` is 0 for a finite `v` and NaN otherwise, so one sum tests the 13 values
        // below. The diagonal of `H` stands for all of it: an entry, weight or Jacobian
        // entry that is infinite or NaN makes a diagonal entry infinite or NaN (a zero
        // times an infinity included), and with finite inputs `|H_ab|` is at most
        // `sqrt(H_aa H_bb)` (Cauchy-Schwarz), so the off-diagonal stays finite when the
        // diagonal does (up to rounding within an ulp of overflow).
        let zero = DIAGONAL
            .iter()
            .map(|&d| &self.h[d])
            .chain(&self.g)
            .fold(self.cost * 0.0, |acc, v| acc + v * 0.0);
        self.finite = zero == 0.0;
        Ok(())
    }

    /// `H` as a full matrix.
    pub(crate) fn matrix(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|a, b| self.h[packed(a.min(b), a.max(b))])
    }

    pub(crate) fn gradient_norms(&self) -> (f64, f64) {
        let g = &self.g;
        (
            (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt(),
            (g[3] * g[3] + g[4] * g[4] + g[5] * g[5]).sqrt(),
        )
    }
}

/// The step `-H^-1 g` by the factorisation `H = L D L^T` (`L` unit lower triangular)
/// of the packed symmetric `h`; `None` when a pivot `D_jj` is not positive (`h` is not
/// positive definite, or not finite): the criterion of nalgebra's `Cholesky::new`,
/// whose squared diagonal these pivots are. Unlike Cholesky it takes no square root,
/// and the only division of each column is the one its successors wait for: the
/// factorisation lies on the solve's critical path (docs/estimation.md, "Performance").
#[inline]
pub(crate) fn newton_step(h: &[f64; 21], g: &[f64; 6]) -> Option<[f64; 6]> {
    damped_newton_step::<false>(h, &[0.0; 6], g)
}

/// The step of [`newton_step`] for `H + diag(damping)` when `DAMPED` (Levenberg-
/// Marquardt), without copying `H`: each pivot adds its damping as it is read.
#[allow(clippy::needless_range_loop)]
#[inline]
pub(crate) fn damped_newton_step<const DAMPED: bool>(
    h: &[f64; 21],
    damping: &[f64; 6],
    g: &[f64; 6],
) -> Option<[f64; 6]> {
    // l[i][k] = L_ik and ld[i][k] = L_ik D_kk, k < i; inv[j] = 1 / D_jj.
    let mut l = [[0.0_f64; 6]; 6];
    let mut ld = [[0.0_f64; 6]; 6];
    let mut inv = [0.0_f64; 6];
    let mut pivots_positive = true;
    unroll6!(jc => {
        let mut d = if DAMPED {
            h[packed(jc, jc)] + damping[jc]
        } else {
            h[packed(jc, jc)]
        };
        for k in 0..jc {
            d -= l[jc][k] * ld[jc][k];
        }
        pivots_positive &= d > 0.0;
        inv[jc] = 1.0 / d;
        for i in jc + 1..6 {
            let mut v = h[packed(jc, i)];
            for k in 0..jc {
                v -= l[i][k] * ld[jc][k];
            }
            ld[i][jc] = v;
            l[i][jc] = v * inv[jc];
        }
    });
    // One test at the end: a non-positive pivot makes every later value meaningless,
    // and the step is discarded.
    if !pivots_positive {
        return None;
    }
    // L y = g, then D L^T z = y; the step is -z.
    let mut y = [0.0_f64; 6];
    unroll6!(i => {
        let mut v = g[i];
        for k in 0..i {
            v -= l[i][k] * y[k];
        }
        y[i] = v;
    });
    unroll6!(ir => {
        let i = 5 - ir;
        let mut v = y[i] * inv[i];
        for k in i + 1..6 {
            v -= l[k][i] * y[k];
        }
        y[i] = v;
    });
    Some(y.map(|v| -v))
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    fn packed_of(m: &Matrix6<f64>) -> [f64; 21] {
        let mut h = [0.0; 21];
        for a in 0..6 {
            for b in a..6 {
                h[packed(a, b)] = m[(a, b)];
            }
        }
        h
    }

    #[test]
    fn newton_step_agrees_with_nalgebra_cholesky() {
        // Badly scaled positive definite matrices, as J^T W J is (m and rad columns).
        for seed in 0..50_u32 {
            // sin of a non-linear index: full rank (sin of a linear one has rank 2).
            let f = |a: usize, b: usize| {
                ((seed as f64 + 1.3) * (a * a * 13 + b * b * b * 7 + a * b * 5 + 1) as f64).sin()
            };
            let j = nalgebra::SMatrix::<f64, 11, 6>::from_fn(|r, c| {
                f(r, c) * [1e3, 1e3, 1e3, 1.0, 1.0, 1e-2][c]
            });
            let m = j.transpose() * j;
            let g = Vector6::from_fn(|a, _| f(a, 9));
            let want = -m.cholesky().expect("positive definite").solve(&g);
            let got = newton_step(&packed_of(&m), &[g[0], g[1], g[2], g[3], g[4], g[5]])
                .expect("positive definite");
            for k in 0..6 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-9 * want.amax(),
                    "seed {seed}: {got:?} vs {want}"
                );
            }
        }
    }

    #[test]
    fn newton_step_refuses_what_cholesky_refuses() {
        let mut m = Matrix6::<f64>::identity();
        m[(4, 4)] = 0.0;
        assert!(newton_step(&packed_of(&m), &[1.0; 6]).is_none());
        m[(4, 4)] = -1.0;
        assert!(newton_step(&packed_of(&m), &[1.0; 6]).is_none());
        m[(4, 4)] = f64::NAN;
        assert!(newton_step(&packed_of(&m), &[1.0; 6]).is_none());
        // Rank 5: the last pivot cancels to zero, for nalgebra too.
        let mut r5 = Matrix6::<f64>::identity();
        r5[(4, 5)] = 1.0;
        r5[(5, 4)] = 1.0;
        assert!(r5.cholesky().is_none());
        assert!(newton_step(&packed_of(&r5), &[1.0; 6]).is_none());
    }

    #[test]
    fn orientation_only_rows_accumulate_like_full_rows() {
        struct Rows(Vec<Residual>);
        impl PoseProblem for Rows {
            fn evaluate<F: FnMut(Residual)>(
                &mut self,
                _x: &PoseVector,
                mut sink: F,
            ) -> Result<(), EvalError> {
                self.0.iter().for_each(|r| sink(*r));
                Ok(())
            }
        }
        let rows = vec![
            Residual {
                value: 0.3,
                weight: 2.0,
                tolerance: 1.0,
                row: [1.0, -2.0, 0.5, 0.1, 0.2, -0.3],
            },
            Residual {
                value: -0.1,
                weight: 5.0,
                tolerance: 1.0,
                row: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            },
            Residual {
                value: 0.2,
                weight: 3.0,
                tolerance: 0.1,
                row: [0.0, 0.0, 0.0, 0.0, 0.4, 1.0],
            },
        ];
        let mut n = Normal::ZERO;
        n.accumulate(&mut Rows(rows.clone()), &PoseVector::zeros())
            .unwrap();
        let (mut h, mut g, mut cost) = (Matrix6::zeros(), Vector6::zeros(), 0.0);
        for r in &rows {
            let j = Vector6::from_row_slice(&r.row);
            h += r.weight * j * j.transpose();
            g += r.weight * r.value * j;
            cost += 0.5 * r.weight * r.value * r.value;
        }
        assert!((n.matrix() - h).amax() < 1e-15);
        assert!((Vector6::from(n.g) - g).amax() < 1e-15);
        assert!((n.cost - cost).abs() < 1e-15);
        assert!(n.finite && !n.within_tolerance);
        // A non-finite entry anywhere is caught.
        let mut bad = rows;
        bad[1].row[5] = f64::INFINITY;
        n.accumulate(&mut Rows(bad), &PoseVector::zeros()).unwrap();
        assert!(!n.finite);
    }
}
