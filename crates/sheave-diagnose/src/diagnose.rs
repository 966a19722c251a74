//! The diagnosis: floors, gap map, candidate screening on held-out data, joint
//! refit, ambiguity sets, shrink and verdict (`docs/diagnosis.md`).

use crate::candidates::{Candidate, candidates};
use crate::gapmap::{self, channel_gaps, excess};
use crate::residuals::{LoggedChannel, Normal, Source, floors, logged_channels, normal, residuals};
use crate::result::*;
use nalgebra::{DMatrix, DVector};
use sheave_effects::Scenario;
use sheave_estimate::channel::{
    AhrsPitch, AhrsRoll, AhrsYaw, Builtin, CableLength, LaserLength, SwivelAngle,
};
use sheave_estimate::effect_model::{Block, EffectParams, Layout};
use sheave_estimate::error_model::Constant;
use sheave_estimate::{
    AnySolver, ChannelSet, ChannelSpec, Dataset, EffectModel, Estimator, GaussNewton,
    SampleEstimate, Summary, Termination,
};
use sheave_model::Robot;
use std::collections::BTreeMap;
use std::time::Instant;

/// Options of a diagnosis.
#[derive(Clone, Debug)]
pub struct Options {
    /// Effect types to try (`None`: all of the library).
    pub library: Option<Vec<String>>,
    /// At most this many effects.
    pub max_effects: usize,
    /// Below this whitened excess `sqrt(mean((r/floor)^2) - 1)` the log matches the
    /// model (verdict `none`). Assumed: 0.3 (an RMS 4.4 % above the floor).
    pub none_threshold: f64,
    /// A candidate is accepted when it removes at least this fraction of the
    /// held-out excess energy that remains before it (assumed 5 %) ...
    pub min_gain: f64,
    /// ... and at least this many whitened units per fitted scalar (a chi-square
    /// margin; assumed 25, five standard deviations of one degree of freedom).
    pub min_gain_per_parameter: f64,
    /// Two candidates are indistinguishable here when their fitted residual patterns
    /// differ by less than this fraction of the better one's (assumed 0.3) and their
    /// held-out gains are within it too.
    pub ambiguity: f64,
    /// Nonlinear refit iterations per accepted effect.
    pub refit_iterations: usize,
    /// Error-model file for the pose-error comparison (default: constant models at
    /// the floors).
    pub errors: Option<String>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            library: None,
            max_effects: 3,
            none_threshold: 0.3,
            min_gain: 0.05,
            min_gain_per_parameter: 25.0,
            ambiguity: 0.3,
            refit_iterations: 4,
            errors: None,
        }
    }
}

/// The answer and the fitted effect model.
pub struct Outcome {
    /// The diagnosis.
    pub diagnosis: Diagnosis,
    /// The nominal model with the found effects.
    pub model: EffectModel,
    /// The found effects as an effects file (`[[effect]]` tables that `simulate
    /// --scenario` and `estimate --effects` load).
    pub scenario: Scenario,
}

/// One step of the linear screening.
struct Fit {
    delta: DVector<f64>,
    gain_h: f64,
    /// The parameter change in theta (sparse over `cols` positions).
    dtheta: DVector<f64>,
}

fn directions(cands: &[&Candidate], pos: &[usize]) -> DMatrix<f64> {
    let q: usize = cands.iter().map(|c| c.directions.len()).sum();
    let p = pos.iter().filter(|&&x| x != usize::MAX).count();
    let mut d = DMatrix::zeros(p, q);
    let mut j = 0;
    for c in cands {
        for dir in &c.directions {
            for &(i, w) in dir {
                d[(pos[i], j)] += w;
            }
            j += 1;
        }
    }
    d
}

fn solve_fit(d: &DMatrix<f64>, tr: &Normal, h: &Normal) -> Option<Fit> {
    let a = d.transpose() * &tr.g * d;
    let rhs = -(d.transpose() * &tr.b);
    let delta = a.clone().cholesky().map(|c| c.solve(&rhs)).or_else(|| {
        let scale = a.diagonal().max().max(1e-300);
        (a + DMatrix::identity(d.ncols(), d.ncols()) * (1e-9 * scale))
            .cholesky()
            .map(|c| c.solve(&rhs))
    })?;
    let dtheta = d * &delta;
    let gain_h = -(2.0 * dtheta.dot(&h.b) + (dtheta.transpose() * &h.g * &dtheta)[(0, 0)]);
    Some(Fit {
        delta,
        gain_h,
        dtheta,
    })
}

