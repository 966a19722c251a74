//! The DCLM paper's experiment on IPAnema 3 (`sheave reproduce dclm`: Table 4,
//! Figs. 6-7), and with `realtime` the 1 ms controller along a moving trajectory.
//!
//! 1. Home the simulated IPAnema 3 (elastic, creeping cables; scenario files) and set
//!    the laser offsets at the home pose.
//! 2. Visit the 25 grid poses in the grid file's order; at each: plain IK, wait,
//!    average 1 s (IK accuracy); DCLM correction on, 25 s, average 1 s; correction off.
//!    Once without payload, once with the 73 kg payload added after homing (the two
//!    runs are independent simulations and run on two threads).
//! 3. Table 4 beside the paper's figures, improvement in percent, heatmaps (SVG).
//!
//! See `docs/reproductions/dclm.md` for the assumptions.

use sheave_model::Error;
mod heatmap;
mod realtime;
mod report;

use crate::files::{Repo, io_error};
use crate::progress::Progress;
pub use realtime::Realtime;
use sheave_control::closed_loop::{GridPlan, GridPoseResult, Rig};
use sheave_control::{DclmConfig, LaserBias, run_grid};
use sheave_model::Robot;
use sheave_sim::{Scenario, TrajectorySource};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What the reproduction runs on (the `sheave reproduce dclm` options); files as the
/// user names them, found through a [`Repo`].
#[derive(Clone, Debug)]
pub struct Inputs {
    /// Robot description (`robots/ipanema3.toml`).
    pub robot: String,
    /// Scenario of the run without payload (right after homing).
    pub scenario: String,
    /// Scenario of the run with the payload.
    pub scenario_payload: String,
    /// Grid trajectory (poses, visiting order, time per pose).
    pub trajectory: String,
    /// Use only the first N poses of the grid.
    pub poses: Option<usize>,
    /// Settle time with the correction before it is measured (s).
    pub settle: f64,
    /// Correction cycle (s): 1.7 as in the paper, 0.001 for real time.
    pub cycle: f64,
    /// Simulator step while the correction runs (s).
    pub sim_step: f64,
    /// Systematic error of the DL50s: `varying` (half constant, half a sine along the
    /// distance, assumed), `constant` (absorbed by the home offsets) or `none`.
    pub laser_bias: String,
    /// Wavelength of the `varying` laser error (m, assumed).
    pub laser_wavelength: f64,
    /// Random seed (simulator and lasers).
    pub seed: u64,
    /// Also run the 1 ms controller along a moving trajectory with the payload.
    pub realtime: bool,
}

/// The paper's Table 4: position (mm) mean, min, max, std; orientation (deg) mean,
/// min, max, std.
const PAPER: [(&str, [f64; 8]); 4] = [
    ("IK", [3.09, 1.43, 6.57, 1.3314, 0.16, 0.04, 0.31, 0.0661]),
    ("DCLM", [1.19, 0.42, 2.60, 0.6064, 0.06, 0.02, 0.10, 0.0217]),
    (
        "IK, 73 kg",
        [13.51, 8.58, 17.00, 1.8928, 0.21, 0.03, 0.35, 0.0807],
    ),
    (
        "DCLM, 73 kg",
        [1.85, 0.79, 3.77, 0.7601, 0.08, 0.04, 0.13, 0.0250],
    ),
];
/// The paper's improvements (%): position, orientation; without, with payload.
const PAPER_IMPROVEMENT: [[f64; 2]; 2] = [[61.49, 62.5], [86.31, 61.9]];

/// Statistics of one row of Table 4, in mm and deg (the paper's units; SI figures are
/// in the per-pose files).
#[derive(Clone, Copy, Debug)]
pub struct Stats {
    /// Position error (mm): mean, min, max, standard deviation.
    pub pos: [f64; 4],
    /// Orientation error (deg): mean, min, max, standard deviation.
    pub ori: [f64; 4],
}

