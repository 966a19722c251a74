//! The inverse geometrico-static model of under-actuated robots.

use super::distribution::{Structure, structure};
use super::mixed::assemble;
use super::stability::check_stability;
use super::{CableLaw, Machine};
use crate::bounded;
use crate::error::StaticsError;
use crate::kinematics::{RotationDerivatives, eval_cable, gravity_terms};
use nalgebra::{DMatrix, DVector};
use sheave_model::{Coordinate, PoseVector};

/// A solution of the inverse geometrico-static model.
#[derive(Clone, Debug, PartialEq)]
pub struct IgsmSolution {
    /// The full pose: the actuated coordinates as given, the others from statics.
    pub pose: PoseVector,
    /// Cable tensions (N).
    pub tensions: Vec<f64>,
    /// Cable lengths at the pose (m).
    pub lengths: Vec<f64>,
}

/// Inverse geometrico-static model of an under-actuated robot with inextensible
/// cables: given the actuated coordinates in `target` (e.g. x, y, z, yaw of IRMA4U),
/// finds the remaining coordinates (roll, pitch) and the tensions such that the
/// platform is in equilibrium. The non-actuated entries of `target` are the starting
/// guess. Requires as many cables as actuated coordinates.
///
/// Returns the full pose, the tensions (N) and the cable lengths (m). Fails with
/// [`StaticsError::OutsideWorkspace`] when a cable would need to push and with
/// [`StaticsError::Unstable`] when the equilibrium is unstable.
pub fn inverse_geometrico_static(
    m: &Machine,
    target: &PoseVector,
    actuated: &[Coordinate],
) -> Result<IgsmSolution, StaticsError> {
    let n = m.cable_count();
    let free: Vec<usize> = (0..6)
        .filter(|k| !actuated.iter().any(|c| c.index() == *k))
        .collect();
    if free.len() + n != 6 {
        return Err(StaticsError::Invalid(format!(
            "the inverse geometrico-static model needs as many cables ({n}) as actuated coordinates ({})",
            actuated.len()
        )));
    }
    if !target.iter().all(|v| v.is_finite()) {
        return Err(StaticsError::Invalid(
            "the target pose is not finite".into(),
        ));
    }
    let weight = m.weight();
    let mut x = *target;
    // Initial tensions: least squares of the balance at the guess.
    let Structure {
        matrix: a,
        gravity_gradient: gg,
    } = structure(m, &x)?;
    let mut tau: DVector<f64> = bounded::svd(
        a.clone(),
        true,
        true,
        "the inverse geometrico-static model's structure matrix",
    )?
    .solve(&(-gg), 1e-12)
    .map_err(|e| StaticsError::Invalid(e.to_string()))?;
    let mut iterations = 0;
    loop {
        let rd = RotationDerivatives::new(&x);
        let (_, gg, gh) = gravity_terms(&rd, m.mass, &m.center_of_gravity);
        let mut f = gg;
        let mut hl = gh;
        let mut jac = DMatrix::zeros(6, 6);
        for (i, c) in m.robot.cables().iter().enumerate() {
            let e = eval_cable(c, &rd)?;
            f += e.gradient * tau[i];
            hl += e.hessian * tau[i];
            jac.set_column(free.len() + i, &e.gradient);
        }
        for (c, &k) in free.iter().enumerate() {
            jac.set_column(c, &hl.column(k));
        }
        let res = f.amax();
        if res <= 1e-10 * weight {
            break;
        }
        if iterations >= 100 {
            return Err(StaticsError::NoEquilibrium {
                iterations,
                force_residual: res,
                length_residual: 0.0,
                taut: n,
            });
        }
        iterations += 1;
        let rhs = DVector::from_iterator(6, f.iter().map(|v| -v));
        let Some(step) = jac.lu().solve(&rhs) else {
            return Err(StaticsError::NoEquilibrium {
                iterations,
                force_residual: res,
                length_residual: 0.0,
                taut: n,
            });
        };
        let mut alpha: f64 = 1.0;
        let rn = free
            .iter()
            .enumerate()
            .map(|(c, _)| step[c] * step[c])
            .sum::<f64>()
            .sqrt();
        if rn > 0.1 {
            alpha = 0.1 / rn;
        }
        for (c, &k) in free.iter().enumerate() {
            x[k] += alpha * step[c];
        }
        for i in 0..n {
            tau[i] += alpha * step[free.len() + i];
        }
    }
    let tensions: Vec<f64> = tau.iter().copied().collect();
    for (i, c) in m.robot.cables().iter().enumerate() {
        if tensions[i] < 0.0 {
            return Err(StaticsError::OutsideWorkspace {
                cable: c.index,
                tension: tensions[i],
                min: c.tension_min,
                max: c.tension_max,
            });
        }
    }
    // Stability on the motions the (inextensible) cables allow.
    let l0: Vec<f64> = {
        let rd = RotationDerivatives::new(&x);
        m.robot
            .cables()
            .iter()
            .map(|c| eval_cable(c, &rd).map(|e| e.state.length))
            .collect::<Result<_, _>>()?
    };
    let rigid = Machine {
        laws: vec![CableLaw::RIGID; n],
        sag_weights: vec![0.0; n],
        ..m.clone()
    };
    let asm = assemble(
        &rigid,
        &l0,
        &x,
        &tensions,
        &vec![true; n],
        &vec![(0.0, 0.0); n],
    )?;
    check_stability(&rigid, &l0, &asm, &tensions, &vec![true; n])?;
    Ok(IgsmSolution {
        pose: x,
        tensions,
        lengths: l0,
    })
}
