//! Statics of the simulated machine: forward statics (commanded unstretched lengths to
//! the pose at rest), the inverse geometrico-static model of under-actuated robots and
//! the tension distribution of over-constrained ones.
//!
//! # Forward statics
//! The pose `zeta` at rest minimises the potential energy
//! `U(zeta) = m g0 z_G(zeta) + sum_i E_i(l_i(zeta))`, with `E_i` the elastic energy of
//! cable `i` (zero while slack). For the stiff yaw mode of
//! IRMA4U, the solver does not minimise `U` as a stiff penalty but solves its
//! stationarity conditions in the smooth *mixed* form, pose and tensions as unknowns:
//!
//! ```text
//! dU_g/dzeta + sum_i tau_i dl_i/dzeta = 0                  (6 equations)
//! l_i(zeta) - L0_i (1 + eps_i(tau_i)) = 0    for taut cables  (one per cable)
//! tau_i = 0                                  for slack cables
//! ```
//!
//! where `eps_i(tau)` is the cable's strain law ([`CableLaw`]; zero for an inextensible
//! cable, which makes the same equations the rigid model). Newton's method on this
//! system uses the analytic gradients and Hessians of [`crate::kinematics`]; it is
//! damped by step-length limits, a backtracking line search on the scaled residual and
//! a Levenberg term when the linear system is singular. Slack cables are handled by an
//! active set (a taut cable whose tension turns negative goes slack; a slack cable
//! whose geometric length exceeds its unstretched length becomes taut). At the end the
//! equilibrium's stability is checked: the energy Hessian reduced to the motions the
//! inextensible cables allow must be positive definite, else [`StaticsError::Unstable`].
//!
//! Cables with weight (the `sag` effect) are Irvine elastic catenaries in the vertical
//! plane through the straight model's exit point B and the platform anchor A: they
//! enter the equations through their end force on the platform and its stiffness
//! (see `docs/simulator.md` for the limits of this model).

use crate::bounded;
use crate::catenary::Catenary;
use crate::error::StaticsError;
use crate::kinematics::{CableEval, GRAVITY, RotationDerivatives, eval_cable, gravity_terms};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};
pub use sheave_effects::CableLaw;
use sheave_model::{Coordinate, PoseVector, Robot};

/// The simulated machine: the true geometry (a [`Robot`], possibly perturbed by the
/// scenario's effects), the true mass properties (platform plus payload), and the
/// cable laws and weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Machine {
    /// True geometry and sensors.
    pub robot: Robot,
    /// Mass carried (kg): platform plus payload.
    pub mass: f64,
    /// Centre of gravity of that mass in the platform frame (m).
    pub center_of_gravity: Vector3<f64>,
    /// Strain law per cable.
    pub laws: Vec<CableLaw>,
    /// Weight per unstretched length per cable for sag (N/m); 0 is a straight cable.
    pub sag_weights: Vec<f64>,
    /// Target tension of the tension distribution of over-constrained robots (N);
    /// `None` is the middle of each cable's limits.
    pub tension_target: Option<f64>,
}

impl Machine {
    /// The robot as the simple model sees it: inextensible, massless, straight cables.
    pub fn rigid(robot: &Robot) -> Machine {
        Machine {
            robot: robot.clone(),
            mass: robot.platform.mass,
            center_of_gravity: robot.platform.center_of_gravity,
            laws: vec![CableLaw::RIGID; robot.cable_count()],
            sag_weights: vec![0.0; robot.cable_count()],
            tension_target: None,
        }
    }

    /// The robot with the linear elastic cables of its description (EA from the file).
    pub fn elastic(robot: &Robot) -> Machine {
        let mut m = Machine::rigid(robot);
        m.laws = robot
            .cables
            .iter()
            .map(|c| CableLaw::linear(c.stiffness))
            .collect();
        m
    }

    /// Number of cables.
    pub fn cable_count(&self) -> usize {
        self.robot.cable_count()
    }

    /// `true` when every cable is inextensible and weightless.
    pub fn is_rigid(&self) -> bool {
        self.laws.iter().all(|l| l.is_rigid()) && self.sag_weights.iter().all(|&w| w == 0.0)
    }

    /// Weight of the carried mass (N).
    pub fn weight(&self) -> f64 {
        self.mass * GRAVITY
    }
}

