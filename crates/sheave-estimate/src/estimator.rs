//! The pose estimator: one weighted least-squares solve per sample, warm-started from
//! the previous sample's estimate within a segment, segments in parallel.

use crate::EvalError;
use crate::channel::{Builtin, EvalContext, ResidualKind};
use crate::channel_set::ChannelSet;
use crate::effect_model::{EffectModel, NoTheta, Prepared, RowEffects};
use crate::solver::{AnySolver, GaussNewton, PoseProblem, Residual, SolveReport, Solver};
use nalgebra::Vector3;
use rayon::prelude::*;
use sheave_model::{CableState, Parts, Pose, PoseVector, Robot, Signal, wrap_angle};
use sheave_model::{Dataset, Error};
use std::time::Instant;

use crate::quality::diagnostics_of;
pub use crate::quality::{Diagnostics, Implausible, SIGMA_LIMITS, Summary};

/// Built-in or user channel, with its residual kind, resolved once per estimator.
#[derive(Clone, Copy, Debug)]
struct Compiled {
    builtin: Option<Builtin>,
    kind: ResidualKind,
}

/// The cable-state parts, per cable, that `read` says the channels need when all of
/// them are built in; every part when a user channel is among them (it may read any).
fn parts_of(
    compiled: &[Compiled],
    cables: usize,
    read: impl FnOnce(Vec<Builtin>) -> Vec<Parts>,
) -> Vec<Parts> {
    match compiled
        .iter()
        .map(|c| c.builtin)
        .collect::<Option<Vec<_>>>()
    {
        Some(b) => read(b),
        None => vec![Parts::ALL; cables],
    }
}

/// Column indices a channel reads.
#[derive(Clone, Copy, Debug)]
struct Columns {
    measurement: usize,
    aux: Option<usize>,
}

/// One sample's problem: measurements, weights and tolerances set before the solve,
/// and the robot's channels. Holds only borrowed buffers: solving allocates nothing.
pub struct SampleProblem<'a> {
    robot: &'a Robot,
    set: &'a ChannelSet,
    compiled: &'a [Compiled],
    /// Measurements `z_i`.
    pub z: &'a [f64],
    /// Weights `1/e_i^2`.
    pub w: &'a [f64],
    /// Tolerances `T_i`.
    pub tol: &'a [f64],
    cache: &'a mut [Option<(CableState, Vector3<f64>)>],
    /// The cable-state parts the channels read, per cable ([`EvalContext::with_parts`]).
    parts: &'a [Parts],
    /// The effect model and this sample's inputs to it, when effects are on.
    effects: Option<(&'a EffectModel, &'a RowEffects)>,
}

impl PoseProblem for SampleProblem<'_> {
    #[inline]
    fn evaluate<F: FnMut(Residual)>(
        &mut self,
        x: &PoseVector,
        mut sink: F,
    ) -> Result<(), EvalError> {
        let mut ctx = EvalContext::with_parts(self.robot, x, self.cache, self.parts);
        // Zipped, so the loop indexes nothing: no bounds checks per residual.
        let data = self.z.iter().zip(self.w).zip(self.tol);
        for (k, (c, ((z, w), tol))) in self.compiled.iter().zip(data).enumerate() {
            let (h, row) = match (c.builtin, self.effects) {
                (Some(b), None) => b.predict(&mut ctx)?,
                (Some(b), Some((m, fx))) => m.predict_builtin(b, &mut ctx, fx, &mut NoTheta)?,
                (None, _) => self.set.specs[k].channel.predict(&mut ctx)?,
            };
            let mut r = h - z;
            if c.kind == ResidualKind::Angle {
                r = wrap_angle(r);
            }
            sink(Residual {
                value: r,
                weight: *w,
                tolerance: *tol,
                row,
            });
        }
        Ok(())
    }
}

/// Reusable buffers for one thread's solves.
#[derive(Clone, Debug)]
pub struct Workspace {
    z: Vec<f64>,
    w: Vec<f64>,
    tol: Vec<f64>,
    cache: Vec<Option<(CableState, Vector3<f64>)>>,
    /// This sample's inputs to the effect model (unused without effects).
    pub effects: RowEffects,
}

/// Where the first sample of a segment starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialGuess {
    /// The commanded pose `cmd_*` where the columns have values, the robot's home pose
    /// for the coordinates that have none.
    CommandOrHome,
    /// A fixed pose.
    Pose(Pose),
}

