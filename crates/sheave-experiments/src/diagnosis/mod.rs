//! The sim-to-real gap diagnosis (`docs/diagnosis.md`) checked on logs whose effect
//! it is never told (`sheave reproduce diagnosis`).
//!
//! Each case simulates a log with sheave's own simulator: a base of white sensor noise
//! (as `models/scenarios/irma4u-noise.toml`, built here in code) and the case's
//! effects appended after the noise effects. The diagnosis sees only the log; the
//! truth is compared with its answer afterwards:
//!
//! - effect right: every true effect is found with its type, cables (and latency
//!   channel group), or it is in a found effect's ambiguity set; and no effect outside
//!   the truth is found with a gain of at least [`CONFIDENT`] (assumed);
//! - parameter right: every nonzero component of each true effect's fitted parameter
//!   lies within 3 of the stated sigma and within 20 % (of the largest true component)
//!   of the truth; only for effects found by their own type;
//! - verdict right: `none` for the noise-only case; `explained` or `partly_explained`
//!   with the effects right; for the effect outside the library `unexplained`, or
//!   `partly_explained` without a wrong confident effect.
//!
//! Magnitudes not from a paper or a shipped scenario are marked "assumed".

mod cases;
mod report;
mod score;

use crate::files::Repo;
use cases::{Case, Effects, Rig, cases, ipanema3_noise};
use score::{Scored, score, truth_of};
use sheave_diagnose::{Options, diagnose};
use sheave_estimate::Dataset;
use sheave_model::{Error, Robot, Signal};
use sheave_sim::trajectory::Trajectory;
use sheave_sim::{Effect, Scenario, Simulator, Step, TrajectorySource};
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// What the suite runs.
#[derive(Clone, Copy, Debug)]
pub struct Inputs {
    /// A small subset (none, transmission_ratio, ahrs_bias, out-of-library) on fewer
    /// samples, for tests.
    pub quick: bool,
    /// Random seed of the simulations.
    pub seed: u64,
}

/// The scored suite.
pub struct Suite {
    inputs: Inputs,
    rows: Vec<Scored>,
    seconds: f64,
    paths_seconds: f64,
}

/// A found effect outside the truth with at least this gain is a wrong confident
/// answer (assumed: half of the held-out excess).
pub const CONFIDENT: f64 = 0.5;
/// Samples of the IRMA4U scan per case (240 s at 0.1 s).
pub(crate) const IRMA4U_SAMPLES: usize = 2400;
/// The same for `--quick`.
pub(crate) const QUICK_SAMPLES: usize = 1200;
/// Documented section markers of docs/diagnosis.md.
pub(crate) const BEGIN: &str = "<!-- reproduce-diagnosis:begin -->";
pub(crate) const END: &str = "<!-- reproduce-diagnosis:end -->";

/// IRMA4U's noise: the effects of the shipped `models/scenarios/irma4u-noise.toml`
/// (the worked example of docs/effects.md), read from the file.
fn irma4u_noise(repo: &Repo) -> Result<Effects, Error> {
    Scenario::load(repo.file("models/scenarios/irma4u-noise.toml")?).map(|s| s.effects)
}

/// The simulated log of a case, as the diagnosis reads it.
fn simulate(
    robot: &Robot,
    steps: &[Step],
    effects: Effects,
    seed: u64,
    drum: Option<(usize, f64, f64)>,
    name: &str,
) -> Result<Dataset, Error> {
    let sc = Scenario::from_effects(name, effects);
    let mut sim = Simulator::new(robot, &sc, seed).map_err(|e| e.inside(name))?;
    let mut ds = sim
        .run(steps, name, &mut |_, _| {})
        .map_err(|e| e.inside(name))?;
    if let Some((c, a, p)) = drum
        && let Some(col) = ds.signal(Signal::Length(c))
    {
        ds.update_column(col, |l| l + a * (2.0 * std::f64::consts::PI * l / p).sin())?;
    }
    Ok(ds)
}

fn steps(rig: Rig, robot: &Robot, samples: usize, repo: &Repo) -> Result<Vec<Step>, Error> {
    match rig {
        Rig::Irma4u => {
            let path = "models/trajectories/irma4u-scan.toml";
            TrajectorySource::load(repo.file(path)?).and_then(|t| t.steps(robot, Some(samples)))
        }
        Rig::Ipanema3 => {
            // A closed loop of six straight lines around the home pose at 5 cm/s,
            // inside the DCLM grid's x, y in [-1, 1] m (models/trajectories/
            // ipanema3-grid.toml); path and heights assumed.
            let text = r#"
type = "scan"
speed = 0.05
sample_period = 0.1
samples = 1200
waypoints = [[-0.5, -0.4, -0.1, 0.0, 0.0, 0.0], [0.5, -0.4, 0.0, 0.0, 0.0, 0.0],
  [0.5, 0.4, 0.1, 0.0, 0.0, 0.0], [-0.5, 0.4, 0.0, 0.0, 0.0, 0.0],
  [-0.5, -0.4, 0.1, 0.0, 0.0, 0.0], [0.5, 0.4, -0.1, 0.0, 0.0, 0.0],
  [-0.5, 0.4, -0.1, 0.0, 0.0, 0.0]]
"#;
            let trajectory: Trajectory = toml::from_str(text).map_err(|e| {
                Error::other(
                    "ipanema3-loop.toml",
                    e.message(),
                    "correct the built-in trajectory",
                )
            })?;
            let src = TrajectorySource {
                trajectory,
                path: PathBuf::from("ipanema3-loop.toml"),
            };
            src.steps(robot, Some(samples / 2))
        }
    }
}