/// A static equilibrium of the machine.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Pose at rest.
    pub pose: PoseVector,
    /// Cable tension at the frame end (N), 0 when slack.
    pub tensions: Vec<f64>,
    /// Geometric cable length D to A of the straight model at the pose (m).
    pub lengths: Vec<f64>,
    /// Whether each cable is taut.
    pub taut: Vec<bool>,
    /// Force each cable exerts on the platform at its anchor A (N, world frame).
    pub platform_forces: Vec<Vector3<f64>>,
    /// Catenary end forces `(H, V)` for sagging cables (N), zero for straight ones.
    pub end_forces: Vec<(f64, f64)>,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Tolerances and limits of the statics solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticsOptions {
    /// Largest number of Newton iterations.
    pub max_iterations: usize,
    /// Force tolerance relative to the carried weight (-): assumed 1e-9, far below any
    /// load cell's resolution.
    pub force_tolerance: f64,
    /// Cable-length tolerance (m): assumed 1e-10 m, far below encoder resolution.
    pub length_tolerance: f64,
    /// Largest translation per Newton step (m), assumed 0.05 m.
    pub max_translation_step: f64,
    /// Largest rotation per Newton step (rad), assumed 0.1 rad.
    pub max_rotation_step: f64,
}

impl Default for StaticsOptions {
    fn default() -> Self {
        StaticsOptions {
            max_iterations: 100,
            force_tolerance: 1e-9,
            length_tolerance: 1e-10,
            max_translation_step: 0.05,
            max_rotation_step: 0.1,
        }
    }
}

/// Net wrench on the platform (force, then moment about P; N and N m, world frame):
/// gravity plus the cable forces of `eq`. Zero at an equilibrium.
pub fn net_wrench(m: &Machine, eq: &Equilibrium) -> Vector6<f64> {
    let rd = RotationDerivatives::new(&eq.pose);
    let g = Vector3::new(0.0, 0.0, -m.weight());
    let mut f = g;
    let mut mo = (rd.r * m.center_of_gravity).cross(&g);
    for (c, fc) in m.robot.cables.iter().zip(&eq.platform_forces) {
        let o = rd.r * c.platform_anchor;
        f += fc;
        mo += o.cross(fc);
    }
    Vector6::new(f.x, f.y, f.z, mo.x, mo.y, mo.z)
}

fn check_lengths(m: &Machine, l0: &[f64]) -> Result<(), StaticsError> {
    if l0.len() != m.cable_count() {
        return Err(StaticsError::Invalid(format!(
            "{} unstretched lengths given for a robot with {} cables",
            l0.len(),
            m.cable_count()
        )));
    }
    for (i, &l) in l0.iter().enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(StaticsError::Invalid(format!(
                "unstretched length of cable {} is {l} m, not a positive finite number",
                i + 1
            )));
        }
    }
    Ok(())
}

/// Per-cable contribution at one iterate.
struct Assembled {
    f: DVector<f64>,
    k: DMatrix<f64>,
    evals: Vec<CableEval>,
    forces: Vec<Vector3<f64>>,
    hv: Vec<(f64, f64)>,
    cat_tension: Vec<f64>,
    force_res: f64,
    length_res: f64,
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
    let mu = if mu == 0.0 { 1e-6 * weight } else { mu * 10.0 };
    // Negated so that a NaN or infinite weight ends the damping loop too.
    if !(mu > 0.0 && mu <= 1e6 * weight && mu.is_finite()) {
        return Err(StaticsError::NoEquilibrium {
            iterations,
            force_residual: asm.force_res,
            length_residual: asm.length_res,
            taut: active.iter().filter(|&&a| a).count(),
        });
    }
    Ok(mu)
}

