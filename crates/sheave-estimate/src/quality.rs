//! How good an estimate is: the plausibility of a converged pose, the covariance
//! diagnostics at a solution, and the summary of a run (docs/estimation.md,
//! "Implausible estimates", "Diagnostics").

use crate::estimator::SampleEstimate;
use serde::Serialize;

/// Why a solve that met a convergence criterion is still not a good estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Implausible {
    /// The pose lies outside the robot's frame: beyond the box of the frame anchors
    /// and the home position, grown by its largest side on every side (assumed, so
    /// that only readings that belong to no pose of the robot trip it).
    OutsideFrame,
    /// A cable-length reading is zero or negative: no cable has such a length, so the
    /// sample's readings belong to no pose (the solve may still find a least-squares
    /// pose that looks converged).
    ImpossibleReading,
}

impl Implausible {
    /// Name used in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Implausible::OutsideFrame => "outside_frame",
            Implausible::ImpossibleReading => "impossible_reading",
        }
    }
}

/// Default limits of a well-determined pose: 1 cm in position, 1 degree in
/// orientation (assumed: the accuracy a cable robot's user expects from an estimate).
pub const SIGMA_LIMITS: [f64; 2] = [0.01, 0.017453292519943295];

/// Covariance figures of one sample at its solution (docs/estimation.md,
/// "Diagnostics").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics {
    /// Standard deviations of `[x, y, z, roll, pitch, yaw]` (m, rad): the square
    /// roots of the diagonal of `(J^T W J)^-1` at the solution; `None` when `J^T W J`
    /// is singular there.
    pub sigma: Option<[f64; 6]>,
    /// Numerical rank of `J^T W J` at the solution.
    pub rank: usize,
    /// The standard deviation along the worst-determined direction, in units of the
    /// limits ([`SIGMA_LIMITS`] unless set otherwise): `1 / sqrt(lambda_min(S H S))`
    /// with `H = J^T W J` and `S = diag(limits)`; `+inf` when `H` is singular.
    pub weakness: f64,
    /// Index (0 to 5 for x, y, z, roll, pitch, yaw) of the coordinate that dominates
    /// the worst-determined direction.
    pub weakest: usize,
    /// `weakness > 1`: some direction's standard deviation exceeds its limit.
    pub poorly_determined: bool,
    /// `r^T W r`, the sum of the squared whitened residuals at the solution.
    pub chi2: f64,
}

/// Figures over a run, as `sheave estimate` prints them (SI units; times in us).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Samples estimated.
    pub samples: usize,
    /// Fraction of samples whose solve converged.
    pub converged: f64,
    /// Mean position error (m) over the samples with ground truth.
    pub pos_err_mean: Option<f64>,
    /// Max position error (m).
    pub pos_err_max: Option<f64>,
    /// Mean orientation error (rad).
    pub ori_err_mean: Option<f64>,
    /// Max orientation error (rad).
    pub ori_err_max: Option<f64>,
    /// Mean iterations.
    pub iter_mean: f64,
    /// Max iterations.
    pub iter_max: u32,
    /// Mean solve time (us).
    pub time_mean_us: f64,
    /// Max solve time (us).
    pub time_max_us: f64,
    /// Samples with a complete ground-truth pose (the error figures are over these).
    pub gt_samples: usize,
    /// Samples at which some cable's tension was missing, slack or negative: its
    /// tension-driven effect corrections were off, or the channels whose error model
    /// reads that tension had weight zero (docs/estimation.md, "Slack and missing
    /// tensions").
    pub slack_tension_samples: usize,
    /// Converged samples that are still not good estimates ([`Implausible`]); they
    /// count as failures in `converged` and `failures`.
    #[serde(skip_serializing_if = "is_zero")]
    pub implausible_samples: usize,
    /// With diagnostics: samples whose covariance says the pose is poorly determined
    /// ([`Diagnostics::poorly_determined`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poorly_determined_samples: Option<usize>,
    /// With diagnostics: how often each coordinate was the weakest among the poorly
    /// determined samples.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub weakest: std::collections::BTreeMap<String, usize>,
    /// Failed solves by status name.
    pub failures: std::collections::BTreeMap<String, usize>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl SampleEstimate {
    /// The solve converged to a plausible pose: a good estimate by the solver's and
    /// the plausibility checks' measure.
    pub fn good(&self) -> bool {
        self.report.status.converged() && self.implausible.is_none()
    }

    /// The status name written in files: the solver's stop reason, or the
    /// [`Implausible`] reason of a converged but implausible solve.
    pub fn status_name(&self) -> &'static str {
        match self.implausible {
            Some(i) if self.report.status.converged() => i.name(),
            _ => self.report.status.name(),
        }
    }
}