/// Mean, min, max, sample standard deviation (n - 1; the paper does not say which).
fn stats4(v: &[f64]) -> [f64; 4] {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let var = if v.len() > 1 {
        v.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    [mean, min, max, var.sqrt()]
}

fn stats(res: &[GridPoseResult], dclm: bool) -> Stats {
    let pick = |r: &GridPoseResult| if dclm { r.dclm } else { r.ik };
    let p: Vec<f64> = res.iter().map(|r| pick(r).0 * 1e3).collect();
    let o: Vec<f64> = res.iter().map(|r| pick(r).1.to_degrees()).collect();
    Stats {
        pos: stats4(&p),
        ori: stats4(&o),
    }
}

fn improvement(ik: f64, dclm: f64) -> f64 {
    100.0 * (ik - dclm) / ik
}

/// One grid run (without or with the payload).
pub struct RunOut {
    /// Per grid pose, in visiting order.
    pub results: Vec<GridPoseResult>,
    /// Wall-clock time (s).
    pub seconds: f64,
    /// Correction cycles.
    pub cycles: u64,
    /// Mean time of FK + IK per cycle (us).
    pub fk_mean_us: f64,
    /// Max time of FK + IK per cycle (us).
    pub fk_max_us: f64,
    /// Forward kinematics started cold.
    pub cold_starts: u64,
}

/// The reproduction's results.
pub struct Reproduction {
    /// The inputs it ran on.
    pub inputs: Inputs,
    /// The grid plan (poses and times).
    pub plan: GridPlan,
    /// Names of the two scenarios (without, with payload).
    pub scenario_names: [String; 2],
    /// Table 4's rows: IK, DCLM, IK with payload, DCLM with payload.
    pub rows: [Stats; 4],
    /// Improvement of the mean (%): [without, with payload] x [position, orientation].
    pub improvement: [[f64; 2]; 2],
    /// The run without payload.
    pub plain: RunOut,
    /// The run with the payload.
    pub payload: RunOut,
    /// The real-time runs, when asked for.
    pub realtime: Option<Realtime>,
    /// Wall-clock time of the whole run (s).
    pub all_seconds: f64,
}

/// What both grid runs share.
struct Common<'a> {
    robot: &'a Robot,
    plan: &'a GridPlan,
    cfg: DclmConfig,
    seed: u64,
    bias: LaserBias,
    progress: Progress,
}

fn grid_run(c: &Common<'_>, scenario: &Scenario, label: &str) -> Result<RunOut, Error> {
    let t0 = Instant::now();
    let mut rig =
        Rig::new(c.robot, scenario, c.seed, c.cfg, c.bias).map_err(|e| e.inside(label))?;
    let pb = c.progress.bar(c.plan.poses.len() as u64, label);
    let results = run_grid(&mut rig, c.plan, &mut |d, _| pb.set_position(d as u64))
        .map_err(|e| e.inside(label))?;
    pb.finish_and_clear();
    let t = rig.ctrl.timing();
    Ok(RunOut {
        results,
        seconds: t0.elapsed().as_secs_f64(),
        cycles: t.cycles,
        fk_mean_us: t.mean_us(),
        fk_max_us: t.max_us(),
        cold_starts: t.cold_starts,
    })
}

/// The error of a worker thread that panicked: a bug, not bad input.
pub(crate) fn panicked(what: &str) -> Error {
    Error::unplaced(
        format!("{what} panicked"),
        "report it as a bug, with the command line",
    )
}

