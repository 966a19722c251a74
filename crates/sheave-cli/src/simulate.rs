//! `sheave simulate`: runs the physics simulator (sheave-sim) on a robot, a scenario
//! and a trajectory, and writes the dataset CSV and, optionally, the truth TOML.

use sheave_model::Robot;
use sheave_sim::{Scenario, Simulator, TrajectorySource, Truth};
use std::path::PathBuf;

/// Arguments of `sheave simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Robot description (robots/*.toml).
    #[arg(long)]
    pub robot: PathBuf,
    /// Scenario: the effects to switch on (models/scenarios/*.toml).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Trajectory (models/trajectories/*.toml).
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Write at most this many samples.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Random seed (same seed, same bytes).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output dataset (CSV, docs/datasets.md format).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Output truth file (TOML): every effect with its parameters, and the homing.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Write the dataset even when the simulated machine left the physical regime
    /// (cables below `tension_min` or above `tension_max`, platform off its commanded
    /// branch or drifted from the command; docs/simulator.md, "Physical sanity").
    #[arg(long)]
    pub allow_unphysical: bool,
}

/// Runs the subcommand. The error is one line: what, where, how to fix.
pub fn run(args: &SimulateArgs) -> Result<(), String> {
    // Inputs and outputs checked before any work (docs/cli.md, "Outputs").
    let mut outputs = crate::io::Outputs::new();
    outputs
        .input(&args.robot)
        .input(&args.scenario)
        .input(&args.trajectory);
    outputs.output(&args.output)?;
    if let Some(tp) = &args.truth {
        outputs.output(tp)?;
    }
    let robot = Robot::load(&args.robot).map_err(|e| e.to_string())?;
    let scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let traj = TrajectorySource::load(&args.trajectory).map_err(|e| e.to_string())?;
    if args.samples == Some(0) {
        return Err(
            "--samples 0: no sample would be written; fix: give a positive --samples or omit it"
                .into(),
        );
    }
    let steps = traj
        .steps(&robot, args.samples)
        .map_err(|e| e.to_string())?;
    // The scenario's effects against the robot first: their errors carry the
    // scenario file's line and column.
    scenario.perturbations(&robot).map_err(|e| e.to_string())?;
    // Then homing: its errors name the scenario file when they are about the
    // scenario, else the robot file (the machine the robot file describes).
    let mut sim = Simulator::new(&robot, &scenario, args.seed).map_err(|e| {
        if e.location.to_string().starts_with(&scenario.source) {
            e.to_string()
        } else {
            e.inside(args.robot.display()).to_string()
        }
    })?;
    let pb = crate::progress::bar(steps.len() as u64, "simulating");
    let label = args.trajectory.display().to_string();
    let ds = sim
        .run(&steps, &label, &mut |done, _| pb.set_position(done as u64))
        .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    let out = &args.output;
    let t = ds
        .signal(sheave_model::Signal::Time)
        .expect("a dataset has `t`");
    let (Some(first), Some(last)) = (
        (!ds.is_empty()).then(|| ds.value(0, t)),
        ds.len().checked_sub(1).map(|r| ds.value(r, t)),
    ) else {
        return Err(format!(
            "{label}: the trajectory recorded no sample, so the dataset would be empty; fix: give a trajectory with at least one recorded sample"
        ));
    };
    let sanity = sim.sanity();
    let summary = format!(
        "simulated {} samples over {:.3} s (t = {:.3} .. {:.3} s); {}",
        ds.len(),
        last - first,
        first,
        last,
        sanity.summary()
    );
    if !sanity.is_clean() {
        if !args.allow_unphysical {
            return Err(format!(
                "{label}: the simulated machine left the physical regime ({}), so {} was not written; fix: keep the trajectory inside the static workspace or remove the effect that pushes it out (docs/simulator.md, \"Physical sanity\"), or pass --allow-unphysical to write it anyway",
                sanity.summary(),
                out.display()
            ));
        }
        eprintln!(
            "warning: writing a dataset whose machine left the physical regime (--allow-unphysical)"
        );
    }
    outln!("{summary}");
    outputs.stage_with(out, |w| ds.write_csv(w))?;
    if let Some(tp) = &args.truth {
        let truth = Truth {
            robot: robot.name().to_string(),
            scenario: scenario.name.clone(),
            trajectory: label.clone(),
            seed: args.seed,
            samples: ds.len(),
            homing: sim.homing().clone(),
            effect: &scenario.effects,
        };
        let text = truth
            .to_toml()
            .map_err(|e| format!("{}: {e}; fix: report this as a bug", tp.display()))?;
        outputs.stage(tp, text)?;
    }
    // Every output written to its temporary file: now all renamed into place.
    outputs.commit()?;
    outln!("wrote {}", out.display());
    if let Some(tp) = &args.truth {
        outln!("wrote {}", tp.display());
    }
    Ok(())
}