fn plausible(c: &Candidate, delta: &[f64], base: &[f64]) -> bool {
    delta
        .iter()
        .zip(base)
        .all(|(d, b)| (d + b).abs() <= c.bound && (d + b).is_finite())
        && !(c.block == Block::Compliance && delta.iter().zip(base).any(|(d, b)| d + b < 0.0))
        && !(c.block == Block::CreepCompliance && delta.iter().zip(base).any(|(d, b)| d + b < 0.0))
}

/// The current scalar values of a candidate's directions (their mean entry).
fn scalars(c: &Candidate, theta: &[f64]) -> Vec<f64> {
    c.directions
        .iter()
        .map(|d| {
            d.iter().map(|(i, w)| theta[*i] * w).sum::<f64>()
                / d.iter().map(|(_, w)| w * w).sum::<f64>()
        })
        .collect()
}

/// Splits rows for held-out validation: every third segment when there are at least
/// three, else every third of ten time blocks (`docs/diagnosis.md`, "Held-out data").
fn split(data: &Dataset, rows: &[usize]) -> (Vec<usize>, Vec<usize>, String) {
    let segs = data.segments();
    let mut seg_of = vec![0usize; data.len()];
    for (k, s) in segs.iter().enumerate() {
        for r in s.clone() {
            seg_of[r] = k;
        }
    }
    if segs.len() >= 3 {
        let (h, t): (Vec<usize>, Vec<usize>) = rows.iter().partition(|&&r| seg_of[r] % 3 == 2);
        return (
            t,
            h,
            format!(
                "every third segment of the log ({} of {})",
                segs.len() / 3,
                segs.len()
            ),
        );
    }
    let n = rows.len();
    let mut t = Vec::new();
    let mut h = Vec::new();
    for (i, &r) in rows.iter().enumerate() {
        if (i * 10 / n.max(1)) % 3 == 2 {
            h.push(r);
        } else {
            t.push(r);
        }
    }
    (
        t,
        h,
        "every third of ten time blocks (the log has fewer than three segments)".into(),
    )
}

fn specs(channels: &[LoggedChannel], floors: &[f64]) -> Vec<ChannelSpec> {
    channels
        .iter()
        .zip(floors)
        .map(|(c, &f)| {
            let e = Constant { std: f.max(1e-9) };
            match c.builtin {
                Builtin::CableLength(i) => ChannelSpec::new(CableLength { cable: i }, e),
                Builtin::SwivelAngle(i) => ChannelSpec::new(SwivelAngle { cable: i }, e),
                Builtin::Laser(i, _) => ChannelSpec::new(
                    LaserLength {
                        cable: i,
                        offset: None,
                    },
                    e,
                ),
                Builtin::Ahrs(0) => ChannelSpec::new(AhrsRoll {}, e),
                Builtin::Ahrs(1) => ChannelSpec::new(AhrsPitch {}, e),
                Builtin::Ahrs(_) => ChannelSpec::new(AhrsYaw {}, e),
            }
        })
        .collect()
}