/// The trajectories of both robots, computed once (the IRMA4U scan's yaw balancing
/// takes seconds).
struct Paths {
    irma4u: Vec<Step>,
    ipanema3: Vec<Step>,
}

fn robot_of(rig: Rig, repo: &Repo) -> Result<(Robot, &'static str), Error> {
    let (file, name) = match rig {
        Rig::Irma4u => ("robots/irma4u.toml", "IRMA4U"),
        Rig::Ipanema3 => ("robots/ipanema3.toml", "IPAnema 3"),
    };
    Ok((Robot::load(repo.file(file)?)?, name))
}

fn paths(quick: bool, repo: &Repo) -> Result<Paths, Error> {
    let samples = if quick { QUICK_SAMPLES } else { IRMA4U_SAMPLES };
    Ok(Paths {
        irma4u: steps(Rig::Irma4u, &robot_of(Rig::Irma4u, repo)?.0, samples, repo)?,
        ipanema3: steps(
            Rig::Ipanema3,
            &robot_of(Rig::Ipanema3, repo)?.0,
            samples,
            repo,
        )?,
    })
}

fn run_case(c: &Case, paths: &Paths, seed: u64, repo: &Repo) -> Result<Scored, Error> {
    let t0 = Instant::now();
    let (robot, robot_name) = robot_of(c.rig, repo)?;
    let n = robot.cable_count();
    let st = match c.rig {
        Rig::Irma4u => &paths.irma4u,
        Rig::Ipanema3 => &paths.ipanema3,
    };
    let noise = |n| match c.rig {
        Rig::Irma4u => irma4u_noise(repo),
        Rig::Ipanema3 => Ok(ipanema3_noise(n)),
    };
    let with = |extra: &[Box<dyn Effect>]| -> Result<Effects, Error> {
        let mut e = noise(n)?;
        // Each effect round-trips through its file form to be cloned.
        for x in c.effects.iter().chain(extra) {
            let v = serde_json::to_value(x.as_ref()).expect("effect to json");
            e.push(serde_json::from_value(v).expect("effect from json"));
        }
        Ok(e)
    };
    let train = simulate(&robot, st, with(&[])?, seed, c.drum, c.name)?;
    let holdout = match &c.holdout_extra {
        Some(x) => Some(simulate(
            &robot,
            st,
            with(x)?,
            seed + 1000,
            c.drum,
            &format!("{} (held out)", c.name),
        )?),
        None => None,
    };
    let out = diagnose(&robot, train, holdout, &Options::default(), &|_| {})
        .map_err(|e| e.inside(c.name))?;
    let truth = c.effects.iter().map(|e| truth_of(e.as_ref(), n)).collect();
    Ok(score(
        c,
        truth,
        out.diagnosis,
        t0.elapsed().as_secs_f64(),
        robot_name,
    ))
}

/// Runs the cases on the available cores (at most the number of cases).
fn run_all(
    count: usize,
    quick: bool,
    seed: u64,
    paths: &Paths,
    repo: &Repo,
) -> Vec<Result<Scored, Error>> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<Result<Scored, Error>>>> =
        Mutex::new((0..count).map(|_| None).collect());
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(count)
        .max(1);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                // Each worker builds its own cases (effects are not shared across
                // threads).
                let cases = cases(quick);
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= count {
                        break;
                    }
                    let r = run_case(&cases[k], paths, seed, repo);
                    out.lock().expect("results")[k] = Some(r);
                }
            });
        }
    });
    out.into_inner()
        .expect("results")
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(Error::unplaced("not run", "report it as a bug"))))
        .collect()
}

/// Runs every case of the suite (on the available cores) and scores it.
pub fn run(a: &Inputs, repo: &Repo) -> Result<Suite, Error> {
    let t0 = Instant::now();
    let paths = paths(a.quick, repo)?;
    let paths_seconds = t0.elapsed().as_secs_f64();
    let results = run_all(cases(a.quick).len(), a.quick, a.seed, &paths, repo);
    let mut rows = Vec::new();
    for r in results {
        rows.push(r?);
    }
    Ok(Suite {
        inputs: *a,
        rows,
        seconds: t0.elapsed().as_secs_f64(),
        paths_seconds,
    })
}
