//! The peer: the `levenberg-marquardt` crate (0.15, on nalgebra 0.34) on the identical
//! weighted residuals `sqrt(w_i) r_i` and Jacobian rows `sqrt(w_i) J_i` that sheave's
//! built-in channels give, and the calibration of its tolerance to sheave's accuracy.

use crate::{PEER_SLACK, PEER_TOLERANCES};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt as PeerLm, TerminationReason};
use nalgebra34::allocator::{Allocator, Reallocator};
use nalgebra34::storage::Owned;
use nalgebra34::{
    Const, DefaultAllocator, Dim, DimMax, DimMaximum, DimMin, Dyn, OMatrix, OVector, U6,
};
use serde_json::json;
use sheave_estimate::channel::{EvalContext, ResidualKind};
use sheave_experiments::bench::{BATCH, Cache, Figures, Outcome, Problem, Runner, Sample, figures};
use sheave_model::{PoseVector, wrap_angle};
use std::hint::black_box;
use std::time::Instant;

/// The IRMA4U problem as the peer crate sees it: residuals `sqrt(w_i) r_i` and
/// Jacobian rows `sqrt(w_i) dr_i/dzeta`, both computed when the parameters are set
/// (the peer asks for them separately through `&self`).
pub struct PeerProblem<'a, M: Dim>
where
    DefaultAllocator: Allocator<M> + Allocator<M, U6>,
{
    problem: &'a Problem,
    z: &'a [f64],
    cache: &'a mut [Cache],
    x: nalgebra34::Vector6<f64>,
    r: OVector<f64, M>,
    j: OMatrix<f64, M, U6>,
    ok: bool,
    jacobians: std::cell::Cell<u32>,
}

impl<'a, M: Dim> PeerProblem<'a, M>
where
    DefaultAllocator: Allocator<M> + Allocator<M, U6>,
{
    /// The problem of sample `z` with `m` residuals, its parameters set to `x0`.
    #[inline]
    pub fn new(
        problem: &'a Problem,
        z: &'a [f64],
        cache: &'a mut [Cache],
        m: M,
        x0: &PoseVector,
    ) -> Self {
        let mut p = PeerProblem {
            problem,
            z,
            cache,
            x: nalgebra34::Vector6::zeros(),
            r: OVector::zeros_generic(m, Const::<1>),
            j: OMatrix::zeros_generic(m, Const::<6>),
            ok: false,
            jacobians: std::cell::Cell::new(0),
        };
        p.set_params(&nalgebra34::Vector6::from_column_slice(x0.as_slice()));
        p
    }

    /// Current parameters as sheave's pose vector.
    pub fn pose(&self) -> PoseVector {
        PoseVector::from_column_slice(self.x.as_slice())
    }

    /// `|sqrt(W) r|^2 / 2` at the current parameters.
    pub fn cost(&self) -> f64 {
        0.5 * self.r.norm_squared()
    }

    #[inline]
    fn evaluate(&mut self) {
        let x = PoseVector::from_column_slice(self.x.as_slice());
        let p = &self.problem;
        let mut ctx = EvalContext::with_parts(&p.robot, &x, self.cache, &p.parts);
        self.ok = true;
        for (k, c) in self.problem.channels.iter().enumerate() {
            match c.builtin.predict(&mut ctx) {
                Ok((h, row)) => {
                    let mut r = h - self.z[k];
                    if c.kind == ResidualKind::Angle {
                        r = wrap_angle(r);
                    }
                    let s = self.problem.sqrt_w[k];
                    self.r[k] = s * r;
                    for (col, v) in row.iter().enumerate() {
                        self.j[(k, col)] = s * v;
                    }
                }
                Err(_) => {
                    self.ok = false;
                    return;
                }
            }
        }
    }
}

impl<M: Dim> LeastSquaresProblem<f64, M, U6> for PeerProblem<'_, M>
where
    DefaultAllocator: Allocator<M> + Allocator<M, U6>,
{
    type ResidualStorage = Owned<f64, M>;
    type JacobianStorage = Owned<f64, M, U6>;
    type ParameterStorage = Owned<f64, U6>;

    #[inline]
    fn set_params(&mut self, x: &nalgebra34::Vector6<f64>) {
        self.x = *x;
        self.evaluate();
    }

    #[inline]
    fn params(&self) -> nalgebra34::Vector6<f64> {
        self.x
    }

    #[inline]
    fn residuals(&self) -> Option<OVector<f64, M>> {
        self.ok.then(|| self.r.clone())
    }

    #[inline]
    fn jacobian(&self) -> Option<OMatrix<f64, M, U6>> {
        self.jacobians.set(self.jacobians.get() + 1);
        self.ok.then(|| self.j.clone())
    }
}

