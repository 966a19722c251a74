//! The tension distribution of fully actuated and over-constrained robots.

use super::Machine;
use crate::bounded;
use crate::error::StaticsError;
use crate::kinematics::{RotationDerivatives, eval_cable, gravity_terms};
use nalgebra::{DMatrix, DVector, Vector6};
use sheave_model::PoseVector;

/// The structure matrix and the gravity gradient at a pose.
pub(super) struct Structure {
    /// `A` (6 x n): column `i` is `dl_i/dzeta`.
    pub(super) matrix: DMatrix<f64>,
    /// `dU_g/dzeta`.
    pub(super) gravity_gradient: Vector6<f64>,
}

/// Structure matrix `A` (6 x n, columns `dl_i/dzeta`) and gravity gradient at a pose.
pub(super) fn structure(m: &Machine, x: &PoseVector) -> Result<Structure, StaticsError> {
    let rd = RotationDerivatives::new(x);
    let (_, gg, _) = gravity_terms(&rd, m.mass, &m.center_of_gravity);
    let mut a = DMatrix::zeros(6, m.cable_count());
    for (i, c) in m.robot.cables().iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        a.set_column(i, &e.gradient);
    }
    Ok(Structure {
        matrix: a,
        gravity_gradient: gg,
    })
}

/// Tension distribution at `pose` for a fully actuated or over-constrained robot:
/// tensions `tau` with `sum_i tau_i dl_i/dzeta = -dU_g/dzeta` (static balance) inside
/// each cable's limits.
///
/// Method: Pott's closed-form distribution around the target `t_m` (default: the middle
/// of each cable's limits), `tau = t_m - A^+ (A t_m + dU_g)`, improved iteratively: a
/// cable that leaves its limits is fixed at the violated limit and the rest is
/// redistributed, while at least six cables remain free. A fully actuated robot has a
/// unique solution, which must be non-negative and within the limits.
pub fn tension_distribution(
    m: &Machine,
    pose: &PoseVector,
    target: Option<f64>,
) -> Result<Vec<f64>, StaticsError> {
    let n = m.cable_count();
    let Structure {
        matrix: a,
        gravity_gradient: gg,
    } = structure(m, pose)?;
    let limits: Vec<(f64, f64)> = m
        .robot
        .cables()
        .iter()
        .map(|c| (c.tension_min, c.tension_max))
        .collect();
    let mut fixed: Vec<Option<f64>> = vec![None; n];
    loop {
        let free: Vec<usize> = (0..n).filter(|&i| fixed[i].is_none()).collect();
        let mut rhs = -gg;
        for i in 0..n {
            if let Some(t) = fixed[i] {
                rhs -= a.column(i) * t;
            }
        }
        let af = DMatrix::from_fn(6, free.len(), |r, c| a[(r, free[c])]);
        let tm = DVector::from_iterator(
            free.len(),
            free.iter()
                .map(|&i| target.unwrap_or(0.5 * (limits[i].0 + limits[i].1))),
        );
        let svd = bounded::svd(
            af.clone(),
            true,
            true,
            "the tension distribution's structure matrix",
        )?;
        let resid = rhs - &af * &tm;
        let corr = svd
            .solve(&resid, 1e-12)
            .map_err(|e| StaticsError::Invalid(format!("tension distribution: {e}")))?;
        let tf = &tm + corr;
        // The balance must actually hold (rank-deficient structure matrix otherwise).
        let bal = (&af * &tf - rhs).amax();
        if bal > 1e-6 * m.weight().max(1.0) {
            let worst = free.first().map(|&i| i + 1).unwrap_or(1);
            return Err(StaticsError::NoTensionDistribution {
                cable: worst,
                violation: bal,
            });
        }
        let mut tau = vec![0.0; n];
        for i in 0..n {
            if let Some(t) = fixed[i] {
                tau[i] = t;
            }
        }
        for (c, &i) in free.iter().enumerate() {
            tau[i] = tf[c];
        }
        // Worst violation among the free cables.
        let mut worst: Option<(usize, f64, f64)> = None;
        for &i in &free {
            let (lo, hi) = limits[i];
            let v = if tau[i] < lo {
                lo - tau[i]
            } else if tau[i] > hi {
                tau[i] - hi
            } else {
                0.0
            };
            if v > 1e-9 && worst.is_none_or(|w| v > w.1) {
                worst = Some((i, v, if tau[i] < lo { lo } else { hi }));
            }
        }
        match worst {
            None => return Ok(tau),
            Some((i, v, bound)) => {
                if free.len() <= 6 {
                    return Err(StaticsError::NoTensionDistribution {
                        cable: i + 1,
                        violation: v,
                    });
                }
                fixed[i] = Some(bound);
            }
        }
    }
}
