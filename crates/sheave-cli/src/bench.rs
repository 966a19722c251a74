//! `sheave bench [--json] [--samples N] [--robots DIR] [--models DIR]`: times, in one
//! process and on the same samples, sheave's Gauss-Newton and Levenberg-Marquardt on the
//! IRMA4U problem (4 cable lengths, 4 swivel angles, 3 AHRS angles), Gauss-Newton on
//! IPAnema 3's 8 cable lengths, and the `levenberg-marquardt` crate (0.15) on the
//! identical weighted residuals `sqrt(w_i) r_i` and Jacobian rows `sqrt(w_i) J_i` of
//! both problems. `--count WORKLOAD` replaces the timing by untimed passes for an
//! instruction count under callgrind (docs/estimation.md, "Performance").
//!
//! Fairness (what is equal for every solver):
//! - the samples: random valid poses around the robot's home pose, measurements by
//!   inverse kinematics through the library's own channel predictions, plus Gaussian
//!   noise `noise * e_i` (default `e_i`, the error model's expected error; `--noise 0`
//!   is noise-free), wrapped for angles;
//! - the starts: 1 cm from the true position in a random direction and 0.5 deg from
//!   the true rotation about a random axis;
//! - the residuals and Jacobian: the peer's adapter evaluates the same built-in
//!   channels (`Builtin::predict` through `EvalContext`, the static dispatch the
//!   estimator uses), so its cost `|sqrt(W) r|^2 / 2` equals sheave's (checked at every
//!   start and reported);
//! - the accuracy: the peer's `ftol = xtol` (`gtol = 0`) is the loosest of a ladder
//!   (1e-1 .. 1e-14) at which its mean distance to the least-squares optimum (a tight
//!   reference solve), in position and in orientation, is within a factor `PEER_SLACK`
//!   (2) of the sheave solver it is compared with (floor 1 nm / 1 nrad): one tolerance
//!   matched to sheave LM (`peer_lm_ns`, `speedup_vs_peer`), one to sheave GN (the GN
//!   ratio), so the peer does no more work than that accuracy needs; every solver's
//!   error against the truth and against the optimum is reported;
//! - the timing: no I/O or allocation of ours inside the timed loop, inputs and results
//!   through `black_box`, one untimed warm-up pass, then `--rounds` passes over all
//!   samples, every solver taking its turn on each sample (so background load hits all
//!   alike), each timed batch being 4 consecutive solves of one sample; the figure is
//!   the median per-solve time over all batches.
//!
//! The peer runs with fixed-size nalgebra matrices (`U11 x U6`, its fastest
//! configuration); the dynamic-size (`Dyn`) variant is timed too.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt as PeerLm, TerminationReason};
use nalgebra::{Rotation3, Unit, Vector3};
use nalgebra34::allocator::{Allocator, Reallocator};
use nalgebra34::storage::Owned;
use nalgebra34::{
    Const, DefaultAllocator, Dim, DimMax, DimMaximum, DimMin, Dyn, OMatrix, OVector, U6,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal, UnitSphere};