/// One peer solve of `s` with `m` residuals.
#[inline]
pub fn peer_solve<M>(
    cfg: &PeerLm<f64>,
    p: &Problem,
    s: &Sample,
    cache: &mut [Cache],
    m: M,
) -> Outcome
where
    M: DimMin<U6> + DimMax<U6>,
    DefaultAllocator: Allocator<M>
        + Allocator<M, U6>
        + Allocator<U6>
        + Reallocator<f64, M, U6, DimMaximum<M, U6>, U6>,
{
    let prob = PeerProblem::new(p, &s.z, cache, m, black_box(&s.start));
    let (prob, rep) = cfg.minimize(prob);
    Outcome {
        pose: prob.pose(),
        iterations: prob.jacobians.get(),
        evaluations: rep.number_of_evaluations as u32,
        converged: rep.termination.was_successful(),
        status: match rep.termination {
            TerminationReason::Converged {
                ftol: true,
                xtol: true,
            } => "ftol_and_xtol",
            TerminationReason::Converged { ftol: true, .. } => "ftol",
            TerminationReason::Converged { .. } => "xtol",
            TerminationReason::Orthogonal => "gtol",
            TerminationReason::ResidualsZero => "residuals_zero",
            TerminationReason::LostPatience => "lost_patience",
            TerminationReason::NoImprovementPossible(_) => "no_improvement_possible",
            TerminationReason::User(_) => "geometry_undefined",
            TerminationReason::Numerical(_) => "numerical",
            _ => "usage",
        },
    }
}

/// The peer with `ftol = xtol = tol`.
pub fn peer_config(tol: f64) -> PeerLm<f64> {
    PeerLm::new().with_tol(tol)
}

/// A timed peer solver over `p`'s samples, with fixed-size matrices (`U11 x U6` or
/// `U8 x U6`) when `fixed` and the residual count is 11 or 8, else `Dyn x U6`.
pub fn peer_runner<'a>(
    cfg: PeerLm<f64>,
    p: &'a Problem,
    cache: &'a mut [Cache],
    fixed: bool,
) -> Runner<'a> {
    let m = p.channels.len();
    Box::new(move |i| {
        let s = &p.samples[i];
        let t = Instant::now();
        for _ in 0..BATCH {
            if fixed && m == 11 {
                black_box(peer_solve(&cfg, p, s, cache, Const::<11>));
            } else if fixed && m == 8 {
                black_box(peer_solve(&cfg, p, s, cache, Const::<8>));
            } else {
                black_box(peer_solve(&cfg, p, s, cache, Dyn(m)));
            }
        }
        t.elapsed().as_nanos() as u64
    })
}

/// The peer's tolerance matched to one sheave solver's accuracy.
pub struct Calibration {
    /// `ftol = xtol`.
    pub tol: f64,
    /// Whether some rung of the ladder reached the goal.
    pub met: bool,
    /// Mean distance to the optimum to reach (m, rad).
    pub goal: (f64, f64),
    /// Each rung tried: tolerance, accuracy, evaluations.
    pub ladder: Vec<serde_json::Value>,
    /// The peer's outcomes at `tol`.
    pub outcomes: Vec<Outcome>,
}

/// The loosest `ftol = xtol` of `PEER_TOLERANCES` at which the peer (untimed) converges
/// on every sample and is on average as close to the optimum, in position and in
/// orientation, as `target` (within `PEER_SLACK`; floor 1 nm, 1 nrad); the tightest if
/// none is.
pub fn calibrate(p: &Problem, target: &Figures, cache: &mut [Cache]) -> Calibration {
    let goal = (target.opt_pos.0.max(1e-9), target.opt_ori.0.max(1e-9));
    let m = p.channels.len();
    let mut ladder = Vec::new();
    let mut last = None;
    for &tol in &PEER_TOLERANCES {
        let cfg = peer_config(tol);
        let out: Vec<Outcome> = p
            .samples
            .iter()
            .map(|s| peer_solve(&cfg, p, s, cache, Dyn(m)))
            .collect();
        let f = figures("", &p.samples, &out);
        ladder.push(json!({
            "tol": tol, "opt_pos_mean": f.opt_pos.0, "opt_ori_mean": f.opt_ori.0,
            "converged": f.converged, "evals_mean": f.evals_mean,
        }));
        let met = f.converged == 1.0
            && f.opt_pos.0 <= PEER_SLACK * goal.0
            && f.opt_ori.0 <= PEER_SLACK * goal.1;
        last = Some((tol, out));
        if met {
            let (tol, outcomes) = last.expect("set");
            return Calibration {
                tol,
                met,
                goal,
                ladder,
                outcomes,
            };
        }
    }
    let (tol, outcomes) = last.expect("non-empty ladder");
    Calibration {
        tol,
        met: false,
        goal,
        ladder,
        outcomes,
    }
}
