//! The mixed Newton solve of the forward statics: pose and tensions as unknowns, for
//! inextensible and sagging cables (the module documentation of [`crate::statics`]
//! gives the equations).

use super::stability::check_stability;
use super::{Equilibrium, Machine, StaticsOptions, raise, step_limit};
use crate::catenary::Catenary;
use crate::error::StaticsError;
use crate::kinematics::{CableEval, RotationDerivatives, eval_cable, gravity_terms};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use sheave_model::PoseVector;

/// Per-cable contribution at one iterate.
pub(super) struct Assembled {
    pub(super) f: DVector<f64>,
    pub(super) k: DMatrix<f64>,
    pub(super) evals: Vec<CableEval>,
    pub(super) forces: Vec<Vector3<f64>>,
    pub(super) hv: Vec<(f64, f64)>,
    pub(super) cat_tension: Vec<f64>,
    pub(super) force_res: f64,
    pub(super) length_res: f64,
}

/// The next Levenberg damping of the mixed solve after a failed step (from 1e-6 of the
/// weight, tenfold each time), or `NoEquilibrium` once it exceeds 1e6 times the weight.
fn raise_damping(
    mu: f64,
    weight: f64,
    iterations: usize,
    asm: &Assembled,
    active: &[bool],
) -> Result<f64, StaticsError> {
    raise(mu, 1e-6 * weight, 1e6 * weight).ok_or_else(|| StaticsError::NoEquilibrium {
        iterations,
        force_residual: asm.force_res,
        length_residual: asm.length_res,
        taut: active.iter().filter(|&&a| a).count(),
    })
}

/// Evaluates residual and Jacobian of the mixed system.
pub(super) fn assemble(
    m: &Machine,
    l0: &[f64],
    x: &PoseVector,
    tau: &[f64],
    active: &[bool],
    hv_start: &[(f64, f64)],
) -> Result<Assembled, StaticsError> {
    let n = m.cable_count();
    let rd = RotationDerivatives::new(x);
    let (_, gg, gh) = gravity_terms(&rd, m.mass, &m.center_of_gravity);
    let mut f = DVector::zeros(6 + n);
    let mut k = DMatrix::zeros(6 + n, 6 + n);
    let mut f1 = gg;
    let mut k11 = gh;
    let mut evals = Vec::with_capacity(n);
    let mut forces = Vec::with_capacity(n);
    let mut hv = vec![(0.0, 0.0); n];
    let mut cat_tension = vec![0.0; n];
    let mut length_res: f64 = 0.0;
    for (i, c) in m.robot.cables().iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        let w = m.sag_weights[i];
        if w > 0.0 {
            let CatenaryElement {
                force,
                stiffness: stiff,
                h,
                v,
                frame_tension: t_frame,
            } = catenary_element(m, i, l0[i], &e, hv_start[i])?;
            // Generalised force of the cable on the platform is J_a^T force; the
            // residual holds minus it.
            let ja = e.point_jacobian;
            let g = ja.transpose() * force;
            for r in 0..6 {
                f1[r] -= g[r];
            }
            let mut kc = -(ja.transpose() * stiff * ja);
            let local = c.platform_anchor;
            for a in 0..3 {
                for b in 0..3 {
                    kc[(3 + a, 3 + b)] -= force.dot(&(rd.d2[a][b] * local));
                }
            }
            k11 += kc;
            k[(6 + i, 6 + i)] = 1.0;
            forces.push(force);
            hv[i] = (h, v);
            cat_tension[i] = t_frame;
        } else {
            let t = tau[i];
            f1 += e.gradient * t;
            k11 += e.hessian * t;
            for r in 0..6 {
                k[(r, 6 + i)] = e.gradient[r];
            }
            if active[i] {
                let law = &m.laws[i];
                let res = e.state.length - l0[i] * (1.0 + law.strain(t));
                f[6 + i] = res;
                length_res = length_res.max(res.abs());
                for r in 0..6 {
                    k[(6 + i, r)] = e.gradient[r];
                }
                k[(6 + i, 6 + i)] = -l0[i] * law.compliance(t);
            } else {
                f[6 + i] = t;
                k[(6 + i, 6 + i)] = 1.0;
            }
            forces.push(-e.state.direction * t);
        }
        evals.push(e);
    }
    for r in 0..6 {
        f[r] = f1[r];
        for s in 0..6 {
            k[(r, s)] = k11[(r, s)];
        }
    }
    let force_res = f1
        .fixed_rows::<3>(0)
        .amax()
        .max(f1.fixed_rows::<3>(3).amax());
    Ok(Assembled {
        f,
        k,
        evals,
        forces,
        hv,
        cat_tension,
        force_res,
        length_res,
    })
}