use serde_json::json;
use sheave_estimate::channel::{Builtin, EvalContext, ResidualKind};
use sheave_estimate::{
    AnySolver, ChannelSet, Estimator, GaussNewton, LevenbergMarquardt, Termination, Workspace,
};
use sheave_model::{
    CableState, Pose, PoseVector, Robot, rotation_rpy, rpy_from_rotation, wrap_angle,
};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `sheave bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Random poses per robot; every solver solves each from the same start.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// Directory holding irma4u.toml and ipanema3.toml (default: ./robots, else the
    /// checkout's robots/).
    #[arg(long)]
    pub robots: Option<PathBuf>,
    /// Directory holding irma4u-constant.toml and ipanema3-lengths.toml (default:
    /// ./models, else the checkout's models/).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Timed passes over all samples, the solvers interleaved.
    #[arg(long, default_value_t = 30)]
    pub rounds: usize,
    /// Measurement noise in units of each channel's expected error e_i (0: noise-free).
    #[arg(long, default_value_t = 1.0)]
    pub noise: f64,
    /// Seed of the sample generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time effect-aware solves instead: no effects, each supported effect alone, all.
    #[arg(long)]
    pub effects: bool,
    /// Instead of timing, run `--rounds` untimed passes of one workload over the
    /// samples, for an instruction count under callgrind (docs/estimation.md,
    /// "Performance"): `gn`, `lm` (IRMA4U), `ipanema3` (GN), `eval` (one evaluation
    /// of IRMA4U's residuals and rows per sample), `none` (the setup alone).
    #[arg(long, value_name = "WORKLOAD")]
    pub count: Option<String>,
}

/// Consecutive solves of one sample per timed batch (amortises the clock reads).
pub const BATCH: u32 = 4;
/// Warm-start offsets from the truth: position (m) and rotation angle (rad).
pub const START_OFFSET: (f64, f64) = (0.01, 0.5 * std::f64::consts::PI / 180.0);
/// The tension-aware paper's mean time per solve (ms), for the ratio in the report.
pub const PAPER_MS: f64 = 3.6;
/// Target (docs/estimation.md, "Performance"): median IRMA4U Gauss-Newton solve (ns),
/// on a quiet machine.
pub const TARGET_GN_NS: f64 = 1000.0;
/// Target: peer time over sheave time at matched accuracy (LM, GN, IPAnema 3 GN).
pub const TARGET_SPEEDUP: f64 = 3.0;
/// Target: one evaluation of IRMA4U's 11 residuals and rows (ns).
pub const TARGET_EVAL_NS: f64 = 250.0;
/// Target: sheave's time per evaluation beyond the shared evaluation (ns).
pub const TARGET_OVERHEAD_NS: f64 = 150.0;
/// "Comparable accuracy": the peer's mean distance to the optimum may exceed the sheave
/// solver's by this factor (both are far below the noise-level error against the truth).
pub const PEER_SLACK: f64 = 2.0;
/// The peer's `ftol = xtol` ladder, loosest first.
pub const PEER_TOLERANCES: [f64; 14] = [
    1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14,
];

type Cache = Option<(CableState, Vector3<f64>)>;

/// One fused channel lowered to the library's static dispatch, with its constant
/// expected error.
#[derive(Clone, Copy, Debug)]
pub struct Lowered {
    /// The built-in channel.
    pub builtin: Builtin,
    /// Linear or wrapped-angle residual.
    pub kind: ResidualKind,
    /// Expected error `e_i` (weight `1/e_i^2`, tolerance `e_i`).
    pub e: f64,
}

/// Half-widths of the box of random poses around home (m, m, m, rad, rad, rad).
#[derive(Clone, Copy, Debug)]
pub struct PoseBox(pub [f64; 6]);

/// One benchmark sample.
#[derive(Clone, Debug)]
pub struct Sample {
    /// True pose.
    pub truth: PoseVector,
    /// Warm start, `START_OFFSET` from the truth.
    pub start: PoseVector,
    /// Measurements in residual order.
    pub z: Vec<f64>,
    /// The least-squares optimum (tight Gauss-Newton from the start).
    pub optimum: PoseVector,
}

/// A robot, its channels and samples.
pub struct Problem {
    /// Short name (`irma4u`, `ipanema3`).
    pub name: &'static str,
    /// The robot.
    pub robot: Robot,
    /// Error-model file.
    pub model_path: PathBuf,
    /// Channels in residual order.
    pub channels: Vec<Lowered>,
    /// `sqrt(w_i) = 1/e_i`.
    pub sqrt_w: Vec<f64>,
    /// The samples.
    pub samples: Vec<Sample>,
}

/// Reads the robot and error-model files and lowers the channels.
pub fn load(name: &'static str, robot_path: &Path, model_path: &Path) -> Result<Problem, String> {
    let robot = Robot::load(robot_path).map_err(|e| format!("bench: {e}"))?;
    let set = load_set(model_path, &robot)?;
    let mut channels = Vec::with_capacity(set.specs.len());
    for s in &set.specs {
        let label = s.channel.label();
        let builtin = s.channel.builtin(&robot).ok_or_else(|| {
            format!("bench: {}: channel `{label}` is not built in; the benchmark times the built-in channels only, use a shipped model file", model_path.display())
        })?;
        let (w, e) = s.error.weight_and_tolerance(None).map_err(|err| {
            format!("bench: {}: channel `{label}`: {err}; the benchmark uses constant error models (models/irma4u-constant.toml, models/ipanema3-lengths.toml)", model_path.display())
        })?;
        if !(w > 0.0 && w.is_finite()) {
            return Err(format!(
                "bench: {}: channel `{label}` has weight {w}; give a finite positive expected error",
                model_path.display()
            ));
        }
        channels.push(Lowered {
            builtin,
            kind: s.channel.residual_kind(),
            e,
        });
    }
    let sqrt_w = channels.iter().map(|c| 1.0 / c.e).collect();
    Ok(Problem {
        name,
        robot,
        model_path: model_path.to_path_buf(),
        channels,
        sqrt_w,
        samples: Vec::new(),
    })
}

fn load_set(model_path: &Path, robot: &Robot) -> Result<ChannelSet, String> {
    ChannelSet::load(model_path, robot).map_err(|e| format!("bench: {e}"))
}

impl Problem {
    /// An estimator with `solver` over this problem's channels (reads the model file).
    pub fn estimator(&self, solver: AnySolver) -> Result<Estimator, String> {
        let set = load_set(&self.model_path, &self.robot)?;
        Ok(Estimator::with_solver(self.robot.clone(), set, solver))
    }

    /// One filled workspace per sample for `est`.
    pub fn workspaces(&self, est: &Estimator) -> Vec<Workspace> {
        self.samples
            .iter()
            .map(|s| {
                let mut ws = est.workspace();
                for (k, c) in self.channels.iter().enumerate() {
                    ws.set(k, s.z[k], 1.0 / (c.e * c.e), c.e);
                }
                ws
            })
            .collect()
    }

    /// Predictions of every channel at `x`, `None` where the geometry is undefined.
    pub fn predict(&self, x: &PoseVector, cache: &mut [Cache], out: &mut [f64]) -> Option<()> {
        let mut ctx = EvalContext::new(&self.robot, x, cache);
        for (k, c) in self.channels.iter().enumerate() {
            out[k] = c.builtin.predict(&mut ctx).ok()?.0;
        }
        Some(())
    }

    /// Draws `n` samples: truth uniform in `bx` around home, measurements with noise
    /// `noise * e_i`, the start `START_OFFSET` away, the optimum by a tight solve.
    pub fn draw(
        &mut self,
        n: usize,
        bx: PoseBox,
        noise: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), String> {
        let tight = self.estimator(AnySolver::GaussNewton(GaussNewton {
            termination: Termination {
                max_iterations: 100,
                step_position: Some(1e-12),
                step_orientation: Some(1e-12),
                gradient_position: None,
                gradient_orientation: None,
                residual_tolerance: false,
            },
            covariance: false,
        }))?;
        let mut ws = tight.workspace();
        let m = self.channels.len();
        let mut cache = vec![None; self.robot.cable_count()];
        let mut h = vec![0.0; m];
        let home = self.robot.home.to_vector();
        let mut samples = Vec::with_capacity(n);
        let mut attempts = 0usize;
        while samples.len() < n {
            attempts += 1;
            if attempts > 100 * n + 1000 {
                return Err(format!(
                    "bench: {}: fewer than 1 in 100 random poses around home have a defined geometry; check the robot file's home pose",
                    self.name
                ));
            }
            let truth =
                PoseVector::from_fn(|k, _| home[k] + rng.random_range(-1.0..=1.0) * bx.0[k]);
            if self.predict(&truth, &mut cache, &mut h).is_none() {
                continue;
            }
            let start = offset_start(&truth, rng);
            if self.predict(&start, &mut cache, &mut h.clone()).is_none() {
                continue;
            }
            let z: Vec<f64> = self
                .channels
                .iter()
                .zip(&h)
                .map(|(c, &v)| {
                    let g: f64 = StandardNormal.sample(rng);
                    let zi = v + noise * c.e * g;
                    if c.kind == ResidualKind::Angle {
                        wrap_angle(zi)
                    } else {
                        zi
                    }
                })
                .collect();
            for (k, c) in self.channels.iter().enumerate() {
                ws.set(k, z[k], 1.0 / (c.e * c.e), c.e);
            }
            let rep = tight.solve_in(&mut ws, &start);
            let small = rep.step_position <= 1e-9 && rep.step_orientation <= 1e-9;
            let near = (rep.pose - truth).fixed_rows::<3>(0).norm() < 0.1;
            if !(small && near && rep.pose.iter().all(|v| v.is_finite())) {
                continue;
            }
            samples.push(Sample {
                truth,
                start,
                z,
                optimum: rep.pose,
            });
        }
        self.samples = samples;
        Ok(())
    }
}

/// The truth moved `START_OFFSET.0` in a random direction and rotated by
/// `START_OFFSET.1` about a random axis.
pub fn offset_start(truth: &PoseVector, rng: &mut ChaCha8Rng) -> PoseVector {
    let d: [f64; 3] = UnitSphere.sample(rng);
    let a: [f64; 3] = UnitSphere.sample(rng);
    let r = rotation_rpy(truth[3], truth[4], truth[5])
        * Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::from(a)), START_OFFSET.1)
            .into_inner();
    let rpy = rpy_from_rotation(&r);
    let mut x = *truth;
    for k in 0..3 {
        x[k] += START_OFFSET.0 * d[k];
        // Keep the start on the truth's branch of each angle.
        x[3 + k] = truth[3 + k] + wrap_angle(rpy[k] - truth[3 + k]);
    }
    x
}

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
        let mut ctx = EvalContext::new(&self.problem.robot, &x, self.cache);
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

/// What one solve ended with.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    /// Final pose.
    pub pose: PoseVector,
    /// Steps (sheave) or Jacobian evaluations (peer).
    pub iterations: u32,
    /// Residual evaluations.
    pub evaluations: u32,
    /// The solver reported success.
    pub converged: bool,
    /// Why it stopped.
    pub status: &'static str,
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

/// One sheave solve of sample `i`.
#[inline]
pub fn sheave_solve(est: &Estimator, ws: &mut Workspace, s: &Sample) -> Outcome {
    let r = est.solve_in(ws, black_box(&s.start));
    Outcome {
        pose: r.pose,
        iterations: r.iterations,
        evaluations: r.evaluations,
        converged: r.status.converged(),
        status: r.status.name(),
    }
}

/// Figures of one solver over the samples.
#[derive(Clone, Debug, Default)]
pub struct Figures {
    /// Label.
    pub label: String,
    /// Median, 10th and 90th percentile per-solve time (ns).
    pub median_ns: f64,
    /// See `median_ns`.
    pub p10_ns: f64,
    /// See `median_ns`.
    pub p90_ns: f64,
    /// Mean steps (sheave) or Jacobian evaluations (peer).
    pub iter_mean: f64,
    /// Mean residual evaluations.
    pub evals_mean: f64,
    /// Fraction reported converged.
    pub converged: f64,
    /// Position error against the truth (m): mean, max.
    pub pos_err: (f64, f64),
    /// Orientation error against the truth (rad): mean, max.
    pub ori_err: (f64, f64),
    /// Position distance to the least-squares optimum (m): mean, max.
    pub opt_pos: (f64, f64),
    /// Orientation distance to the optimum (rad): mean, max.
    pub opt_ori: (f64, f64),
    /// How many solves stopped for each reason.
    pub statuses: std::collections::BTreeMap<&'static str, usize>,
}

fn mean_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut s, mut m, mut n) = (0.0, 0.0_f64, 0usize);
    for x in v {
        s += x;
        m = m.max(x);
        n += 1;
    }
    (s / n.max(1) as f64, m)
}

/// Accuracy and effort of `out` (one outcome per sample).
pub fn figures(label: &str, samples: &[Sample], out: &[Outcome]) -> Figures {
    let n = out.len().max(1) as f64;
    let pe =
        |a: &PoseVector, b: &PoseVector| Pose::from_vector(a).position_error(&Pose::from_vector(b));
    let oe = |a: &PoseVector, b: &PoseVector| {
        Pose::from_vector(a).orientation_error(&Pose::from_vector(b))
    };
    let it = || samples.iter().zip(out);
    Figures {
        label: label.to_string(),
        iter_mean: out.iter().map(|o| o.iterations as f64).sum::<f64>() / n,
        evals_mean: out.iter().map(|o| o.evaluations as f64).sum::<f64>() / n,
        converged: out.iter().filter(|o| o.converged).count() as f64 / n,
        pos_err: mean_max(it().map(|(s, o)| pe(&o.pose, &s.truth))),
        ori_err: mean_max(it().map(|(s, o)| oe(&o.pose, &s.truth))),
        opt_pos: mean_max(it().map(|(s, o)| pe(&o.pose, &s.optimum))),
        opt_ori: mean_max(it().map(|(s, o)| oe(&o.pose, &s.optimum))),
        statuses: out.iter().fold(Default::default(), |mut m, o| {
            *m.entry(o.status).or_insert(0) += 1;
            m
        }),
        ..Figures::default()
    }
}

/// A timed solver: `run(i)` solves sample `i` `BATCH` times and returns the wall time.
pub type Runner<'a> = Box<dyn FnMut(usize) -> u64 + 'a>;

/// Times every runner: one warm-up pass, then `rounds` passes over the samples; for each
/// sample every runner takes its turn (the order rotated per sample and round), so a
/// burst of background load falls on all runners alike. Returns per-solve times (ns) of
/// every batch, per runner.
pub fn time_all(runners: &mut [Runner<'_>], n: usize, rounds: usize) -> Vec<Vec<f64>> {
    for r in runners.iter_mut() {
        for i in 0..n {
            black_box(r(i));
        }
    }
    let k = runners.len();
    let mut times = vec![Vec::with_capacity(n * rounds); k];
    for round in 0..rounds {
        for i in 0..n {
            for q in 0..k {
                let idx = (q + i + round) % k;
                let ns = runners[idx](i);
                times[idx].push(ns as f64 / BATCH as f64);
            }
        }
    }
    times
}

/// Fills the time fields of `f` from per-solve times.
pub fn set_times(f: &mut Figures, t: &mut [f64]) {
    t.sort_by(f64::total_cmp);
    let q = |p: f64| {
        t.get(((t.len() as f64 - 1.0) * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    f.median_ns = q(0.5);
    f.p10_ns = q(0.1);
    f.p90_ns = q(0.9);
}

fn resolve(
    dir: &Option<PathBuf>,
    default: &str,
    file: &str,
    flag: &str,
) -> Result<PathBuf, String> {
    match dir {
        Some(d) => {
            let p = d.join(file);
            if p.is_file() {
                Ok(p)
            } else {
                Err(format!(
                    "bench: {} does not exist: {flag} {} must hold {file}; pass the checkout's {default}/ directory",
                    p.display(),
                    d.display()
                ))
            }
        }
        None => {
            let here = Path::new(default).join(file);
            if here.is_file() {
                return Ok(here);
            }
            let there = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../..")
                .join(default)
                .join(file);
            if there.is_file() {
                Ok(there.canonicalize().unwrap_or(there))
            } else {
                Err(format!(
                    "bench: {file} is neither in ./{default} nor in {}; run from the checkout or pass {flag} DIR",
                    there
                        .parent()
                        .map(|p| p.display().to_string())
                        .unwrap_or_default()
                ))
            }
        }
    }
}

fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn peer_config(tol: f64) -> PeerLm<f64> {
    PeerLm::new().with_tol(tol)
}

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> Result<(), String> {
    if args.effects {
        return crate::bench_effects::run(args);
    }
    if args.samples == 0 || args.rounds == 0 {
        return Err("bench: --samples and --rounds must be at least 1".into());
    }
    if !(args.noise.is_finite() && args.noise >= 0.0) {
        return Err(format!(
            "bench: --noise {} must be a finite number >= 0 (in units of each channel's expected error)",
            args.noise
        ));
    }
    let robots = |f| resolve(&args.robots, "robots", f, "--robots");
    let models = |f| resolve(&args.models, "models", f, "--models");
    let mut irma = load(
        "irma4u",
        &robots("irma4u.toml")?,
        &models("irma4u-constant.toml")?,
    )?;
    let mut ipa = load(
        "ipanema3",
        &robots("ipanema3.toml")?,
        &models("ipanema3-lengths.toml")?,
    )?;
    let deg = std::f64::consts::PI / 180.0;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    irma.draw(
        args.samples,
        PoseBox([0.25, 0.25, 0.05, 3.0 * deg, 3.0 * deg, 10.0 * deg]),
        args.noise,
        &mut rng,
    )?;
    ipa.draw(
        args.samples,
        PoseBox([0.5, 0.5, 0.5, 5.0 * deg, 5.0 * deg, 5.0 * deg]),
        args.noise,
        &mut rng,
    )?;
    let n = args.samples;

    let gn = irma.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let lm = irma.estimator(AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()))?;
    let ipa_gn = ipa.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let mut ws_gn = irma.workspaces(&gn);
    let mut ws_lm = irma.workspaces(&lm);
    let mut ws_ipa = ipa.workspaces(&ipa_gn);
    let m = irma.channels.len();
    let mut cache: Vec<Cache> = vec![None; irma.robot.cable_count()];

    if let Some(what) = &args.count {
        let (solves, evals) = match what.as_str() {
            "gn" => counted_solves(&gn, &mut ws_gn, &irma.samples, args.rounds),
            "lm" => counted_solves(&lm, &mut ws_lm, &irma.samples, args.rounds),
            "ipanema3" => counted_solves(&ipa_gn, &mut ws_ipa, &ipa.samples, args.rounds),
            "eval" => counted_evaluations(&irma, &mut cache, args.rounds),
            "none" => (0, 0),
            other => {
                return Err(format!(
                    "bench: --count {other}: give gn, lm, ipanema3, eval or none"
                ));
            }
        };
        println!(
            "counted workload `{what}`: {solves} solves, {evals} evaluations; divide callgrind's inclusive counts of counted_solves / counted_evaluations by these"
        );
        return Ok(());
    }

    // Untimed pass: accuracy and effort of sheave's solvers.
    let out_gn: Vec<Outcome> = (0..n)
        .map(|i| sheave_solve(&gn, &mut ws_gn[i], &irma.samples[i]))
        .collect();
    let out_lm: Vec<Outcome> = (0..n)
        .map(|i| sheave_solve(&lm, &mut ws_lm[i], &irma.samples[i]))
        .collect();
    let out_ipa: Vec<Outcome> = (0..n)
        .map(|i| sheave_solve(&ipa_gn, &mut ws_ipa[i], &ipa.samples[i]))
        .collect();
    let mut f_gn = figures("irma4u  sheave GN", &irma.samples, &out_gn);
    let mut f_lm = figures("irma4u  sheave LM", &irma.samples, &out_lm);
    let mut f_ipa = figures("ipanema3 sheave GN", &ipa.samples, &out_ipa);

    // Identical residuals: the peer's cost at every start against sheave's.
    let mut resid_rel = 0.0_f64;
    for (i, s) in irma.samples.iter().enumerate() {
        let p = PeerProblem::new(&irma, &s.z, &mut cache, Dyn(m), &s.start);
        let c0 = gn.solve_in(&mut ws_gn[i], &s.start).initial_cost;
        resid_rel = resid_rel.max((p.cost() - c0).abs() / c0.abs().max(f64::MIN_POSITIVE));
    }

    // The peer's tolerances: for each sheave solver, the loosest at which the peer is as
    // close to the optimum (so it never does more work than that accuracy needs).
    let peer_lm = calibrate(&irma, &f_lm, &mut cache);
    let peer_gn = calibrate(&irma, &f_gn, &mut cache);
    let static_sizes = m == 11;
    let sizes = if static_sizes { "U11 x U6" } else { "Dyn x U6" };
    let mut f_peer = figures(
        &format!("irma4u  peer LM ({sizes}) ~LM"),
        &irma.samples,
        &peer_lm.outcomes,
    );
    let mut f_peer_gn = figures(
        &format!("irma4u  peer LM ({sizes}) ~GN"),
        &irma.samples,
        &peer_gn.outcomes,
    );
    let mut f_peer_dyn = figures(
        "irma4u  peer LM (Dyn x U6) ~LM",
        &irma.samples,
        &peer_lm.outcomes,
    );
    let (cfg_lm, cfg_gn) = (peer_config(peer_lm.tol), peer_config(peer_gn.tol));
    // IPAnema 3 likewise: the peer matched to sheave GN on its 8 cable lengths.
    let mut cache_ipa: Vec<Cache> = vec![None; ipa.robot.cable_count()];
    let peer_ipa = calibrate(&ipa, &f_ipa, &mut cache_ipa);
    let m_ipa = ipa.channels.len();
    let sizes_ipa = if m_ipa == 8 { "U8 x U6" } else { "Dyn x U6" };
    let mut f_peer_ipa = figures(
        &format!("ipanema3 peer LM ({sizes_ipa}) ~GN"),
        &ipa.samples,
        &peer_ipa.outcomes,
    );
    let cfg_ipa = peer_config(peer_ipa.tol);

    // Timed passes.
    let mut cache_gn = cache.clone();
    let mut cache_dyn = cache.clone();
    let mut cache_eval = cache.clone();
    let mut cache_ipa_eval = cache_ipa.clone();
    let (irma_r, ipa_r) = (&irma, &ipa);
    let mut runners: Vec<Runner<'_>> = vec![
        sheave_runner(&gn, &mut ws_gn, &irma_r.samples),
        sheave_runner(&lm, &mut ws_lm, &irma_r.samples),
        sheave_runner(&ipa_gn, &mut ws_ipa, &ipa_r.samples),
        peer_runner(cfg_lm, irma_r, &mut cache, static_sizes),
        peer_runner(cfg_gn, irma_r, &mut cache_gn, static_sizes),
        peer_runner(cfg_lm, irma_r, &mut cache_dyn, false),
        eval_runner(irma_r, &mut cache_eval),
        peer_runner(cfg_ipa, ipa_r, &mut cache_ipa, true),
        eval_runner(ipa_r, &mut cache_ipa_eval),
    ];
    let load_before = load_average();
    let wall = Instant::now();
    let mut times = time_all(&mut runners, n, args.rounds);
    let wall_s = wall.elapsed().as_secs_f64();
    drop(runners);
    let load_after = load_average();
    let all = [
        &mut f_gn,
        &mut f_lm,
        &mut f_ipa,
        &mut f_peer,
        &mut f_peer_gn,
        &mut f_peer_dyn,
    ];
    for (f, t) in all.into_iter().zip(times.iter_mut()) {
        set_times(f, t);
    }
    let mut f_eval = Figures::default();
    set_times(&mut f_eval, &mut times[6]);
    let eval_ns = f_eval.median_ns;
    set_times(&mut f_peer_ipa, &mut times[7]);
    let mut f_eval_ipa = Figures::default();
    set_times(&mut f_eval_ipa, &mut times[8]);
    let eval_ipa_ns = f_eval_ipa.median_ns;
    let speedup_ipa = f_peer_ipa.median_ns / f_ipa.median_ns;

    let speedup = f_peer.median_ns / f_lm.median_ns;
    let speedup_gn = f_peer_gn.median_ns / f_gn.median_ns;
    let gn_met = f_gn.median_ns <= TARGET_GN_NS;
    let speed_met = speedup >= TARGET_SPEEDUP;
    let cpus = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);

    if args.json {
        let acc = |f: &Figures| {
            json!({
                "median_ns": f.median_ns, "p10_ns": f.p10_ns, "p90_ns": f.p90_ns,
                "iter_mean": f.iter_mean, "evals_mean": f.evals_mean, "converged": f.converged,
                "pos_err_mean": f.pos_err.0, "pos_err_max": f.pos_err.1,
                "ori_err_mean": f.ori_err.0, "ori_err_max": f.ori_err.1,
                "opt_pos_mean": f.opt_pos.0, "opt_pos_max": f.opt_pos.1,
                "opt_ori_mean": f.opt_ori.0, "opt_ori_max": f.opt_ori.1,
                "statuses": f.statuses,
            })
        };
        let cal = |c: &Calibration| {
            json!({
                "ftol": c.tol, "xtol": c.tol, "gtol": 0.0, "goal_met": c.met,
                "slack": PEER_SLACK, "goal_opt_pos_mean": c.goal.0, "goal_opt_ori_mean": c.goal.1, "ladder": c.ladder,
            })
        };
        let mut v = json!({
            "irma4u_gn_ns": f_gn.median_ns,
            "irma4u_lm_ns": f_lm.median_ns,
            "ipanema3_gn_ns": f_ipa.median_ns,
            "peer_lm_ns": f_peer.median_ns,
            "peer_lm_gn_matched_ns": f_peer_gn.median_ns,
            "peer_lm_dyn_ns": f_peer_dyn.median_ns,
            "irma4u_eval_ns": eval_ns,
            "ipanema3_eval_ns": eval_ipa_ns,
            "peer_ipanema3_gn_matched_ns": f_peer_ipa.median_ns,
            "speedup_ipanema3_gn_vs_peer": speedup_ipa,
            "irma4u_gn_overhead_ns_per_eval": f_gn.median_ns / f_gn.evals_mean - eval_ns,
            "irma4u_lm_overhead_ns_per_eval": f_lm.median_ns / f_lm.evals_mean - eval_ns,
            "ipanema3_gn_overhead_ns_per_eval": f_ipa.median_ns / f_ipa.evals_mean - eval_ipa_ns,
            "speedup_vs_peer": speedup,
            "speedup_gn_vs_peer": speedup_gn,
            "speedup_gn_vs_paper": PAPER_MS * 1e6 / f_gn.median_ns,
            "irma4u_gn_iter_mean": f_gn.iter_mean,
            "irma4u_lm_iter_mean": f_lm.iter_mean,
            "ipanema3_gn_iter_mean": f_ipa.iter_mean,
            "irma4u_gn_evals_mean": f_gn.evals_mean,
            "irma4u_lm_evals_mean": f_lm.evals_mean,
            "peer_lm_evals_mean": f_peer.evals_mean,
            "peer_lm_gn_matched_evals_mean": f_peer_gn.evals_mean,
            "irma4u_gn_pos_err_mean": f_gn.pos_err.0,
            "irma4u_lm_pos_err_mean": f_lm.pos_err.0,
            "ipanema3_gn_pos_err_mean": f_ipa.pos_err.0,
            "peer_lm_pos_err_mean": f_peer.pos_err.0,
            "irma4u_gn_opt_pos_mean": f_gn.opt_pos.0,
            "irma4u_lm_opt_pos_mean": f_lm.opt_pos.0,
            "peer_lm_opt_pos_mean": f_peer.opt_pos.0,
        });
        v["targets"] = json!({
            "irma4u_gn_ns_max": TARGET_GN_NS, "speedup_vs_peer_min": TARGET_SPEEDUP,
            "irma4u_eval_ns_max": TARGET_EVAL_NS, "overhead_ns_per_eval_max": TARGET_OVERHEAD_NS,
            "gn_met": gn_met, "speedup_met": speed_met,
        });
        v["solvers"] = json!({
            "irma4u_gn": acc(&f_gn), "irma4u_lm": acc(&f_lm), "ipanema3_gn": acc(&f_ipa),
            "peer_lm": acc(&f_peer), "peer_lm_gn_matched": acc(&f_peer_gn),
            "peer_lm_dyn": acc(&f_peer_dyn), "peer_ipanema3_gn_matched": acc(&f_peer_ipa),
        });
        v["peer"] = json!({
            "crate": "levenberg-marquardt 0.15", "sizes": sizes,
            "matched_to_lm": cal(&peer_lm), "matched_to_gn": cal(&peer_gn),
            "ipanema3_sizes": sizes_ipa, "ipanema3_matched_to_gn": cal(&peer_ipa),
        });
        v["residual_cost_max_rel_diff"] = json!(resid_rel);
        v["setup"] = json!({
            "samples": n, "rounds": args.rounds, "batch": BATCH, "noise": args.noise,
            "seed": args.seed, "start_offset_m": START_OFFSET.0,
            "start_offset_rad": START_OFFSET.1, "irma4u_channels": m,
            "ipanema3_channels": ipa.channels.len(), "timed_wall_s": wall_s,
            "load_avg_before": load_before, "load_avg_after": load_after, "cpus": cpus,
            "paper_ms": PAPER_MS,
        });
        let text = serde_json::to_string_pretty(&v).map_err(|e| format!("bench: JSON: {e}"))?;
        println!("{text}");
        return Ok(());
    }

    let load = |l: Option<f64>| l.map(|v| format!("{v:.2}")).unwrap_or_else(|| "?".into());
    println!(
        "sheave bench: {n} samples per robot, {} rounds x {BATCH} solves of each, noise {} x e_i (seed {})",
        args.rounds, args.noise, args.seed
    );
    println!(
        "starts 1 cm / 0.5 deg from the truth in a random direction; IRMA4U {m} channels ({}), IPAnema 3 {} ({})",
        irma.model_path.display(),
        ipa.channels.len(),
        ipa.model_path.display()
    );
    println!(
        "timed {wall_s:.1} s; load average {} before, {} after, {cpus} CPUs (timings are noisy under load)\n",
        load(load_before),
        load(load_after)
    );
    println!(
        "{:<32} {:>9} {:>8} {:>8} {:>5} {:>5} {:>6} {:>9} {:>9} {:>9}",
        "solver",
        "median ns",
        "p10 ns",
        "p90 ns",
        "iter",
        "evals",
        "conv",
        "pos err m",
        "ori err",
        "to opt m"
    );
    let rows = [
        &f_gn,
        &f_lm,
        &f_ipa,
        &f_peer,
        &f_peer_gn,
        &f_peer_dyn,
        &f_peer_ipa,
    ];
    for f in rows {
        println!(
            "{:<32} {:>9.0} {:>8.0} {:>8.0} {:>5.2} {:>5.2} {:>5.1}% {:>9.2e} {:>9.2e} {:>9.2e}",
            f.label,
            f.median_ns,
            f.p10_ns,
            f.p90_ns,
            f.iter_mean,
            f.evals_mean,
            100.0 * f.converged,
            f.pos_err.0,
            f.ori_err.0,
            f.opt_pos.0
        );
    }
    println!(
        "(pos/ori err: mean against the truth; to opt: mean distance to the least-squares optimum;\n \
         iter: steps for sheave, Jacobian evaluations for the peer; evals: residual evaluations;\n \
         ~LM / ~GN: the peer's tolerance matched to sheave LM's / GN's accuracy)"
    );
    for f in [&f_gn, &f_lm, &f_ipa, &f_peer, &f_peer_gn, &f_peer_ipa] {
        let st: Vec<String> = f.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
        println!("  {} stopped by: {}", f.label.trim(), st.join(", "));
    }
    println!();
    println!(
        "speedup vs peer (peer LM ~LM / sheave LM): {speedup:.2}x (target >= {TARGET_SPEEDUP}x: {})",
        if speed_met { "met" } else { "MISSED" }
    );
    let met = |ok: bool| if ok { "met" } else { "MISSED" };
    println!(
        "GN ratio (peer LM ~GN / sheave GN): {speedup_gn:.2}x (target >= {TARGET_SPEEDUP}x: {})",
        met(speedup_gn >= TARGET_SPEEDUP)
    );
    println!(
        "IPAnema 3 GN ratio (peer LM ~GN / sheave GN): {speedup_ipa:.2}x (target >= {TARGET_SPEEDUP}x: {}); one evaluation of its {m_ipa} residuals and rows: {eval_ipa_ns:.0} ns, per evaluation beyond it: sheave GN {:.0} ns, peer {:.0} ns",
        met(speedup_ipa >= TARGET_SPEEDUP),
        f_ipa.median_ns / f_ipa.evals_mean - eval_ipa_ns,
        f_peer_ipa.median_ns / f_peer_ipa.evals_mean - eval_ipa_ns
    );
    let (over_gn, over_lm) = (
        f_gn.median_ns / f_gn.evals_mean - eval_ns,
        f_lm.median_ns / f_lm.evals_mean - eval_ns,
    );
    println!(
        "one evaluation of the 11 residuals and Jacobian rows (shared by sheave and the peer): {eval_ns:.0} ns (target <= {TARGET_EVAL_NS:.0} ns: {});\n  \
         per evaluation beyond it: sheave GN {over_gn:.0} ns, sheave LM {over_lm:.0} ns (target <= {TARGET_OVERHEAD_NS:.0} ns: {}), peer {:.0} ns",
        met(eval_ns <= TARGET_EVAL_NS),
        met(over_gn.max(over_lm) <= TARGET_OVERHEAD_NS),
        f_peer.median_ns / f_peer.evals_mean - eval_ns
    );
    println!(
        "IRMA4U GN median {:.0} ns (target <= {TARGET_GN_NS:.0} ns on a quiet machine: {}); the paper's 3.6 ms per solve is {:.0}x that",
        f_gn.median_ns,
        if gn_met { "met" } else { "MISSED" },
        PAPER_MS * 1e6 / f_gn.median_ns
    );
    for (what, c) in [
        ("~LM", &peer_lm),
        ("~GN", &peer_gn),
        ("IPAnema 3 ~GN", &peer_ipa),
    ] {
        println!(
            "peer {what}: ftol = xtol = {:e}, gtol = 0: the loosest of 1e-1..1e-14 with mean distance to the optimum <= {PEER_SLACK} x ({:.1e} m, {:.1e} rad){}",
            c.tol,
            c.goal.0,
            c.goal.1,
            if c.met {
                ""
            } else {
                " -- NOT reached even at the tightest"
            }
        );
    }
    println!(
        "residuals: the peer's cost equals sheave's at every start to {resid_rel:.1e} (relative)"
    );
    Ok(())
}

/// `rounds` untimed passes of `est` over `samples` (the `--count` workload); returns
/// the solves and residual evaluations done. Not inlined, so callgrind can isolate it.
#[inline(never)]
pub fn counted_solves(
    est: &Estimator,
    ws: &mut [Workspace],
    samples: &[Sample],
    rounds: usize,
) -> (u64, u64) {
    let (mut solves, mut evals) = (0, 0);
    for _ in 0..rounds {
        for (ws, s) in ws.iter_mut().zip(samples) {
            let r = black_box(est.solve_in(ws, black_box(&s.start)));
            solves += 1;
            evals += r.evaluations as u64;
        }
    }
    (solves, evals)
}

/// `rounds` passes of one evaluation of every residual and Jacobian row of `p` at each
/// sample's start (the `--count eval` workload, the body of [`eval_runner`]).
#[inline(never)]
pub fn counted_evaluations(p: &Problem, cache: &mut [Cache], rounds: usize) -> (u64, u64) {
    let mut evals = 0;
    for _ in 0..rounds {
        for s in &p.samples {
            let mut ctx = EvalContext::new(&p.robot, black_box(&s.start), cache);
            let mut acc = 0.0;
            for c in &p.channels {
                if let Ok((h, row)) = c.builtin.predict(&mut ctx) {
                    acc += h + row[0] + row[5];
                }
            }
            black_box(acc);
            evals += 1;
        }
    }
    (0, evals)
}

/// A timed sheave solver over `samples`, one workspace per sample.
pub fn sheave_runner<'a>(
    est: &'a Estimator,
    ws: &'a mut [Workspace],
    samples: &'a [Sample],
) -> Runner<'a> {
    Box::new(move |i| {
        let (ws, s) = (&mut ws[i], &samples[i]);
        let t = Instant::now();
        for _ in 0..BATCH {
            black_box(est.solve_in(ws, black_box(&s.start)));
        }
        t.elapsed().as_nanos() as u64
    })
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

/// A timed evaluation of every residual and Jacobian row of `p` at each sample's start
/// (the work both sheave and the peer do once per evaluation).
pub fn eval_runner<'a>(p: &'a Problem, cache: &'a mut [Cache]) -> Runner<'a> {
    Box::new(move |i| {
        let s = &p.samples[i];
        let t = Instant::now();
        for _ in 0..BATCH {
            let mut ctx = EvalContext::new(&p.robot, black_box(&s.start), cache);
            let mut acc = 0.0;
            for c in &p.channels {
                if let Ok((h, row)) = c.builtin.predict(&mut ctx) {
                    acc += h + row[0] + row[5];
                }
            }
            black_box(acc);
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
