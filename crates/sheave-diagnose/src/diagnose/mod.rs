//! The diagnosis: floors, gap map, candidate screening on held-out data, joint
//! refit, ambiguity sets, shrink and verdict (`docs/diagnosis.md`).
//!
//! The pieces: the held-out split (`holdout.rs`), screening and refit
//! (`selection.rs`), the found effects with their uncertainties (`refit.rs`), and the
//! pose-error figures (`estimation.rs`); the shrink and the verdict are here.

mod estimation;
mod holdout;
mod refit;
mod selection;

pub use estimation::floor_models;

use crate::candidates::candidates;
use crate::gapmap::{self, channel_gaps, excess};
use crate::residuals::{Normal, Source, floors, logged_channels, normal, residuals};
use crate::result::*;
use estimation::{pose_error, pose_errors, specs};
use holdout::split;
use selection::{Problem, screen};
use sheave_effects::Scenario;
use sheave_estimate::channel::Builtin;
use sheave_estimate::{Dataset, EffectModel};
use sheave_model::{Error, Location, Robot, Signal};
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

/// Runs the diagnosis of `train` (and `holdout`, else a split of `train`).
pub fn diagnose(
    robot: &Robot,
    train: Dataset,
    holdout: Option<Dataset>,
    opts: &Options,
    progress: &dyn Fn(&str),
) -> Result<Outcome, Error> {
    let t_all = Instant::now();
    let mut timings = BTreeMap::new();
    let (channels, missing) = logged_channels(robot, &train);
    if channels.is_empty() {
        return Err(Error::new(
            Location::table(train.source(), 0, None, None),
            "the log has none of the robot's sensor columns (l_i, sigma_i, laser_i, roll, pitch, yaw)",
            format!("check that the log belongs to robot `{}`", robot.name()),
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
            return Err(Error::new(
                Location::table(h.source(), 0, None, None),
                format!(
                    "the held-out file's columns differ from the training file's (only in training: [{}]; only held out: [{}]; or another order)",
                    only_a.join(", "),
                    only_b.join(", ")
                ),
                "give both files the same columns",
            ));
        }
    }
    let tensions = robot
        .cables()
        .iter()
        .all(|c| train.signal(Signal::Tension(c.index)).is_some());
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
                return Err(Error::new(
                    Location::table(all.data.source(), 0, None, None),
                    format!(
                        "too few rows with ground truth to hold some out ({})",
                        all.rows.len()
                    ),
                    "log more samples or give --holdout",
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
    let nominal = EffectModel::nominal(robot)?;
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
            Builtin::Ahrs(a) => robot.ahrs().as_ref().map(|h| h.accuracy[a]),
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
    let problem = Problem {
        cands: &cands,
        pos: &pos,
        cols: &cols,
        train: &train_src,
        hold: &hold_src,
        channels: &channels,
        floors: &fl,
    };
    let selected = if excess_before >= opts.none_threshold {
        screen(&problem, opts, e0, &mut model, &mut tr, &mut ho, progress)?
    } else {
        Vec::new()
    };
    timings.insert("screening_refit".into(), t1.elapsed().as_secs_f64());
    let effects = refit::found_effects(&problem, &selected, &model, &tr, n);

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
    fitted.robot = Some(robot.name().to_string());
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
