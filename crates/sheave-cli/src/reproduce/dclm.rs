//! `sheave reproduce dclm`: the DCLM paper's experiment on IPAnema 3 (Table 4,
//! Figs. 6-7), and with `--realtime` the 1 ms controller along a moving trajectory
//! (`sheave_experiments::dclm`, docs/reproductions/dclm.md).

use sheave_experiments::Repo;
use sheave_experiments::dclm::{Inputs, run as reproduce};
use std::path::Path;

/// Arguments of `sheave reproduce dclm`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot description.
    #[arg(long, default_value = "robots/ipanema3.toml")]
    pub robot: String,
    /// Scenario of the run without payload (right after homing).
    #[arg(long, default_value = "models/scenarios/ipanema3-ik.toml")]
    pub scenario: String,
    /// Scenario of the run with the payload.
    #[arg(long, default_value = "models/scenarios/ipanema3-ik-payload.toml")]
    pub scenario_payload: String,
    /// Grid trajectory (poses, visiting order, time per pose).
    #[arg(long, default_value = "models/trajectories/ipanema3-grid.toml")]
    pub trajectory: String,
    /// Use only the first N poses of the grid (quicker run).
    #[arg(long)]
    pub poses: Option<usize>,
    /// Settle time with the correction before it is measured (s).
    #[arg(long, default_value_t = 25.0)]
    pub settle: f64,
    /// Correction cycle (s): 1.7 as in the paper, 0.001 for real time.
    #[arg(long, default_value_t = 1.7)]
    pub cycle: f64,
    /// Simulator step while the correction runs (s).
    #[arg(long, default_value_t = 0.05)]
    pub sim_step: f64,
    /// Systematic error of the DL50s: `varying` (half constant, half a sine along the
    /// distance, assumed), `constant` (absorbed by the home offsets) or `none`.
    #[arg(long, default_value = "varying")]
    pub laser_bias: String,
    /// Wavelength of the `varying` laser error (m, assumed).
    #[arg(long, default_value_t = 2.0)]
    pub laser_wavelength: f64,
    /// Random seed (simulator and lasers).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also run the 1 ms controller along a moving trajectory with the payload.
    #[arg(long)]
    pub realtime: bool,
    /// Print JSON (the Table 4 keys) instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write tables, per-pose results, JSON and the heatmaps (SVG) to this folder.
    #[arg(long)]
    pub out: Option<String>,
}

/// Runs the reproduction and prints its tables (or JSON).
pub fn run(a: &Args, repo: &Repo) -> Result<(), String> {
    let inputs = Inputs {
        robot: a.robot.clone(),
        scenario: a.scenario.clone(),
        scenario_payload: a.scenario_payload.clone(),
        trajectory: a.trajectory.clone(),
        poses: a.poses,
        settle: a.settle,
        cycle: a.cycle,
        sim_step: a.sim_step,
        laser_bias: a.laser_bias.clone(),
        laser_wavelength: a.laser_wavelength,
        seed: a.seed,
        realtime: a.realtime,
    };
    let r = reproduce(&inputs, repo, super::PROGRESS)?;
    if let Some(dir) = &a.out {
        r.write(Path::new(dir))?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&r.json()).expect("json"));
    } else {
        out!("{}", r.text());
    }
    Ok(())
}
