//! The primal Newton solve of the forward statics: elastic straight cables, modified
//! Newton on the potential energy.

use super::{Equilibrium, Machine, StaticsOptions, raise, step_limit};
use crate::bounded;
use crate::error::StaticsError;
use crate::kinematics::{CableEval, RotationDerivatives, eval_cable, gravity_terms};
use nalgebra::{Matrix6, Vector6};
use sheave_model::PoseVector;

/// Energy, gradient, Hessian and per-cable data of the primal problem at `x`.
struct Primal {
    energy: f64,
    gradient: Vector6<f64>,
    hessian: Matrix6<f64>,
    tensions: Vec<f64>,
    evals: Vec<CableEval>,
}

fn primal_eval(m: &Machine, l0: &[f64], x: &PoseVector) -> Result<Primal, StaticsError> {
    let rd = RotationDerivatives::new(x);
    let (mut energy, mut gradient, mut hessian) = gravity_terms(&rd, m.mass, &m.center_of_gravity);
    let n = m.cable_count();
    let mut tensions = Vec::with_capacity(n);
    let mut evals = Vec::with_capacity(n);
    for (i, c) in m.robot.cables().iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        let law = &m.laws[i];
        let eps = (e.state.length - l0[i]) / l0[i];
        if eps >= 0.0 {
            let t = law.tension(eps);
            energy += l0[i] * law.energy_density(t);
            gradient += e.gradient * t;
            hessian +=
                e.hessian * t + e.gradient * e.gradient.transpose() / (l0[i] * law.compliance(t));
            tensions.push(t);
        } else {
            tensions.push(0.0);
        }
        evals.push(e);
    }
    Ok(Primal {
        energy,
        gradient,
        hessian,
        tensions,
        evals,
    })
}

/// Forward statics of elastic straight cables: modified Newton on the potential energy
/// `U(zeta)`, tensions `tau_i(zeta)` from the strain law; the Hessian is made positive
/// definite by a Levenberg shift when needed and the step is accepted by an Armijo
/// backtracking line search on `U`, so the iteration converges to a minimum.
pub(super) fn solve(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    let weight = m.weight();
    let mut x = *guess;
    let mut p = primal_eval(m, l0, &x)?;
    // Round-off floor: a tension is known to about k_i * 4 eps l_i.
    let floor = |p: &Primal| -> f64 {
        (0..m.cable_count())
            .filter(|&i| p.tensions[i] > 0.0)
            .map(|i| {
                p.evals[i].state.length * 4.0 * f64::EPSILON
                    / (l0[i] * m.laws[i].compliance(p.tensions[i]))
            })
            .sum::<f64>()
    };
    let mut mu: f64 = 0.0;
    let mut iterations = 0;
    let fail = |iterations, p: &Primal| StaticsError::NoEquilibrium {
        iterations,
        force_residual: p.gradient.amax(),
        length_residual: 0.0,
        taut: p.tensions.iter().filter(|&&t| t > 0.0).count(),
    };
    loop {
        let fres = p
            .gradient
            .fixed_rows::<3>(0)
            .amax()
            .max(p.gradient.fixed_rows::<3>(3).amax());
        if fres <= opts.force_tolerance * weight + floor(&p) {
            break;
        }
        if iterations >= opts.max_iterations {
            return Err(fail(iterations, &p));
        }
        iterations += 1;
        let scale = p.hessian.diagonal().amax().max(weight);
        let chol = loop {
            let mut h = p.hessian;
            for k in 0..6 {
                h[(k, k)] += mu;
            }
            match h.cholesky() {
                Some(c) => break c,
                None => {
                    mu = raise(mu, 1e-10 * scale, 1e8 * scale)
                        .ok_or_else(|| fail(iterations, &p))?;
                }
            }
        };
        let mut d = -chol.solve(&p.gradient);
        d *= step_limit(
            d.fixed_rows::<3>(0).norm(),
            d.fixed_rows::<3>(3).norm(),
            opts,
        );
        let slope = p.gradient.dot(&d);
        // Near the solution the energy decrease is below round-off: take the full step.
        if -slope <= 1e-13 * (1.0 + p.energy.abs()) {
            x += d;
            p = primal_eval(m, l0, &x)?;
            continue;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let xn = x + d * alpha;
            match primal_eval(m, l0, &xn) {
                // Armijo on the energy while its decrease is resolvable; below the
                // energy's round-off, a decrease of the gradient residual decides.
                Ok(pn)
                    if (pn.energy <= p.energy + 1e-4 * alpha * slope
                        && p.energy - pn.energy > 1e-13 * (1.0 + p.energy.abs()))
                        || pn.gradient.amax() < (1.0 - 0.5 * alpha) * p.gradient.amax() =>
                {
                    accepted = Some((xn, pn));
                    break;
                }
                Ok(_) | Err(StaticsError::Geometry(_) | StaticsError::Catenary { .. }) => {}
                Err(e) => return Err(e),
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((xn, pn)) => {
                x = xn;
                p = pn;
                mu = if mu < 1e-9 * scale { 0.0 } else { mu * 0.1 };
            }
            None => {
                mu = raise(mu, 1e-6 * scale, 1e8 * scale).ok_or_else(|| fail(iterations, &p))?;
            }
        }
    }
    // Stability: the unmodified energy Hessian must be positive definite.
    if p.hessian.cholesky().is_none() {
        let min = bounded::min_symmetric_eigenvalue(p.hessian);
        return Err(StaticsError::Unstable { pivot: min });
    }
    let n = m.cable_count();
    Ok(Equilibrium {
        pose: x,
        lengths: p.evals.iter().map(|e| e.state.length).collect(),
        taut: p.tensions.iter().map(|&t| t > 0.0).collect(),
        platform_forces: (0..n)
            .map(|i| -p.evals[i].state.direction * p.tensions[i])
            .collect(),
        end_forces: vec![(0.0, 0.0); n],
        tensions: p.tensions,
        iterations,
    })
}
