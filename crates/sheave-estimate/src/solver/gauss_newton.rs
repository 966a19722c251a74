//! Gauss-Newton: `zeta_{k+1} = zeta_k - (J^T W J)^-1 J^T W r` (the tension-aware
//! paper's Eq. 7, with `W = diag(1/e_i^2)`).

use super::*;

/// Gauss-Newton with the paper's termination criteria.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaussNewton {
    /// Stopping rules.
    pub termination: Termination,
    /// Compute `(J^T W J)^-1` and its rank at the end.
    pub covariance: bool,
}

impl Solver for GaussNewton {
    fn solve<P: PoseProblem>(&self, problem: &mut P, x0: &PoseVector) -> SolveReport {
        let t = &self.termination;
        let mut x = *x0;
        let mut dx = [0.0; 6];
        let mut evaluations = 1;
        let mut n = Normal::ZERO;
        let mut rows = Rows::ZERO;
        if let Err(e) = n.accumulate(problem, &x, &mut rows) {
            return failed(&x, e, 0, 1, f64::NAN, &dx);
        }
        let initial_cost = n.cost;
        let mut iterations = 0;
        let status = loop {
            if let Some(stop) = stop_before_step(t, &n, iterations) {
                break stop;
            }
            let Some(step) = newton_step(&n.h, &n.g) else {
                break Status::RankDeficient;
            };
            dx = step;
            for (xk, dk) in x.iter_mut().zip(&dx) {
                *xk += dk;
            }
            iterations += 1;
            // A negligible step ends the solve at once (criterion 2): evaluating again
            // would only confirm it. The report's cost and gradient are then those at
            // the last linearisation point, less than the step tolerance away.
            if step_small(t, &dx) {
                break Status::StepSmall;
            }
            evaluations += 1;
            if let Err(e) = n.accumulate(problem, &x, &mut rows) {
                return failed(&x, e, iterations, evaluations, initial_cost, &dx);
            }
        };
        report(
            &x,
            status,
            iterations,
            evaluations,
            initial_cost,
            Some(&n),
            &dx,
            self.covariance,
        )
    }
}