/// The estimate of one sample.
#[derive(Clone, Copy, Debug)]
pub struct SampleEstimate {
    /// The solve's report (pose, status, iterations, costs).
    pub report: SolveReport,
    /// Wall time of the solve (ns).
    pub time_ns: u64,
    /// Position error against `gt_*` (m), when present.
    pub position_error: Option<f64>,
    /// Orientation error (rad): the angle of `R_gt^T R_est`, when `gt_*` is present.
    pub orientation_error: Option<f64>,
    /// With tension-driven effects on: some cable's tension was missing, slack or
    /// negative at this sample, so its corrections were off (`docs/effects.md`).
    pub tension_fallback: bool,
    /// Channels whose tension-dependent weight was set to zero at this sample because
    /// their tension cell was empty, zero or negative (a slack cable's length says
    /// little; docs/estimation.md, "Slack and missing tensions").
    pub slack_channels: u32,
    /// Why a converged solve is still not a good estimate, if it is not one
    /// (docs/estimation.md, "Implausible estimates").
    pub implausible: Option<Implausible>,
    /// The pose covariance and observability at the solution, when the estimator was
    /// asked for diagnostics ([`Estimator::with_diagnostics`]).
    pub diagnostics: Option<Diagnostics>,
}

/// Estimates platform poses from measurements.
///
/// ```
/// use sheave_estimate::{Estimator, ChannelSet, ChannelSpec, channel::*, error_model::*};
/// use sheave_model::{Pose, Robot};
/// let robot = Robot::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/robocrane.toml")).unwrap();
/// let specs = (1..=6).map(|c| ChannelSpec::new(CableLength { cable: c }, Constant { std: 1e-3 })).collect();
/// let set = ChannelSet::new(specs, &robot).unwrap();
/// let est = Estimator::new(robot.clone(), set);
/// let truth = Pose::new(0.1, -0.05, 1.4, 0.02, -0.01, 0.05);
/// let z = robot.cable_lengths(&truth).unwrap();
/// // Tolerances T_i far below the noise-free residuals, so criterion 4 does not stop early.
/// let report = est.solve_one(&z, &[1e6; 6], &[1e-9; 6], &robot.home().to_vector());
/// assert!(report.status.converged());
/// assert!((Pose::from_vector(&report.pose).position - truth.position).norm() < 1e-6);
/// ```
#[derive(Debug)]
pub struct Estimator<S: Solver = AnySolver> {
    robot: Robot,
    set: ChannelSet,
    compiled: Vec<Compiled>,
    /// The cable-state parts the solve's predictions read, per cable: the built-in
    /// channels' own, or with effects on the effect model's
    /// ([`EffectModel::parts_read`]); every part when a user channel is among them (it
    /// may read any).
    parts: Vec<Parts>,
    solver: S,
    effects: Option<EffectModel>,
    /// Start of each segment.
    pub initial: InitialGuess,
    /// Compute [`Diagnostics`] and whitened residuals after every solve.
    diagnostics: bool,
    /// The limits of a well-determined pose (m, rad), [`SIGMA_LIMITS`] by default.
    pub sigma_limits: [f64; 2],
    /// The box a plausible pose lies in ([`Implausible::OutsideFrame`],
    /// [`Robot::plausible_region`]): lower and upper corners (m).
    frame_box: [Vector3<f64>; 2],
}

impl Estimator<AnySolver> {
    /// An estimator with Gauss-Newton and the paper's termination criteria.
    pub fn new(robot: Robot, set: ChannelSet) -> Self {
        Estimator::with_solver(robot, set, AnySolver::GaussNewton(GaussNewton::default()))
    }
}

impl<S: Solver> Estimator<S> {
    /// An estimator with the given solver.
    pub fn with_solver(robot: Robot, set: ChannelSet, solver: S) -> Self {
        let compiled = set
            .specs
            .iter()
            .map(|s| Compiled {
                builtin: s.channel.builtin(&robot),
                kind: s.channel.residual_kind(),
            })
            .collect::<Vec<Compiled>>();
        let parts = parts_of(&compiled, robot.cable_count(), |b| {
            crate::channel::parts_read(b, robot.cable_count())
        });
        let frame_box = robot.plausible_region();
        Estimator {
            robot,
            set,
            compiled,
            parts,
            solver,
            effects: None,
            initial: InitialGuess::CommandOrHome,
            diagnostics: false,
            sigma_limits: SIGMA_LIMITS,
            frame_box,
        }
    }