/// Runs the reproduction: both grid runs on two threads, then (with
/// [`Inputs::realtime`]) the real-time runs.
pub fn run(a: &Inputs, repo: &Repo, progress: Progress) -> Result<Reproduction, Error> {
    let t_all = Instant::now();
    let robot = Robot::load(repo.file(&a.robot)?)?;
    let sc = Scenario::load(repo.file(&a.scenario)?)?;
    let sc_pl = Scenario::load(repo.file(&a.scenario_payload)?)?;
    let traj = TrajectorySource::load(repo.file(&a.trajectory)?)?;
    let mut plan = GridPlan::from_trajectory(&traj, a.settle, a.sim_step)?;
    if let Some(n) = a.poses {
        if n == 0 {
            return Err(Error::other(
                "--poses 0",
                "no pose to run",
                "give at least one pose",
            ));
        }
        plan.poses.truncate(n);
    }
    let bias = match a.laser_bias.as_str() {
        "varying" => LaserBias::Varying {
            wavelength: a.laser_wavelength,
        },
        "constant" => LaserBias::Constant,
        "none" => LaserBias::None,
        other => {
            return Err(Error::other(
                format!("--laser-bias `{other}`"),
                "unknown model",
                "use `varying`, `constant` or `none`",
            ));
        }
    };
    if !(a.laser_wavelength.is_finite() && a.laser_wavelength > 0.0) {
        return Err(Error::other(
            format!("--laser-wavelength {}", a.laser_wavelength),
            "not a positive length",
            "give a positive length in m",
        ));
    }
    let mut cfg = DclmConfig::paper();
    cfg.cycle = a.cycle;
    cfg.latency = a.cycle;
    cfg.validate()
        .map_err(|e| e.inside(format!("--cycle {}", a.cycle)))?;
    if !(a.sim_step.is_finite() && a.sim_step >= cfg.tick) {
        return Err(Error::other(
            format!("--sim-step {}", a.sim_step),
            format!(
                "the simulator step must be at least the controller tick {} s",
                cfg.tick
            ),
            "give it in s",
        ));
    }

    let common = Common {
        robot: &robot,
        plan: &plan,
        cfg,
        seed: a.seed,
        bias,
        progress,
    };
    let (r0, r1) = std::thread::scope(|s| {
        let h0 = s.spawn(|| grid_run(&common, &sc, "grid, no payload"));
        let h1 = s.spawn(|| grid_run(&common, &sc_pl, "grid, 73 kg"));
        (h0.join(), h1.join())
    });
    let r0 = r0.map_err(|_| panicked("the run without payload"))??;
    let r1 = r1.map_err(|_| panicked("the run with payload"))??;

    let rows = [
        stats(&r0.results, false),
        stats(&r0.results, true),
        stats(&r1.results, false),
        stats(&r1.results, true),
    ];
    let imp = [
        [
            improvement(rows[0].pos[0], rows[1].pos[0]),
            improvement(rows[0].ori[0], rows[1].ori[0]),
        ],
        [
            improvement(rows[2].pos[0], rows[3].pos[0]),
            improvement(rows[2].ori[0], rows[3].ori[0]),
        ],
    ];
    if imp.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::unplaced(
            format!(
                "the plain-IK error is zero in scenario `{}` or `{}`, so no improvement can be computed",
                a.scenario, a.scenario_payload
            ),
            "run with scenarios whose machine differs from the controller's model (elasticity, creep, payload)",
        ));
    }
    let rt = if a.realtime {
        Some(realtime::run(&robot, &sc_pl, a.seed, bias, progress)?)
    } else {
        None
    };
    Ok(Reproduction {
        inputs: a.clone(),
        plan,
        scenario_names: [sc.name.clone(), sc_pl.name.clone()],
        rows,
        improvement: imp,
        plain: r0,
        payload: r1,
        realtime: rt,
        all_seconds: t_all.elapsed().as_secs_f64(),
    })
}

impl Reproduction {
    /// The tables as text (what `sheave reproduce dclm` prints).
    pub fn text(&self) -> String {
        let mut text = report::report(self);
        if let Some(rt) = &self.realtime {
            text.push_str(&rt.text);
        }
        let _ = writeln!(
            text,
            "\nwall clock: grid runs {:.1} s and {:.1} s (two threads){}, total {:.1} s",
            self.plain.seconds,
            self.payload.seconds,
            self.realtime
                .as_ref()
                .map(|r| format!(", real-time runs {:.1} s", r.seconds))
                .unwrap_or_default(),
            self.all_seconds
        );
        text
    }

    /// Table 4 as JSON (the keys of `results.json`).
    pub fn json(&self) -> serde_json::Value {
        report::json_report(&self.rows, &self.improvement)
    }

    /// Writes `tables.txt`, `results.json`, `poses.csv`, the heatmaps
    /// `fig6-position.svg` and `fig7-orientation.svg` and, with the real-time runs,
    /// `realtime.json` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        let (r0, r1) = (&self.plain.results, &self.payload.results);
        let mut files: Vec<(String, String)> = vec![
            ("tables.txt".into(), self.text()),
            (
                "results.json".into(),
                serde_json::to_string_pretty(&self.json()).expect("json"),
            ),
            ("poses.csv".into(), report::poses_csv(r0, r1)),
            ("fig6-position.svg".into(), heatmap::heatmaps(r0, r1, true)),
            (
                "fig7-orientation.svg".into(),
                heatmap::heatmaps(r0, r1, false),
            ),
        ];
        if let Some(rt) = &self.realtime {
            files.push((
                "realtime.json".into(),
                serde_json::to_string_pretty(&rt.json).expect("json"),
            ));
        }
        for (name, body) in files {
            let p = dir.join(name);
            std::fs::write(&p, body).map_err(|e| io_error(&p, e))?;
        }
        Ok(())
    }
}