/// Constant error models at the diagnosis's floors, one per channel of `floors`
/// (what the noise-like effects come out as; `sheave fit-errors` fits
/// tension-dependent envelopes to the same log).
pub fn floor_models(robot: &Robot, floors: &BTreeMap<String, f64>) -> Result<ChannelSet, String> {
    let (channels, _) = {
        let mut v = Vec::new();
        for c in &robot.cables {
            let i = c.index;
            for (name, b) in [
                (format!("l_{i}"), Builtin::CableLength(i)),
                (format!("sigma_{i}"), Builtin::SwivelAngle(i)),
                (format!("laser_{i}"), Builtin::Laser(i, 0.0)),
            ] {
                if floors.contains_key(&name) {
                    v.push((name, b));
                }
            }
        }
        for (k, n) in ["roll", "pitch", "yaw"].iter().enumerate() {
            if floors.contains_key(*n) {
                v.push((n.to_string(), Builtin::Ahrs(k)));
            }
        }
        (v, ())
    };
    let logged: Vec<LoggedChannel> = channels
        .iter()
        .map(|(name, b)| LoggedChannel {
            name: name.clone(),
            builtin: *b,
            cable: None,
            angle: false,
            group: 0,
        })
        .collect();
    let fl: Vec<f64> = channels.iter().map(|(n, _)| floors[n]).collect();
    ChannelSet::new(specs(&logged, &fl), robot)
}

/// Estimates `data` to the least-squares optimum (`Termination::to_optimum`) with the
/// error models of `errors` (else `set_specs`), with the effect model `model` if any.
fn estimates(
    robot: &Robot,
    set_specs: Vec<ChannelSpec>,
    errors: Option<&str>,
    model: Option<&EffectModel>,
    data: &Dataset,
) -> Option<Vec<SampleEstimate>> {
    let set = match errors {
        Some(p) => ChannelSet::load(p, robot).ok()?,
        None => ChannelSet::new(set_specs, robot).ok()?,
    };
    let solver = AnySolver::GaussNewton(GaussNewton {
        termination: Termination::to_optimum(),
        ..GaussNewton::default()
    });
    let mut est = Estimator::with_solver(robot.clone(), set, solver);
    if let Some(m) = model {
        est = est.with_effects(m.clone());
    }
    est.estimate(data).ok()
}

/// Per-row position errors of plain estimation of `data` (m; NaN where a solve failed).
fn pose_errors(
    robot: &Robot,
    set_specs: Vec<ChannelSpec>,
    errors: Option<&str>,
    data: &Dataset,
) -> Option<Vec<f64>> {
    let r = estimates(robot, set_specs, errors, None, data)?;
    Some(
        r.iter()
            .map(|e| e.position_error.unwrap_or(f64::NAN))
            .collect(),
    )
}

/// Mean position and orientation errors of estimating `data` (with `model` if any).
fn pose_error(
    robot: &Robot,
    set_specs: Vec<ChannelSpec>,
    errors: Option<&str>,
    model: Option<&EffectModel>,
    data: &Dataset,
) -> Option<(f64, f64)> {
    let s = Summary::of(&estimates(robot, set_specs, errors, model, data)?);
    Some((s.pos_err_mean?, s.ori_err_mean?))
}

/// The effects file's parameters of candidate `c` at `theta` and their standard
/// deviations `std` (same layout), as JSON maps with the file's keys.
fn effect_json(
    c: &Candidate,
    n: usize,
    theta: &[f64],
    std: &[f64],
    fixed: &sheave_estimate::effect_model::FixedSettings,
) -> (
    BTreeMap<String, serde_json::Value>,
    BTreeMap<String, serde_json::Value>,
) {
    let lay = Layout::new(n);
    let idx = c.indices();
    let only = |v: &[f64]| {
        let mut t = EffectParams::zero(n).to_vec();
        for &i in &idx {
            t[i] = v[i];
        }
        let mut p = EffectParams::zero(n);
        p.set_vec(&t);
        p
    };
    let to_map = |p: &EffectParams| -> BTreeMap<String, serde_json::Value> {
        let fx = sheave_estimate::effect_model::FixedSettings {
            creep_steady: fixed.creep_steady,
            ..Default::default()
        };
        let effects = p.to_effects(&fx);
        let e = effects
            .into_iter()
            .find(|e| e.typetag_name() == c.effect.kind);
        let mut m = BTreeMap::new();
        if let Some(e) = e
            && let Ok(serde_json::Value::Object(o)) = serde_json::to_value(&e)
        {
            for (k, v) in o {
                if k != "type" {
                    m.insert(k, v);
                }
            }
        }
        m
    };
    let params = to_map(&only(theta));
    let mut unc = BTreeMap::new();
    if c.block == Block::Compliance {
        let cc = theta[idx[0]];
        let s = std[idx[0]];
        unc.insert(
            "stiffness".into(),
            serde_json::json!(vec![if cc > 0.0 { s / (cc * cc) } else { f64::MAX }; n]),
        );
    } else {
        let mut t = vec![0.0; lay.len()];
        for &i in &idx {
            t[i] = std[i].max(1e-300);
        }
        let mut u = to_map(&only(&t));
        u.remove("in_drive");
        u.remove("start");
        u.remove("random_walk");
        u.remove("channel");
        if c.block == Block::CreepCompliance {
            u.remove("retardation_time");
        }
        unc = u;
    }
    (params, unc)
}

