//! Levenberg-Marquardt: the damped step `(H + lambda diag(H)) dx = -g`, accepted when
//! it lowers the cost, with Nielsen's update of `lambda`.

use super::*;

/// Levenberg-Marquardt with the same termination criteria as Gauss-Newton.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LevenbergMarquardt {
    /// Stopping rules; every trial step counts as an iteration.
    pub termination: Termination,
    /// Initial damping `lambda` (dimensionless: the damping term is `lambda diag(H)`).
    pub initial_damping: f64,
    /// Compute `(J^T W J)^-1` and its rank at the end.
    pub covariance: bool,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        LevenbergMarquardt {
            termination: Termination::default(),
            initial_damping: 1e-4,
            covariance: false,
        }
    }
}

impl Solver for LevenbergMarquardt {
    fn solve<P: PoseProblem>(&self, problem: &mut P, x0: &PoseVector) -> SolveReport {
        let t = &self.termination;
        let mut x = *x0;
        let mut dx = [0.0; 6];
        let mut evaluations = 1;
        // The normal equations at `x` and at the trial point: two buffers, whose
        // references swap when a step is accepted.
        let [mut n, mut trial] = [Normal::ZERO; 2];
        let mut rows = Rows::ZERO;
        let (mut n, mut trial) = (&mut n, &mut trial);
        if let Err(e) = n.accumulate(problem, &x, &mut rows) {
            return failed(&x, e, 0, 1, f64::NAN, &dx);
        }
        let initial_cost = n.cost;
        let mut iterations = 0;
        let max_diag = DIAGONAL.iter().map(|&d| n.h[d]).fold(0.0_f64, f64::max);
        let mut lambda = self.initial_damping;
        let mut nu = 2.0;
        let status = loop {
            if let Some(stop) = stop_before_step(t, n, iterations) {
                break stop;
            }
            let mut damping = [0.0; 6];
            for (k, d) in DIAGONAL.into_iter().enumerate() {
                // Marquardt's scaling, with a floor so a zero column still damps.
                damping[k] = lambda * n.h[d].max(1e-12 * max_diag.max(f64::MIN_POSITIVE));
            }
            // The pivots of H + diag(damping), without a copy of H.
            let Some(step) = damped_newton_step::<true>(&n.h, &damping, &n.g) else {
                break Status::RankDeficient;
            };
            let mut trial_x = x;
            for (xk, sk) in trial_x.iter_mut().zip(&step) {
                *xk += sk;
            }
            iterations += 1;
            // As in Ceres' TinySolver: a negligible step ends the solve before it is
            // evaluated (criterion 2); the cost and gradient reported are those at `x`.
            if step_small(t, &step) {
                x = trial_x;
                dx = step;
                break Status::StepSmall;
            }
            evaluations += 1;
            let evaluated = trial.accumulate(problem, &trial_x, &mut rows).is_ok();
            if evaluated && trial.finite && trial.cost <= n.cost {
                // Gain ratio against the model decrease -(s.g + s.H s / 2). The damped
                // system (H + damping) s = -g gives s.H s = -s.g - s.damping s, so the
                // decrease is (s.damping s - s.g) / 2: 12 products instead of 42.
                let mut sds_sg = 0.0;
                for k in 0..6 {
                    sds_sg += step[k] * (damping[k] * step[k] - n.g[k]);
                }
                let predicted = 0.5 * sds_sg;
                let rho = if predicted > 0.0 {
                    (n.cost - trial.cost) / predicted
                } else {
                    1.0
                };
                lambda *= (1.0_f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                x = trial_x;
                dx = step;
                std::mem::swap(&mut n, &mut trial);
                if step_small(t, &dx) {
                    break Status::StepSmall;
                }
            } else {
                lambda *= nu;
                nu *= 2.0;
                // Damping this large means no step along the gradient lowers the cost.
                if lambda > 1e16 {
                    break Status::NoDescent;
                }
            }
        };
        report(
            &x,
            status,
            iterations,
            evaluations,
            initial_cost,
            Some(n),
            &dx,
            self.covariance,
        )
    }
}