/// The catenary element of one sagging cable at an iterate.
struct CatenaryElement {
    /// Force of the cable on the platform at A (N, world frame).
    force: Vector3<f64>,
    /// Derivative of that force with respect to A, B held fixed (N/m).
    stiffness: Matrix3<f64>,
    /// Horizontal end force `H` (N).
    h: f64,
    /// Vertical end force `V` at the upper end (N).
    v: f64,
    /// Tension at the frame end B (N): what the load cell reads.
    frame_tension: f64,
}

/// The catenary element of cable `i`: force on the platform at A, its derivative with
/// respect to A (the exit point B held fixed), end forces and frame-end tension.
fn catenary_element(
    m: &Machine,
    i: usize,
    l0: f64,
    e: &CableEval,
    start: (f64, f64),
) -> Result<CatenaryElement, StaticsError> {
    let c = &m.robot.cables()[i];
    let r = c.anchor.radius();
    // The arc wrapped on the pulley (length r beta) is stretched by the frame-end
    // tension T_b; the free span's unstretched length solves the fixed point
    // free = L0 - r beta / (1 + eps(T_b(free))), a contraction of factor ~ r beta / L.
    let law = &m.laws[i];
    let w = m.sag_weights[i];
    let arc = r * e.state.wrap_angle;
    let t0 = law.tension((e.state.length - l0) / l0);
    let mut t_b = if t0.is_finite() { t0 } else { 0.0 };
    let mut free = l0 - arc / (1.0 + law.strain(t_b));
    if free <= 0.0 {
        return Err(StaticsError::Invalid(format!(
            "cable {}: unstretched length {l0} m is shorter than the arc wrapped on its pulley",
            c.index
        )));
    }
    let b = e.state.exit_point;
    let d = e.anchor - b;
    let dh = Vector3::new(d.x, d.y, 0.0);
    let xh = dh.norm();
    if xh < 1e-6 {
        return Err(StaticsError::Invalid(format!(
            "cable {}: the sagging cable is vertical (horizontal span {xh:.2e} m); the catenary model needs a horizontal span",
            c.index
        )));
    }
    let ehat = dh / xh;
    let zhat = Vector3::z();
    let ph = Matrix3::identity() - ehat * ehat.transpose() - zhat * zhat.transpose();
    let a_upper = d.z >= 0.0;
    let z = d.z.abs();
    let mut guess = if start.0 > 0.0 { Some(start) } else { None };
    let mut sol = None;
    for _ in 0..8 {
        let cat = Catenary {
            length: free,
            stiffness: law.stiffness,
            weight: w,
        };
        let (h, v, sp) = cat
            .solve(xh, z, guess)
            .map_err(|e| StaticsError::Catenary {
                cable: c.index,
                message: e.to_string(),
            })?;
        guess = Some((h, v));
        t_b = if a_upper {
            h.hypot(v - w * free)
        } else {
            h.hypot(v)
        };
        let next = l0 - arc / (1.0 + law.strain(t_b));
        let done = (next - free).abs() <= 1e-14 * l0;
        sol = Some((h, v, sp, free));
        free = next;
        if done || arc == 0.0 {
            break;
        }
    }
    let (h, v, sp, free) = sol.expect("at least one catenary solve");
    let wt = w * free;
    let [[fa, fb], [fc, fd]] = sp.flexibility;
    let det = fa * fd - fb * fc;
    let inv = [[fd / det, -fb / det], [-fc / det, fa / det]];
    // Span derivatives with respect to A: x = |a_h - b_h| grows along ehat in both
    // cases; z = |a_z - b_z| grows along +z when A is the upper end, along -z otherwise.
    let dx_da = ehat;
    let dz_da = if a_upper { zhat } else { -zhat };
    let dh_da = dx_da * inv[0][0] + dz_da * inv[0][1];
    let dv_da = dx_da * inv[1][0] + dz_da * inv[1][1];
    if a_upper {
        // Upper support is the platform: the cable pulls it with (-H e_lu, -V), e_lu = ehat.
        let force = -(ehat * h + zhat * v);
        let stiff = -(ehat * dh_da.transpose() + ph * (h / xh) + zhat * dv_da.transpose());
        Ok(CatenaryElement {
            force,
            stiffness: stiff,
            h,
            v,
            frame_tension: h.hypot(v - wt),
        })
    } else {
        // Lower support is the platform: the cable pulls it with (H e_lu, V - W), e_lu = -ehat.
        let elu = -ehat;
        let force = elu * h + zhat * (v - wt);
        // d e_lu / da = -P_h / x (e_lu points from A to B).
        let stiff = elu * dh_da.transpose() - ph * (h / xh) + zhat * dv_da.transpose();
        Ok(CatenaryElement {
            force,
            stiffness: stiff,
            h,
            v,
            frame_tension: h.hypot(v),
        })
    }
}