impl Summary {
    /// Summarises per-sample estimates.
    pub fn of(est: &[SampleEstimate]) -> Summary {
        let n = est.len();
        if n == 0 {
            return Summary::default();
        }
        let nf = n as f64;
        let mean_max = |f: &dyn Fn(&SampleEstimate) -> Option<f64>| {
            let v: Vec<f64> = est.iter().filter_map(f).collect();
            if v.is_empty() {
                (None, None)
            } else {
                (
                    Some(v.iter().sum::<f64>() / v.len() as f64),
                    Some(v.iter().cloned().fold(0.0, f64::max)),
                )
            }
        };
        let (pm, px) = mean_max(&|e| e.position_error);
        let (om, ox) = mean_max(&|e| e.orientation_error);
        let mut failures = std::collections::BTreeMap::new();
        for e in est.iter().filter(|e| !e.good()) {
            *failures.entry(e.status_name().to_string()).or_insert(0) += 1;
        }
        let diag = est.iter().any(|e| e.diagnostics.is_some());
        let mut weakest = std::collections::BTreeMap::new();
        let mut poor = 0;
        for d in est.iter().filter_map(|e| e.diagnostics) {
            if d.poorly_determined {
                poor += 1;
                *weakest
                    .entry(sheave_model::COORDINATE_NAMES[d.weakest].to_string())
                    .or_insert(0) += 1;
            }
        }
        Summary {
            samples: n,
            converged: est.iter().filter(|e| e.good()).count() as f64 / nf,
            pos_err_mean: pm,
            pos_err_max: px,
            ori_err_mean: om,
            ori_err_max: ox,
            iter_mean: est.iter().map(|e| e.report.iterations as f64).sum::<f64>() / nf,
            iter_max: est.iter().map(|e| e.report.iterations).max().unwrap_or(0),
            time_mean_us: est.iter().map(|e| e.time_ns as f64).sum::<f64>() / nf / 1e3,
            time_max_us: est.iter().map(|e| e.time_ns).max().unwrap_or(0) as f64 / 1e3,
            gt_samples: est.iter().filter(|e| e.position_error.is_some()).count(),
            slack_tension_samples: est
                .iter()
                .filter(|e| e.tension_fallback || e.slack_channels > 0)
                .count(),
            implausible_samples: est
                .iter()
                .filter(|e| e.implausible.is_some() && e.report.status.converged())
                .count(),
            poorly_determined_samples: diag.then_some(poor),
            weakest,
            failures,
        }
    }
}

/// Covariance figures from `H = J^T W J` at the solution and `chi2 = r^T W r`.
pub(crate) fn diagnostics_of(
    h: &nalgebra::Matrix6<f64>,
    chi2: f64,
    limits: [f64; 2],
) -> Diagnostics {
    let (cov, rank) = crate::solver::covariance(h);
    let sigma = cov.and_then(|c| {
        let s: [f64; 6] = std::array::from_fn(|k| c[(k, k)].max(0.0).sqrt());
        s.iter().all(|v| v.is_finite()).then_some(s)
    });
    // S H S with S = diag(limits): its eigenvalues are the inverse squared standard
    // deviations along its eigenvectors, measured in units of the limits.
    let scale = |k: usize| if k < 3 { limits[0] } else { limits[1] };
    let hs = nalgebra::Matrix6::from_fn(|a, b| h[(a, b)] * scale(a) * scale(b));
    let eig = hs.symmetric_eigen();
    let (imin, lmin) =
        eig.eigenvalues
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |m, (k, v)| if v < m.1 { (k, v) } else { m },
            );
    let v = eig.eigenvectors.column(imin);
    let weakest = (0..6).fold(0, |m, k| if v[k].abs() > v[m].abs() { k } else { m });
    let weakness = if rank == 6 && lmin > 0.0 && lmin.is_finite() {
        1.0 / lmin.sqrt()
    } else {
        f64::INFINITY
    };
    Diagnostics {
        sigma,
        rank,
        weakness,
        weakest,
        poorly_determined: weakness.is_nan() || weakness > 1.0,
        chi2,
    }
}