/// Runs the diagnosis of `train` (and `holdout`, else a split of `train`).
pub fn diagnose(
    robot: &Robot,
    train: Dataset,
    holdout: Option<Dataset>,
    opts: &Options,
    progress: &dyn Fn(&str),
) -> Result<Outcome, String> {
    let t_all = Instant::now();
    let mut timings = BTreeMap::new();
    let (channels, missing) = logged_channels(robot, &train);
    if channels.is_empty() {
        return Err(format!(
            "{}: the log has none of the robot's sensor columns (l_i, sigma_i, laser_i, roll, pitch, yaw); fix: check that the log belongs to robot `{}`",
            train.source(),
            robot.name
        ));
    }
    if let Some(h) = &holdout {
        let a: Vec<&String> = train.columns().iter().collect();
        let b: Vec<&String> = h.columns().iter().collect();
        if a != b {
            let only_a: Vec<&str> = a
                .iter()
                .filter(|c| !b.contains(c))
                .map(|c| c.as_str())
                .collect();
            let only_b: Vec<&str> = b
                .iter()
                .filter(|c| !a.contains(c))
                .map(|c| c.as_str())
                .collect();
            return Err(format!(
                "{}: the held-out file's columns differ from the training file's (only in training: [{}]; only held out: [{}]; or another order); fix: give both files the same columns",
                h.source(),
                only_a.join(", "),
                only_b.join(", ")
            ));
        }
    }
    let tensions = robot
        .cables
        .iter()
        .all(|c| train.column(&format!("tau_{}", c.index)).is_some());
    let (train_src, hold_src, how) = match holdout {
        Some(h) => (
            Source::new(train, &channels)?,
            Source::new(h, &channels)?,
            "the --holdout file".to_string(),
        ),
        None => {
            let all = Source::new(train, &channels)?;
            let (t, h, how) = split(&all.data, &all.rows);
            if t.is_empty() || h.is_empty() {
                return Err(format!(
                    "{}: too few rows with ground truth to hold some out ({}); fix: log more samples or give --holdout",
                    all.data.source(),
                    all.rows.len()
                ));
            }
            let mut hs = all.clone();
            hs.rows = h;
            let mut ts = all;
            ts.rows = t;
            (ts, hs, how)
        }
    };
    let n = robot.cable_count();
    let nominal = EffectModel::nominal(robot).map_err(|e| e.to_string())?;
    progress("residuals and floors");
    let t0 = Instant::now();
    let r_train = residuals(&nominal, &train_src, &channels)?;
    let prior: Vec<Option<f64>> = channels
        .iter()
        .map(|c| match c.builtin {
            Builtin::SwivelAngle(i) => robot
                .cable(i)
                .and_then(|k| k.sensors.swivel_encoder.as_ref())
                .map(|s| s.resolution),
            Builtin::Laser(i, _) => robot
                .cable(i)
                .and_then(|k| k.sensors.laser.as_ref())
                .map(|l| l.repeatability),
            Builtin::Ahrs(a) => robot.ahrs.as_ref().map(|h| h.accuracy[a]),
            Builtin::CableLength(_) => None,
        })
        .collect();
    let fl = floors(&train_src, &channels, &r_train, &prior);
    let m = channels.len();
    let drv = gapmap::drivers(&train_src, &channels);
    let train_rows_data = train_src.data.select(
        &train_src.rows,
        &format!("{} (training)", train_src.data.source()),
    );
    let train_pose_err = pose_errors(
        robot,
        specs(&channels, &fl),
        opts.errors.as_deref(),
        &train_rows_data,
    );
    let (maps, strongest) = gapmap::maps(&drv, &channels, &r_train, &fl, train_pose_err.as_deref());
    let gap = Gap {
        channels: channel_gaps(&channels, &r_train, &fl),
        maps,
        wrench: gapmap::wrench_residual(robot, &train_src),
    };
    timings.insert("residuals_floors_gap".into(), t0.elapsed().as_secs_f64());

    // Candidates.
    let (mut cands, mut dropped) = candidates(robot, &channels, tensions);
    if let Some(lib) = &opts.library {
        cands.retain(|c| lib.iter().any(|l| l == &c.effect.kind));
    }
    for s in &missing {
        dropped.push(format!(
            "channel {s}: the robot has the sensor but the log has no column"
        ));
    }
    let lay = *nominal.layout();
    let mut cols: Vec<usize> = cands.iter().flat_map(|c| c.indices()).collect();
    cols.sort_unstable();
    cols.dedup();
    let mut pos = vec![usize::MAX; lay.len()];
    for (k, &c) in cols.iter().enumerate() {
        pos[c] = k;
    }
    progress("screening candidates");
    let t1 = Instant::now();
    let mut model = nominal.clone();
    let mut tr = normal(&model, &train_src, &channels, &fl, &cols)?;
    let mut ho = normal(&model, &hold_src, &channels, &fl, &cols)?;
    let e0 = ho.excess_energy().max(0.0);
    let whiten = |nm: &Normal| (nm.s / nm.n.max(1) as f64 - 1.0).max(0.0).sqrt();
    let excess_before = whiten(&ho);
    let mut selected: Vec<(usize, f64, Vec<EffectRef>)> = Vec::new();
    if excess_before >= opts.none_threshold {
        while selected.len() < opts.max_effects {
            let sel: Vec<&Candidate> = selected.iter().map(|s| &cands[s.0]).collect();
            let theta = model.theta();
            let base_fit = if sel.is_empty() {
                None
            } else {
                solve_fit(&directions(&sel, &pos), &tr, &ho)
            };
            let base_gain = base_fit.as_ref().map_or(0.0, |f| f.gain_h);
            let mut scored: Vec<(usize, Fit)> = Vec::new();
            for (k, c) in cands.iter().enumerate() {
                if selected.iter().any(|s| s.0 == k) {
                    continue;
                }
                let mut all = sel.clone();
                all.push(c);
                let Some(f) = solve_fit(&directions(&all, &pos), &tr, &ho) else {
                    continue;
                };
                let q0 = f.delta.len() - c.directions.len();
                let dc: Vec<f64> = f.delta.iter().skip(q0).copied().collect();
                if !plausible(c, &dc, &scalars(c, &theta)) {
                    continue;
                }
                scored.push((
                    k,
                    Fit {
                        gain_h: f.gain_h - base_gain,
                        ..f
                    },
                ));
            }
            scored.sort_by(|a, b| b.1.gain_h.total_cmp(&a.1.gain_h));
            let Some((best, bf)) = scored.first() else {
                break;
            };
            let q = cands[*best].directions.len() as f64;
            // The gain is judged against the excess that remains (a second, smaller
            // effect after a dominant one), never below the chi-square margin.
            let remaining = ho.excess_energy().max(0.0);
            if bf.gain_h < (opts.min_gain * remaining).max(opts.min_gain_per_parameter * q) {
                break;
            }
            // Ambiguity: others with a near gain whose residual pattern is close.
            let pattern = |f: &Fit| f.dtheta.clone();
            let pb = pattern(bf);
            let norm_b = (pb.transpose() * &tr.g * &pb)[(0, 0)].max(1e-300);
            let mut amb = Vec::new();
            for (k, f) in scored.iter().skip(1) {
                if f.gain_h < (1.0 - opts.ambiguity) * bf.gain_h {
                    break;
                }
                let dv = pattern(f) - &pb;
                let dist = (dv.transpose() * &tr.g * &dv)[(0, 0)];
                if dist <= opts.ambiguity * opts.ambiguity * norm_b {
                    amb.push(cands[*k].effect.clone());
                }
            }
            selected.push((*best, bf.gain_h / e0.max(1e-300), amb));
            // Joint nonlinear refit of every selected effect (Gauss-Newton on theta).
            progress(&format!("refitting {}", cands[*best].label));
            let sel: Vec<&Candidate> = selected.iter().map(|s| &cands[s.0]).collect();
            let d = directions(&sel, &pos);
            for _ in 0..opts.refit_iterations {
                let Some(f) = solve_fit(&d, &tr, &ho) else {
                    break;
                };
                let mut theta = model.theta();
                for (k, &c) in cols.iter().enumerate() {
                    theta[c] += f.dtheta[k];
                }
                let Ok(next) = model.with_theta(&theta) else {
                    break;
                };
                model = next;
                tr = normal(&model, &train_src, &channels, &fl, &cols)?;
                let step = f.delta.amax();
                if step == 0.0 {
                    break;
                }
                let small = f
                    .delta
                    .iter()
                    .zip(
                        sel.iter()
                            .flat_map(|c| std::iter::repeat_n(c.bound, c.directions.len())),
                    )
                    .all(|(d, b)| d.abs() <= 1e-6 * b);
                if small {
                    break;
                }
            }
            ho = normal(&model, &hold_src, &channels, &fl, &cols)?;
        }
    }
    timings.insert("screening_refit".into(), t1.elapsed().as_secs_f64());

    // Uncertainty of the selected scalars from the final training normal equations.
    let theta = model.theta();
    let mut std = vec![0.0; lay.len()];
    if !selected.is_empty() {
        let sel: Vec<&Candidate> = selected.iter().map(|s| &cands[s.0]).collect();
        let d = directions(&sel, &pos);
        let a = d.transpose() * &tr.g * &d;
        let q = d.ncols();
        let dof = tr.n.saturating_sub(q).max(1) as f64;
        let sigma2 = (tr.s / dof).max(1.0);
        if let Some(inv) = a.clone().try_inverse() {
            let cov = &d * inv * d.transpose() * sigma2;
            for (k, &c) in cols.iter().enumerate() {
                std[c] = cov[(k, k)].max(0.0).sqrt();
            }
        }
    }
    let effects: Vec<FoundEffect> = selected
        .iter()
        .map(|(k, gain, amb)| {
            let c = &cands[*k];
            let (parameters, uncertainty) = effect_json(c, n, &theta, &std, model.fixed());
            FoundEffect {
                kind: c.effect.kind.clone(),
                cables: c.effect.cables.clone(),
                channel: c.effect.channel.clone(),
                parameters,
                uncertainty,
                gain: gain.clamp(0.0, 1.0),
                ambiguous_with: amb.clone(),
            }
        })
        .collect();

    // Shrink on the held-out rows.
    progress("shrink on held-out data");
    let t2 = Instant::now();
    let r_before = residuals(&nominal, &hold_src, &channels)?;
    let r_after = residuals(&model, &hold_src, &channels)?;
    let white = |r: &[f64]| {
        let (mut s, mut k) = (0.0, 0usize);
        for (i, x) in r.iter().enumerate() {
            if x.is_finite() {
                s += (x / fl[i % m]).powi(2);
                k += 1;
            }
        }
        (s / k.max(1) as f64 - 1.0).max(0.0).sqrt()
    };
    let (eb, ea) = (white(&r_before), white(&r_after));
    let mut per_channel = BTreeMap::new();
    let mut remaining = Vec::new();
    for (c, ch) in channels.iter().enumerate() {
        let b = excess(r_before.iter().skip(c).step_by(m).copied(), fl[c]).1;
        let a = excess(r_after.iter().skip(c).step_by(m).copied(), fl[c]).1;
        per_channel.insert(ch.name.clone(), [b, a]);
        let ratio = a / fl[c];
        if ratio > opts.none_threshold * 2.0 {
            remaining.push(Remaining {
                channel: ch.name.clone(),
                excess: a,
                driver: strongest[c].map(|(d, share)| {
                    format!(
                        "{} ({:.0} % of its variance follows it)",
                        drv.names[d],
                        100.0 * share
                    )
                }),
                ratio,
            });
        }
    }
    remaining.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
    let hold_rows_data = hold_src.data.select(
        &hold_src.rows,
        &format!("{} (held out)", hold_src.data.source()),
    );
    let before = pose_error(
        robot,
        specs(&channels, &fl),
        opts.errors.as_deref(),
        None,
        &hold_rows_data,
    );
    let after = if selected.is_empty() {
        before
    } else {
        pose_error(
            robot,
            specs(&channels, &fl),
            opts.errors.as_deref(),
            Some(&model),
            &hold_rows_data,
        )
    };
    let fitted = Scenario::from_effects("diagnosis", model.to_effects());
    let mut fitted = fitted;
    fitted.description = format!(
        "effects found by sheave diagnose in {}",
        train_src.data.source()
    );
    fitted.robot = Some(robot.name.clone());
    let (sim_before, sim_after) = if crate::replay::has_commands(&hold_src.data) {
        progress("simulator replay");
        let nominal_sc = Scenario::nominal();
        let b = crate::replay::replay_gap(robot, &nominal_sc, &hold_src.data, &hold_src.rows)
            .ok()
            .flatten();
        let a = if selected.is_empty() {
            b.clone()
        } else {
            crate::replay::replay_gap(robot, &fitted, &hold_src.data, &hold_src.rows)
                .ok()
                .flatten()
        };
        (b.map(|g| g.position), a.map(|g| g.position))
    } else {
        (None, None)
    };
    timings.insert("shrink".into(), t2.elapsed().as_secs_f64());
    let fraction = if eb > 0.0 {
        (1.0 - (ea / eb).powi(2)).max(0.0)
    } else {
        0.0
    };
    let verdict = if excess_before < opts.none_threshold {
        Verdict::None
    } else if selected.is_empty() {
        Verdict::Unexplained
    } else if ea < opts.none_threshold || (fraction >= 0.9 && remaining.is_empty()) {
        Verdict::Explained
    } else {
        Verdict::PartlyExplained
    };
    // Report series: the top three channels by training excess, against their
    // strongest driver, on the held-out rows.
    let hold_drv = gapmap::drivers(&hold_src, &channels);
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| {
        gap.channels[&channels[b].name]
            .excess
            .total_cmp(&gap.channels[&channels[a].name].excess)
    });
    let series = order
        .iter()
        .take(3)
        .filter_map(|&c| {
            let (d, _) = strongest[c]?;
            let dname = &drv.names[d];
            let hd = hold_drv.names.iter().position(|x| x == dname)?;
            let rows = r_before.len() / m;
            Some(ResidualSeries {
                channel: channels[c].name.clone(),
                driver: dname.clone(),
                x: (0..rows).map(|i| hold_drv.values[hd][i * m + c]).collect(),
                before: (0..rows).map(|i| r_before[i * m + c]).collect(),
                after: (0..rows).map(|i| r_after[i * m + c]).collect(),
            })
        })
        .collect();
    timings.insert("total".into(), t_all.elapsed().as_secs_f64());
    let diagnosis = Diagnosis {
        verdict,
        effects,
        floor: channels
            .iter()
            .zip(&fl)
            .map(|(c, f)| (c.name.clone(), *f))
            .collect(),
        gap,
        shrink: Shrink {
            residual_excess_before: eb,
            residual_excess_after: ea,
            fraction_explained: fraction,
            per_channel,
            pose_err_mean_before: before.map(|p| p.0),
            pose_err_mean_after: after.map(|p| p.0),
            ori_err_mean: before.zip(after).map(|(b, a)| [b.1, a.1]),
            sim_gap_before: sim_before,
            sim_gap_after: sim_after,
        },
        unexplained: if remaining.is_empty() || verdict == Verdict::None {
            None
        } else {
            Some(remaining)
        },
        dropped_candidates: dropped,
        samples: [train_src.rows.len(), hold_src.rows.len()],
        holdout: how,
        timings,
        series,
    };
    Ok(Outcome {
        diagnosis,
        model,
        scenario: fitted,
    })
}