/// Forward statics in the mixed form (pose and tensions as unknowns): inextensible and
/// sagging cables (see the module documentation of [`crate::statics`]). The caller has
/// checked `l0` and `guess`.
pub(super) fn solve(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    warm: Option<&Equilibrium>,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    let n = m.cable_count();
    let weight = m.weight();
    let ftol = opts.force_tolerance * weight;
    let mut x = *guess;
    let (mut tau, mut active, mut hv) = match warm {
        Some(w) if w.tensions.len() == n => {
            (w.tensions.clone(), w.taut.clone(), w.end_forces.clone())
        }
        _ => {
            // Cold start: every cable taut, tensions from the straight elastic law (or
            // zero for inextensible cables: the first Newton step supplies them).
            let rd = RotationDerivatives::new(&x);
            let mut tau = vec![0.0; n];
            for (i, c) in m.robot.cables().iter().enumerate() {
                let e = eval_cable(c, &rd)?;
                let t = m.laws[i].tension((e.state.length - l0[i]) / l0[i]);
                tau[i] = if t.is_finite() { t } else { 0.0 };
            }
            (tau, vec![true; n], vec![(0.0, 0.0); n])
        }
    };
    for i in 0..n {
        if m.sag_weights[i] > 0.0 {
            active[i] = true;
        }
    }
    let length_scale = 1e-3; // m: a 1 mm misfit weighs like one platform weight (assumed).
    let merit = |a: &Assembled, active: &[bool]| -> f64 {
        let mut s = 0.0;
        for r in 0..6 {
            s += (a.f[r] / weight).powi(2);
        }
        for i in 0..n {
            let v = a.f[6 + i];
            s += if active[i] && m.sag_weights[i] == 0.0 {
                (v / length_scale).powi(2)
            } else {
                (v / weight).powi(2)
            };
        }
        s
    };
    let mut mu = 0.0;
    let mut iterations = 0;
    let mut asm = assemble(m, l0, &x, &tau, &active, &hv)?;
    loop {
        let consistent = (0..n).all(|i| {
            m.sag_weights[i] > 0.0
                || if active[i] {
                    tau[i] >= 0.0
                } else {
                    asm.evals[i].state.length <= l0[i] * (1.0 + 1e-12)
                }
        });
        if consistent && asm.force_res <= ftol && asm.length_res <= opts.length_tolerance {
            break;
        }
        if iterations >= opts.max_iterations {
            return Err(StaticsError::NoEquilibrium {
                iterations,
                force_residual: asm.force_res,
                length_residual: asm.length_res,
                taut: active.iter().filter(|&&a| a).count(),
            });
        }
        iterations += 1;
        let mut kk = asm.k.clone();
        if mu > 0.0 {
            for r in 0..6 {
                kk[(r, r)] += mu;
            }
        }
        let rhs = -&asm.f;
        let step = match kk.lu().solve(&rhs) {
            Some(s) if s.iter().all(|v| v.is_finite()) => s,
            _ => {
                mu = raise_damping(mu, weight, iterations, &asm, &active)?;
                continue;
            }
        };
        // Step-length limits.
        let mut alpha = step_limit(step.rows(0, 3).norm(), step.rows(3, 3).norm(), opts);
        let phi0 = merit(&asm, &active);
        let mut accepted = None;
        for _ in 0..30 {
            let mut xn = x;
            for r in 0..6 {
                xn[r] += alpha * step[r];
            }
            let taun: Vec<f64> = (0..n).map(|i| tau[i] + alpha * step[6 + i]).collect();
            match assemble(m, l0, &xn, &taun, &active, &hv) {
                Ok(a) => {
                    let phi = merit(&a, &active);
                    if phi.is_finite() && (phi <= (1.0 - 1e-4 * alpha) * phi0 || phi < 1e-30) {
                        accepted = Some((xn, taun, a));
                        break;
                    }
                }
                // A trial point where the geometry or a catenary is undefined is too long a
                // step: halve it.
                Err(StaticsError::Geometry(_) | StaticsError::Catenary { .. }) => {}
                Err(e) => return Err(e),
            }
            alpha *= 0.5;
        }
        let (xn, mut taun, _) = match accepted {
            Some(v) => {
                mu *= 0.1;
                if mu < 1e-9 * weight {
                    mu = 0.0;
                }
                v
            }
            None => {
                // No descent along the Newton direction. Within 1000 times the
                // tolerance this is round-off (catenary and pulley evaluations are
                // accurate to ~1e-14 relative): accept the iterate.
                if consistent
                    && asm.force_res <= 1e3 * ftol
                    && asm.length_res <= 1e3 * opts.length_tolerance
                {
                    break;
                }
                // Otherwise regularise and retry.
                mu = raise_damping(mu, weight, iterations, &asm, &active)?;
                continue;
            }
        };
        x = xn;
        // Active-set update.
        let rd = RotationDerivatives::new(&x);
        for i in 0..n {
            if m.sag_weights[i] > 0.0 {
                continue;
            }
            if active[i] && taun[i] < 0.0 {
                active[i] = false;
                taun[i] = 0.0;
            } else if !active[i] {
                let l = eval_cable(&m.robot.cables()[i], &rd)?.state.length;
                if l > l0[i] * (1.0 + 1e-12) {
                    active[i] = true;
                    let t = m.laws[i].tension((l - l0[i]) / l0[i]);
                    taun[i] = if t.is_finite() { t } else { 0.0 };
                } else {
                    taun[i] = 0.0;
                }
            }
        }
        tau = taun;
        asm = assemble(m, l0, &x, &tau, &active, &hv)?;
        hv.clone_from(&asm.hv);
    }
    hv.clone_from(&asm.hv);
    check_stability(m, l0, &asm, &tau, &active)?;
    let tensions = (0..n)
        .map(|i| {
            if m.sag_weights[i] > 0.0 {
                asm.cat_tension[i]
            } else {
                tau[i]
            }
        })
        .collect();
    Ok(Equilibrium {
        pose: x,
        tensions,
        lengths: asm.evals.iter().map(|e| e.state.length).collect(),
        taut: active,
        platform_forces: asm.forces,
        end_forces: hv,
        iterations,
    })
}