    /// The same estimator computing, after every solve of [`Estimator::estimate`],
    /// the pose covariance at the solution and the whitened residuals
    /// ([`Diagnostics`], [`Estimator::estimate_with_residuals`]); one more evaluation per sample, the
    /// solve itself is unchanged.
    pub fn with_diagnostics(mut self, on: bool) -> Self {
        self.diagnostics = on;
        self
    }

    /// Whether a converged pose is plausible for this robot.
    pub fn plausibility(&self, x: &PoseVector) -> Option<Implausible> {
        let [lo, hi] = &self.frame_box;
        let inside = (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]);
        (!inside).then_some(Implausible::OutsideFrame)
    }

    /// The covariance figures and whitened residuals (`r_i sqrt(w_i)`, into
    /// `whitened`, one per channel) at pose `x` with the measurements in `ws`. Not
    /// allocation-free (an eigen-decomposition); meant for after a solve.
    pub fn diagnose_in(
        &self,
        ws: &mut Workspace,
        x: &PoseVector,
        whitened: &mut [f64],
    ) -> Result<Diagnostics, EvalError> {
        let mut p = self.problem(ws);
        let mut h = nalgebra::Matrix6::<f64>::zeros();
        let mut chi2 = 0.0;
        let mut k = 0;
        p.evaluate(x, |r: Residual| {
            let j = nalgebra::Vector6::from_row_slice(&r.row);
            h += r.weight * j * j.transpose();
            let wr = r.value * r.weight.sqrt();
            chi2 += wr * wr;
            if let Some(slot) = whitened.get_mut(k) {
                *slot = wr;
            }
            k += 1;
        })?;
        Ok(diagnostics_of(&h, chi2, self.sigma_limits))
    }

    /// The same estimator with the effect model `model` added to its predictions
    /// (`docs/effects.md`): built-in channels predict with the effects, a user's
    /// channel sees the perturbed geometry through its [`crate::EvalContext`].
    /// `model` must be built for the estimator's robot.
    pub fn with_effects(mut self, model: EffectModel) -> Self {
        self.parts = parts_of(&self.compiled, self.robot.cable_count(), |b| {
            model.parts_read(b)
        });
        self.effects = Some(model);
        self
    }

    /// The effect model, when effects are on.
    pub fn effects(&self) -> Option<&EffectModel> {
        self.effects.as_ref()
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The fused channels.
    pub fn channels(&self) -> &ChannelSet {
        &self.set
    }

    /// The solver.
    pub fn solver(&self) -> &S {
        &self.solver
    }

    /// Buffers for [`Estimator::solve_in`]; allocate once, reuse for every solve.
    pub fn workspace(&self) -> Workspace {
        let m = self.set.specs.len();
        Workspace {
            z: vec![0.0; m],
            w: vec![0.0; m],
            tol: vec![0.0; m],
            cache: vec![None; self.robot.cable_count()],
            effects: RowEffects::new(self.robot.cable_count()),
        }
    }

    /// Solves one sample given its measurements, weights and tolerances, in
    /// residual order (allocates the workspace; see [`Estimator::solve_in`]).
    pub fn solve_one(&self, z: &[f64], w: &[f64], tol: &[f64], x0: &PoseVector) -> SolveReport {
        let mut ws = self.workspace();
        ws.z.copy_from_slice(z);
        ws.w.copy_from_slice(w);
        ws.tol.copy_from_slice(tol);
        self.solve_in(&mut ws, x0)
    }

    /// The least-squares problem of the sample in `ws`: the effect model's perturbed
    /// robot and this sample's effect inputs when effects are on, else the robot.
    /// Borrows only; the one place a solve and its diagnostics build the problem.
    #[inline]
    fn problem<'a>(&'a self, ws: &'a mut Workspace) -> SampleProblem<'a> {
        let (robot, effects) = match &self.effects {
            Some(m) => (m.robot(), Some((m, &ws.effects))),
            None => (&self.robot, None),
        };
        SampleProblem {
            robot,
            set: &self.set,
            compiled: &self.compiled,
            z: &ws.z,
            w: &ws.w,
            tol: &ws.tol,
            cache: &mut ws.cache,
            parts: &self.parts,
            effects,
        }
    }

    /// Solves with the measurements already in the workspace (set them with
    /// [`Workspace::set`]). Allocation-free.
    #[inline]
    pub fn solve_in(&self, ws: &mut Workspace, x0: &PoseVector) -> SolveReport {
        let mut p = self.problem(ws);
        self.solver.solve(&mut p, x0)
    }

    fn columns(&self, data: &Dataset) -> Result<Vec<Columns>, Error> {
        self.set
            .specs
            .iter()
            .map(|s| {
                let mcol = s.channel.measurement_column();
                let label = format!("channel `{}`", s.channel.label());
                let measurement = data
                    .column(&mcol)
                    .ok_or_else(|| data.missing_column(&mcol, &label))?;
                let aux = if s.error.needs_aux() {
                    let a = s.channel.aux_column().unwrap_or_default();
                    Some(data.column(&a).ok_or_else(|| {
                        data.missing_column(&a, &format!("the error model of {label}"))
                    })?)
                } else {
                    None
                };
                Ok(Columns { measurement, aux })
            })
            .collect()
    }

    /// Fills the workspace from dataset row `row`: measurement, weight, tolerance.
    fn load_row(
        &self,
        data: &Dataset,
        row: usize,
        cols: &[Columns],
        ws: &mut Workspace,
        prepared: Option<&Prepared>,
    ) -> Result<(u32, bool), Error> {
        let mut slack = 0;
        let mut impossible = false;
        let value = |col: usize| match prepared {
            Some(p) => p.value(data, row, col),
            None => data.value(row, col),
        };
        if let Some(p) = prepared {
            p.fill(row, &mut ws.effects);
        }
        for (k, ((c, s), comp)) in cols
            .iter()
            .zip(&self.set.specs)
            .zip(&self.compiled)
            .enumerate()
        {
            let z = value(c.measurement);
            impossible |= matches!(comp.builtin, Some(Builtin::CableLength(_))) && z <= 0.0;
            if z.is_nan() {
                return Err(data.error_at(
                    row,
                    Some(c.measurement),
                    format!(
                        "the cell is empty, but channel `{}` needs it",
                        s.channel.label()
                    ),
                    "fill the cell, or drop the channel from the error-model file",
                ));
            }
            // An empty, zero or negative tension (a slack cable, or a load cell below
            // its offset) gives the channels that read it weight zero: the sample is
            // estimated from the others (docs/estimation.md, "Slack and missing
            // tensions").
            let (w, t) = match c.aux.map(value) {
                Some(tau) if tau.is_nan() || tau <= 0.0 => {
                    slack += 1;
                    (0.0, f64::INFINITY)
                }
                aux => s.error.weight_and_tolerance(aux).map_err(|e| {
                    data.error_at(
                        row,
                        c.aux.or(Some(c.measurement)),
                        format!("channel `{}`: {e}", s.channel.label()),
                        "correct the error model so that it gives a positive, finite error over the logged tensions (docs/error-models.md)",
                    )
                })?,
            };
            ws.z[k] = z;
            ws.w[k] = w;
            ws.tol[k] = t;
        }
        Ok((slack, impossible))
    }

    fn initial_pose(&self, data: &Dataset, row: usize) -> PoseVector {
        match self.initial {
            InitialGuess::Pose(p) => p.to_vector(),
            InitialGuess::CommandOrHome => {
                let mut x = self.robot.home().to_vector();
                for k in 0..6 {
                    if let Some(c) = data.signal(Signal::Command(k)) {
                        let v = data.value(row, c);
                        if v.is_finite() {
                            x[k] = v;
                        }
                    }
                }
                x
            }
        }
    }

    /// Estimates every sample of a dataset.
    pub fn estimate(&self, data: &Dataset) -> Result<Vec<SampleEstimate>, Error> {
        self.estimate_with_progress(data, &|_| {})
    }

    /// As [`Estimator::estimate`], calling `progress(k)` after every `k` samples done.
    pub fn estimate_with_progress(
        &self,
        data: &Dataset,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<SampleEstimate>, Error> {
        Ok(self.run(data, progress, false)?.0)
    }

    /// As [`Estimator::estimate_with_progress`], also returning the whitened
    /// residuals `r_i sqrt(w_i)` at each solution, row-major (sample by sample, one
    /// per channel in residual order); empty unless diagnostics are on
    /// ([`Estimator::with_diagnostics`]). A sample whose solve failed before a first
    /// evaluation has no residuals: its entries are NaN.
    pub fn estimate_with_residuals(
        &self,
        data: &Dataset,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<SampleEstimate>, Vec<f64>), Error> {
        self.run(data, progress, self.diagnostics)
    }

    fn run(
        &self,
        data: &Dataset,
        progress: &(dyn Fn(u64) + Sync),
        keep_residuals: bool,
    ) -> Result<(Vec<SampleEstimate>, Vec<f64>), Error> {
        let cols = self.columns(data)?;
        data.check_columns(&self.robot, &|c| self.set.reads_column(c))?;
        let prepared = self.effects.as_ref().map(|m| m.prepare(data)).transpose()?;
        let prepared = prepared.as_ref();
        let uses_tensions = self.effects.as_ref().is_some_and(|m| m.uses_tensions());
        let gt = data.pose_columns(Signal::Truth);
        let segments = data.segments();
        let m = self.set.specs.len();
        type Part = Result<(Vec<SampleEstimate>, Vec<f64>), Error>;
        let parts: Vec<Part> = segments
            .par_iter()
            .map(|seg| {
                let mut ws = self.workspace();
                let mut out = Vec::with_capacity(seg.len());
                let mut residuals = Vec::new();
                let mut whitened = vec![f64::NAN; m];
                let mut x = self.initial_pose(data, seg.start);
                for row in seg.clone() {
                    let (slack_channels, impossible) =
                        self.load_row(data, row, &cols, &mut ws, prepared)?;
                    let t0 = Instant::now();
                    let report = self.solve_in(&mut ws, &x);
                    let time_ns = t0.elapsed().as_nanos() as u64;
                    let implausible = if !report.status.converged() {
                        None
                    } else if impossible {
                        Some(Implausible::ImpossibleReading)
                    } else {
                        self.plausibility(&report.pose)
                    };
                    // Warm start from the last good estimate; a failed or implausible
                    // solve does not poison the next sample.
                    if report.status.converged() && implausible.is_none() {
                        x = report.pose;
                    }
                    let diagnostics = if self.diagnostics {
                        whitened.iter_mut().for_each(|v| *v = f64::NAN);
                        let d = self.diagnose_in(&mut ws, &report.pose, &mut whitened).ok();
                        if keep_residuals {
                            residuals.extend_from_slice(&whitened);
                        }
                        d
                    } else {
                        None
                    };
                    let (pe, oe) = match gt {
                        Some(g) => {
                            let gv = PoseVector::from_fn(|k, _| match prepared {
                                Some(p) => p.value(data, row, g[k]),
                                None => data.value(row, g[k]),
                            });
                            if gv.iter().all(|v| v.is_finite()) {
                                let (a, b) =
                                    (Pose::from_vector(&report.pose), Pose::from_vector(&gv));
                                (Some(a.position_error(&b)), Some(a.orientation_error(&b)))
                            } else {
                                (None, None)
                            }
                        }
                        None => (None, None),
                    };
                    out.push(SampleEstimate {
                        report,
                        time_ns,
                        position_error: pe,
                        orientation_error: oe,
                        tension_fallback: uses_tensions
                            && ws.effects.cables.iter().any(|c| !c.usable),
                        slack_channels,
                        implausible,
                        diagnostics,
                    });
                    if out.len() % 256 == 0 {
                        progress(256);
                    }
                }
                progress((out.len() % 256) as u64);
                Ok((out, residuals))
            })
            .collect();
        let mut all = Vec::with_capacity(data.len());
        let mut res = Vec::new();
        for p in parts {
            let (e, r) = p?;
            all.extend(e);
            res.extend(r);
        }
        Ok((all, res))
    }
}

impl Workspace {
    /// Sets measurement, weight and tolerance of residual `k`.
    pub fn set(&mut self, k: usize, z: f64, w: f64, tol: f64) {
        self.z[k] = z;
        self.w[k] = w;
        self.tol[k] = tol;
    }

    /// Number of residuals.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// `true` with no residuals.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }
}
