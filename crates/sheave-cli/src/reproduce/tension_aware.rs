//! `sheave reproduce tension-aware`: the tension-aware paper's experiment on IRMA4U
//! (`sheave_experiments::tension_aware`, docs/reproductions/tension-aware.md).

use sheave_experiments::Repo;
use sheave_experiments::tension_aware::{Inputs, run as reproduce};
use std::path::Path;

/// Arguments of `sheave reproduce tension-aware`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot description.
    #[arg(long, default_value = "robots/irma4u.toml")]
    pub robot: String,
    /// Simulator scenario (the effects switched on).
    #[arg(long, default_value = "models/scenarios/irma4u-tension-aware.toml")]
    pub scenario: String,
    /// Trajectory.
    #[arg(long, default_value = "models/trajectories/irma4u-scan.toml")]
    pub trajectory: String,
    /// Use only the first N configurations of the trajectory (quicker run).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Random seed of the simulation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write tables, fitted models, plots and the simulated data to this folder.
    #[arg(long)]
    pub out: Option<String>,
}

/// Runs the reproduction and prints its tables (or JSON).
pub fn run(a: &Args, repo: &Repo) -> Result<(), String> {
    let inputs = Inputs {
        robot: a.robot.clone(),
        scenario: a.scenario.clone(),
        trajectory: a.trajectory.clone(),
        samples: a.samples,
        seed: a.seed,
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
