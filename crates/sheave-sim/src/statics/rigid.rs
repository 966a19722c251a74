//! Rigid over-constrained robots: the pose from kinematics, the tensions from the
//! tension distribution.

use super::distribution::tension_distribution;
use super::{Equilibrium, Machine, StaticsOptions, step_limit};
use crate::error::StaticsError;
use crate::kinematics::{RotationDerivatives, eval_cable};
use nalgebra::{Matrix6, Vector6};
use sheave_model::PoseVector;

/// Rigid over-constrained robot: the pose is fixed by kinematics (all cables at their
/// unstretched lengths), the tensions are indeterminate and taken from the tension
/// distribution.
pub(super) fn solve(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    let n = m.cable_count();
    let mut x = *guess;
    let mut iterations = 0;
    for it in 0..opts.max_iterations {
        iterations = it + 1;
        let rd = RotationDerivatives::new(&x);
        let mut jt_j = Matrix6::zeros();
        let mut jt_r = Vector6::zeros();
        for (i, c) in m.robot.cables().iter().enumerate() {
            let e = eval_cable(c, &rd)?;
            let r = e.state.length - l0[i];
            jt_j += e.gradient * e.gradient.transpose();
            jt_r += e.gradient * r;
        }
        let Some(dx) = jt_j.cholesky().map(|c| -c.solve(&jt_r)) else {
            return Err(StaticsError::NoEquilibrium {
                iterations,
                force_residual: f64::NAN,
                length_residual: f64::NAN,
                taut: n,
            });
        };
        let scale = step_limit(
            dx.fixed_rows::<3>(0).norm(),
            dx.fixed_rows::<3>(3).norm(),
            opts,
        );
        x += dx * scale;
        if dx.norm() < 1e-13 {
            break;
        }
    }
    let rd = RotationDerivatives::new(&x);
    let mut worst = (0.0, 0);
    let mut lengths = Vec::with_capacity(n);
    for (i, c) in m.robot.cables().iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        let r = (e.state.length - l0[i]).abs();
        if r > worst.0 {
            worst = (r, c.index);
        }
        lengths.push(e.state.length);
    }
    if worst.0 > 1e-7 {
        return Err(StaticsError::InconsistentRigidLengths {
            misfit: worst.0,
            cable: worst.1,
        });
    }
    let tensions = tension_distribution(m, &x, m.tension_target)?;
    let mut forces = Vec::with_capacity(n);
    for (i, c) in m.robot.cables().iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        forces.push(-e.state.direction * tensions[i]);
    }
    Ok(Equilibrium {
        pose: x,
        tensions,
        lengths,
        taut: vec![true; n],
        platform_forces: forces,
        end_forces: vec![(0.0, 0.0); n],
        iterations,
    })
}