/// Evaluates residual and Jacobian of the mixed system.
fn assemble(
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
    for (i, c) in m.robot.cables.iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        let w = m.sag_weights[i];
        if w > 0.0 {
            let (force, stiff, h, v, t_frame) = catenary_element(m, i, l0[i], &e, hv_start[i])?;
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

/// The catenary element of cable `i`: force on the platform at A, its derivative with
/// respect to A (the exit point B held fixed), end forces and frame-end tension.
fn catenary_element(
    m: &Machine,
    i: usize,
    l0: f64,
    e: &CableEval,
    start: (f64, f64),
) -> Result<(Vector3<f64>, Matrix3<f64>, f64, f64, f64), StaticsError> {
    let c = &m.robot.cables[i];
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
        Ok((force, stiff, h, v, h.hypot(v - wt)))
    } else {
        // Lower support is the platform: the cable pulls it with (H e_lu, V - W), e_lu = -ehat.
        let elu = -ehat;
        let force = elu * h + zhat * (v - wt);
        // d e_lu / da = -P_h / x (e_lu points from A to B).
        let stiff = elu * dh_da.transpose() - ph * (h / xh) + zhat * dv_da.transpose();
        Ok((force, stiff, h, v, h.hypot(v)))
    }
}

/// Largest cable strain an equilibrium may need (-). Assumed: 5 %, beyond the
/// breaking strain of steel (~2 %) and of UHMWPE fibre ropes (~3.5 %).
pub const MAX_STRAIN: f64 = 0.05;

/// Solves the forward statics: the stable pose at rest for unstretched lengths `l0`,
/// starting from `guess` (and, for a warm start, the previous equilibrium `warm`).
///
/// Fails with a [`StaticsError`] when Newton's method finds no equilibrium, when the
/// equilibrium is unstable, when the cable geometry breaks down on the way, or when
/// the equilibrium would need a strain above [`MAX_STRAIN`].
pub fn forward_statics(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    warm: Option<&Equilibrium>,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    let eq = forward_statics_unchecked(m, l0, guess, warm, opts)?;
    for (i, c) in m.robot.cables.iter().enumerate() {
        let strain = m.laws[i].strain(eq.tensions[i]);
        if strain > MAX_STRAIN {
            return Err(StaticsError::Overstretched {
                cable: c.index,
                strain_percent: 100.0 * strain,
                tension: eq.tensions[i],
            });
        }
    }
    Ok(eq)
}

fn forward_statics_unchecked(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    warm: Option<&Equilibrium>,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    check_lengths(m, l0)?;
    if !guess.iter().all(|v| v.is_finite()) {
        return Err(StaticsError::Invalid(
            "the starting pose is not finite".into(),
        ));
    }
    let n = m.cable_count();
    if m.is_rigid() && n > 6 {
        return rigid_over_constrained(m, l0, guess, opts);
    }
    if m.sag_weights.iter().all(|&w| w == 0.0) && m.laws.iter().all(|l| !l.is_rigid()) {
        return primal_newton(m, l0, guess, opts);
    }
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
            for (i, c) in m.robot.cables.iter().enumerate() {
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
        let tn = step.rows(0, 3).norm();
        let rn = step.rows(3, 3).norm();
        let mut alpha: f64 = 1.0;
        if tn > opts.max_translation_step {
            alpha = alpha.min(opts.max_translation_step / tn);
        }
        if rn > opts.max_rotation_step {
            alpha = alpha.min(opts.max_rotation_step / rn);
        }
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
                let l = eval_cable(&m.robot.cables[i], &rd)?.state.length;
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
    for (i, c) in m.robot.cables.iter().enumerate() {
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
fn primal_newton(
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
                    mu = if mu == 0.0 { 1e-10 * scale } else { mu * 10.0 };
                    // Negated so that a NaN or infinite scale ends the loop too.
                    if !(mu > 0.0 && mu <= 1e8 * scale && mu.is_finite()) {
                        return Err(fail(iterations, &p));
                    }
                }
            }
        };
        let mut d = -chol.solve(&p.gradient);
        let (tn, rn) = (d.fixed_rows::<3>(0).norm(), d.fixed_rows::<3>(3).norm());
        let mut lim: f64 = 1.0;
        if tn > opts.max_translation_step {
            lim = lim.min(opts.max_translation_step / tn);
        }
        if rn > opts.max_rotation_step {
            lim = lim.min(opts.max_rotation_step / rn);
        }
        d *= lim;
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
                mu = if mu == 0.0 { 1e-6 * scale } else { mu * 10.0 };
                if !(mu > 0.0 && mu <= 1e8 * scale && mu.is_finite()) {
                    return Err(fail(iterations, &p));
                }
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

/// Stability: the energy Hessian, reduced to the motions the taut inextensible cables
/// allow, must be positive definite.
fn check_stability(
    m: &Machine,
    l0: &[f64],
    asm: &Assembled,
    tau: &[f64],
    active: &[bool],
) -> Result<(), StaticsError> {
    let n = m.cable_count();
    let mut s = Matrix6::zeros();
    for r in 0..6 {
        for c in 0..6 {
            s[(r, c)] = asm.k[(r, c)];
        }
    }
    let mut rigid_rows: Vec<Vector6<f64>> = Vec::new();
    for i in 0..n {
        if m.sag_weights[i] > 0.0 || !active[i] {
            continue;
        }
        let g = asm.evals[i].gradient;
        let comp = l0[i] * m.laws[i].compliance(tau[i]);
        if comp > 0.0 {
            s += g * g.transpose() / comp;
        } else {
            rigid_rows.push(g);
        }
    }
    let reduced = if rigid_rows.is_empty() {
        DMatrix::from_iterator(6, 6, s.iter().copied())
    } else {
        let jt = DMatrix::from_fn(6, rigid_rows.len(), |r, c| rigid_rows[c][r]);
        let svd = bounded::svd(
            jt.clone(),
            true,
            false,
            "the stability check's cable Jacobian",
        )?;
        let Some(u) = svd.u else {
            return Err(StaticsError::NonFinite {
                what: "the stability check's cable Jacobian".into(),
            });
        };
        let smax = svd.singular_values.max();
        let rank = svd
            .singular_values
            .iter()
            .filter(|&&v| v > 1e-10 * smax)
            .count();
        if rank >= 6 {
            return Ok(());
        }
        // Columns of U beyond the rank span the null space of J (motions keeping the
        // inextensible cables' lengths). nalgebra's thin SVD gives min(6, r) columns,
        // so complete the basis explicitly.
        let full = complete_basis(&u.columns(0, rank).into_owned());
        let nb = full.columns(rank, 6 - rank).into_owned();
        let sd = DMatrix::from_iterator(6, 6, s.iter().copied());
        nb.transpose() * sd * nb
    };
    let sym = (&reduced + reduced.transpose()) * 0.5;
    if sym.clone().cholesky().is_none() {
        let min = bounded::min_symmetric_eigenvalue_dyn(sym);
        return Err(StaticsError::Unstable { pivot: min });
    }
    Ok(())
}

/// Completes `q` (6 x r, orthonormal columns) to an orthonormal basis of R^6.
fn complete_basis(q: &DMatrix<f64>) -> DMatrix<f64> {
    let r = q.ncols();
    let mut cols: Vec<DVector<f64>> = (0..r).map(|c| q.column(c).into_owned()).collect();
    for e in 0..6 {
        if cols.len() == 6 {
            break;
        }
        let mut v = DVector::zeros(6);
        v[e] = 1.0;
        for c in &cols {
            let p = c.dot(&v);
            v -= c * p;
        }
        let nv = v.norm();
        if nv > 1e-6 {
            cols.push(v / nv);
        }
    }
    DMatrix::from_columns(&cols)
}

/// Rigid over-constrained robot: the pose is fixed by kinematics (all cables at their
/// unstretched lengths), the tensions are indeterminate and taken from the tension
/// distribution.
fn rigid_over_constrained(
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
        for (i, c) in m.robot.cables.iter().enumerate() {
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
        let mut scale: f64 = 1.0;
        let (tn, rn) = (dx.fixed_rows::<3>(0).norm(), dx.fixed_rows::<3>(3).norm());
        if tn > opts.max_translation_step {
            scale = scale.min(opts.max_translation_step / tn);
        }
        if rn > opts.max_rotation_step {
            scale = scale.min(opts.max_rotation_step / rn);
        }
        x += dx * scale;
        if dx.norm() < 1e-13 {
            break;
        }
    }
    let rd = RotationDerivatives::new(&x);
    let mut worst = (0.0, 0);
    let mut lengths = Vec::with_capacity(n);
    for (i, c) in m.robot.cables.iter().enumerate() {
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
    for (i, c) in m.robot.cables.iter().enumerate() {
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

/// Structure matrix `A` (6 x n, columns `dl_i/dzeta`) and gravity gradient at a pose.
fn structure(
    m: &Machine,
    x: &PoseVector,
) -> Result<(DMatrix<f64>, Vector6<f64>, Vec<CableEval>), StaticsError> {
    let rd = RotationDerivatives::new(x);
    let (_, gg, _) = gravity_terms(&rd, m.mass, &m.center_of_gravity);
    let mut a = DMatrix::zeros(6, m.cable_count());
    let mut evals = Vec::with_capacity(m.cable_count());
    for (i, c) in m.robot.cables.iter().enumerate() {
        let e = eval_cable(c, &rd)?;
        a.set_column(i, &e.gradient);
        evals.push(e);
    }
    Ok((a, gg, evals))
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
    let (a, gg, _) = structure(m, pose)?;
    let limits: Vec<(f64, f64)> = m
        .robot
        .cables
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
) -> Result<(PoseVector, Vec<f64>, Vec<f64>), StaticsError> {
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
    let (a, gg, _) = structure(m, &x)?;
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
        for (i, c) in m.robot.cables.iter().enumerate() {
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
    for (i, c) in m.robot.cables.iter().enumerate() {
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
            .cables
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
    Ok((x, tensions, l0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(name: &str) -> Robot {
        Robot::load(format!(
            "{}/../../robots/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    }

    fn assert_balanced(m: &Machine, eq: &Equilibrium, tol: f64) {
        let w = net_wrench(m, eq);
        assert!(
            w.fixed_rows::<3>(0).norm() < tol * m.weight()
                && w.fixed_rows::<3>(3).norm() < tol * m.weight(),
            "net wrench {w:?}"
        );
        assert!(
            eq.tensions.iter().all(|&t| t >= 0.0),
            "tensions {:?}",
            eq.tensions
        );
    }

    #[test]
    fn strain_law_inverts() {
        let law = CableLaw {
            stiffness: 1e5,
            toe_strain: 2e-3,
            toe_tension: 30.0,
        };
        for &t in &[0.0, 1.0, 25.0, 100.0, 1000.0] {
            let e = law.strain(t);
            assert!((law.tension(e) - t).abs() < 1e-8 * (1.0 + t));
        }
        assert_eq!(CableLaw::linear(1e5).tension(1e-3), 100.0);
    }

    #[test]
    fn irma4u_igsm_balances_and_elastic_limit_matches_rigid() {
        let r = robot("irma4u");
        let rigid = Machine::rigid(&r);
        let target = PoseVector::new(0.1, -0.05, 0.6, 0.0, 0.0, 0.003);
        let (pose, tau, lengths) = inverse_geometrico_static(&rigid, &target, &r.actuated).unwrap();
        assert!((pose[0] - 0.1).abs() < 1e-15 && (pose[5] - 0.003).abs() < 1e-15);
        assert!(tau.iter().all(|&t| t > 10.0), "{tau:?}");
        // Forward statics of the rigid machine with those lengths returns the IGSM pose.
        let eq = forward_statics(
            &rigid,
            &lengths,
            &r.home.to_vector(),
            None,
            &StaticsOptions::default(),
        )
        .unwrap();
        assert!(
            (eq.pose - pose).norm() < 1e-8,
            "{:?} vs {:?}",
            eq.pose,
            pose
        );
        assert_balanced(&rigid, &eq, 1e-8);
        // Elastic machines with growing EA, lengths stretched-back: converge to the rigid model.
        let mut last = f64::INFINITY;
        for &ea in &[1e4, 1e6, 1e8, 1e10] {
            let mut m = Machine::rigid(&r);
            m.laws = vec![CableLaw::linear(ea); 4];
            let eq =
                forward_statics(&m, &lengths, &pose, None, &StaticsOptions::default()).unwrap();
            // Tolerance 1e-7 of the weight: with EA = 1e10 N the tensions' round-off
            // (EA/L * 4 eps l) is about 1e-6 N.
            assert_balanced(&m, &eq, 1e-7);
            let d = (eq.pose - pose).norm();
            assert!(d < last, "EA {ea}: {d} not below {last}");
            last = d;
        }
        assert!(last < 1e-6, "EA = 1e10 still {last} from rigid");
    }

    #[test]
    fn ipanema3_elastic_statics_reproduces_tension_distribution() {
        let r = robot("ipanema3");
        let m = Machine::elastic(&r);
        let pose = PoseVector::new(0.3, -0.2, 0.1, 0.0, 0.0, 0.0);
        let tau = tension_distribution(&m, &pose, Some(800.0)).unwrap();
        for (c, t) in r.cables.iter().zip(&tau) {
            assert!(*t >= c.tension_min - 1e-9 && *t <= c.tension_max + 1e-9);
        }
        let lengths = r
            .cable_lengths(&sheave_model::Pose::from_vector(&pose))
            .unwrap();
        let l0: Vec<f64> = (0..8)
            .map(|i| lengths[i] / (1.0 + m.laws[i].strain(tau[i])))
            .collect();
        let eq = forward_statics(
            &m,
            &l0,
            &r.home.to_vector(),
            None,
            &StaticsOptions::default(),
        )
        .unwrap();
        assert!((eq.pose - pose).norm() < 1e-9, "{:?}", eq.pose - pose);
        for i in 0..8 {
            assert!(
                (eq.tensions[i] - tau[i]).abs() < 1e-5,
                "{} vs {}",
                eq.tensions[i],
                tau[i]
            );
        }
        assert_balanced(&m, &eq, 1e-8);
    }

    #[test]
    fn slack_cable_is_detected_and_carries_nothing() {
        let r = robot("irma4u");
        let m = Machine::elastic(&r);
        let (pose, _, lengths) = inverse_geometrico_static(
            &Machine::rigid(&r),
            &PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0),
            &r.actuated,
        )
        .unwrap();
        let mut l0 = lengths.clone();
        l0[0] += 0.05; // pay out 5 cm more on cable 1: it goes slack
        let eq = forward_statics(&m, &l0, &pose, None, &StaticsOptions::default()).unwrap();
        assert!(!eq.taut[0] && eq.tensions[0] == 0.0);
        assert!(eq.lengths[0] < l0[0]);
        assert_balanced(&m, &eq, 1e-8);
    }

    #[test]
    fn impossible_command_is_refused() {
        let r = robot("irma4u");
        let m = Machine::elastic(&r);
        // 0.2 m cables cannot reach a platform 1 m below the pulleys without pulling it
        // into them.
        let e = forward_statics(
            &m,
            &[0.2; 4],
            &r.home.to_vector(),
            None,
            &StaticsOptions::default(),
        );
        // Refused for its physics (no stable equilibrium, outside the workspace, or a
        // cable stretched beyond its law), not as invalid input: it is well formed.
        assert!(
            matches!(
                e,
                Err(StaticsError::NoEquilibrium { .. }
                    | StaticsError::Unstable { .. }
                    | StaticsError::OutsideWorkspace { .. }
                    | StaticsError::Overstretched { .. }
                    | StaticsError::Geometry(_))
            ),
            "{e:?}"
        );
        let e = forward_statics(
            &m,
            &[1.0, f64::NAN, 1.0, 1.0],
            &r.home.to_vector(),
            None,
            &StaticsOptions::default(),
        );
        assert!(matches!(e, Err(StaticsError::Invalid(_))));
    }

    #[test]
    fn robocrane_rigid_matches_unique_tensions() {
        let r = robot("robocrane");
        let m = Machine::rigid(&r);
        let pose = r.home.to_vector();
        let tau = tension_distribution(&m, &pose, None).unwrap();
        let l0 = r.cable_lengths(&r.home).unwrap();
        let eq = forward_statics(
            &m,
            &l0,
            &(pose + PoseVector::new(0.01, 0.0, 0.01, 0.0, 0.0, 0.0)),
            None,
            &StaticsOptions::default(),
        )
        .unwrap();
        assert!((eq.pose - pose).norm() < 1e-9);
        for i in 0..6 {
            assert!((eq.tensions[i] - tau[i]).abs() < 1e-6 * m.weight());
        }
        assert_balanced(&m, &eq, 1e-8);
    }

    #[test]
    fn sagging_cables_balance_and_approach_straight_as_weight_vanishes() {
        let r = robot("irma4u");
        let (pose, _, lengths) = inverse_geometrico_static(
            &Machine::rigid(&r),
            &PoseVector::new(0.1, 0.05, 0.6, 0.0, 0.0, 0.0),
            &r.actuated,
        )
        .unwrap();
        let straight = Machine::elastic(&r);
        let l0: Vec<f64> = lengths.iter().map(|l| l * (1.0 - 4e-4)).collect();
        let eq0 = forward_statics(&straight, &l0, &pose, None, &StaticsOptions::default()).unwrap();
        let mut last = f64::INFINITY;
        for &w in &[3.0, 0.3, 0.03, 1e-6] {
            let mut m = Machine::elastic(&r);
            m.sag_weights = vec![w; 4];
            let eq = forward_statics(&m, &l0, &eq0.pose, None, &StaticsOptions::default()).unwrap();
            assert_balanced(&m, &eq, 1e-7);
            let d = (eq.pose - eq0.pose).norm();
            assert!(d < last, "w {w}: {d}");
            last = d;
        }
        assert!(last < 1e-6, "{last}");
    }
}
