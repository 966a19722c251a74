//! `sheave estimate --robot R --errors M --data D [--effects E] [--solver gn|lm] [-o poses.csv] [--diagnostics] [--json]`.

use crate::progress;
use sheave_estimate::{
    AnySolver, ChannelSet, Dataset, EffectModel, Estimator, GaussNewton, LevenbergMarquardt,
    SampleEstimate, Summary,
};
use sheave_model::{COORDINATE_NAMES, Robot, Signal};
use std::io::Write;

/// Which solver.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverChoice {
    /// Gauss-Newton (the paper's).
    Gn,
    /// Levenberg-Marquardt.
    Lm,
}

/// Arguments of `sheave estimate`.
#[derive(clap::Args, Debug)]
pub struct EstimateArgs {
    /// Robot description (TOML).
    #[arg(long)]
    pub robot: String,
    /// Error-model file (TOML): the channels to fuse and their error models.
    #[arg(long)]
    pub errors: String,
    /// Dataset (CSV, docs/datasets.md format).
    #[arg(long)]
    pub data: String,
    /// Effects file (TOML, docs/effects.md): a scenario, a truth file of `simulate
    /// --truth` or a diagnosis result; its effects are added to the predictions.
    #[arg(long)]
    pub effects: Option<String>,
    /// Solver.
    #[arg(long, value_enum, default_value_t = SolverChoice::Gn)]
    pub solver: SolverChoice,
    /// Write the per-sample estimates to this CSV file.
    #[arg(short = 'o', long = "output")]
    pub output: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Solve each sample to the step and gradient criteria only: switch off the
    /// paper's residual-tolerance stop (every `|r_i| <= e_i`), which ends a solve as
    /// soon as the residuals are within their expected errors (for accuracy studies).
    #[arg(long)]
    pub no_residual_stop: bool,
    /// Also compute, per sample, the pose covariance at the solution and the whitened
    /// residuals: `-o` gets their columns (docs/estimation.md, "Diagnostics") and the
    /// summary counts the poorly determined samples.
    #[arg(long)]
    pub diagnostics: bool,
}

/// Builds the solver the flag names.
pub fn solver(choice: SolverChoice) -> AnySolver {
    match choice {
        SolverChoice::Gn => AnySolver::GaussNewton(GaussNewton::default()),
        SolverChoice::Lm => AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()),
    }
}

/// The solver the flags name, with the residual-tolerance stop on or off.
fn solver_with(choice: SolverChoice, residual_stop: bool) -> AnySolver {
    match solver(choice) {
        AnySolver::GaussNewton(mut g) => {
            g.termination.residual_tolerance = residual_stop;
            AnySolver::GaussNewton(g)
        }
        AnySolver::LevenbergMarquardt(mut l) => {
            l.termination.residual_tolerance = residual_stop;
            AnySolver::LevenbergMarquardt(l)
        }
    }
}

/// Runs the subcommand.
pub fn run(a: &EstimateArgs) -> Result<(), String> {
    let mut outputs = crate::io::Outputs::new();
    outputs.input(&a.robot).input(&a.errors).input(&a.data);
    if let Some(p) = &a.effects {
        outputs.input(p);
    }
    if let Some(p) = &a.output {
        outputs.output(p)?;
    }
    let robot = Robot::load(&a.robot).map_err(|e| e.to_string())?;
    let set = ChannelSet::load(&a.errors, &robot).map_err(|e| e.to_string())?;
    let data = Dataset::load(&a.data).map_err(|e| e.to_string())?;
    if data.is_empty() {
        return Err(format!(
            "{}: the dataset has a header but no rows; give at least one sample",
            a.data
        ));
    }
    let mut est = Estimator::with_solver(
        robot.clone(),
        set,
        solver_with(a.solver, !a.no_residual_stop),
    )
    .with_diagnostics(a.diagnostics);
    let mut slack = false;
    if let Some(path) = &a.effects {
        let model = EffectModel::load(&robot, path).map_err(|e| e.to_string())?;
        if !a.json {
            for n in model.notes() {
                outln!("note: {n}");
            }
        }
        slack = model.uses_tensions();
        est = est.with_effects(model);
    }
    let pb = progress::bar(data.len() as u64, "estimating");
    let (results, whitened) = est
        .estimate_with_residuals(&data, &|k| pb.inc(k))
        .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    if let Some((row, e)) = results.iter().enumerate().find(|(_, e)| !e.good())
        && results.iter().all(|e| !e.good())
    {
        let why = match e.report.geometry_error {
            Some(g) => g.to_string(),
            None => e.status_name().to_string(),
        };
        return Err(format!(
            "{}:{}: no sample converged; the first failed with: {why}; fix: check that the start pose (cmd_* columns, else the robot's home) and the measurements belong to this robot",
            a.data,
            data.line(row)
        ));
    }
    if let Some(path) = &a.output {
        let labels: Vec<String> = est
            .channels()
            .specs
            .iter()
            .map(|s| s.channel.label())
            .collect();
        let diag = a
            .diagnostics
            .then_some((labels.as_slice(), whitened.as_slice()));
        outputs.stage_with(path, |w| write_poses(w, &data, &results, diag))?;
    }
    outputs.commit()?;
    let s = Summary::of(&results);
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&s).expect("json"));
    } else {
        print_summary(&s)?;
        let weighs_tensions = est.channels().specs.iter().any(|s| s.error.needs_aux());
        if slack || s.slack_tension_samples > 0 {
            let what = match (slack, weighs_tensions) {
                (true, true) => {
                    "no stretch, sag or creep correction there, and the channels reading that tension had weight zero"
                }
                (true, false) => "no stretch, sag or creep correction there",
                _ => "the channels reading that tension had weight zero",
            };
            outln!(
                "samples with a missing, slack or negative tension ({what}): {}",
                s.slack_tension_samples
            );
        }
    }
    Ok(())
}

/// Prints a summary as text: positions in cm and angles in degrees, as the
/// reproductions print them (files stay in SI units).
pub fn print_summary(s: &Summary) -> Result<(), String> {
    outln!("samples: {}", s.samples);
    outln!("converged: {:.2} %", 100.0 * s.converged);
    if !s.failures.is_empty() {
        let f: Vec<String> = s.failures.iter().map(|(k, v)| format!("{k} {v}")).collect();
        outln!("failed: {}", f.join(", "));
    }
    if s.implausible_samples > 0 {
        outln!(
            "not good estimates although the solve converged: {} (outside_frame: the pose lies outside the robot's frame; impossible_reading: a cable length of 0 m or less; docs/estimation.md, \"Implausible estimates\")",
            s.implausible_samples
        );
    }
    if let Some(n) = s.poorly_determined_samples {
        let w: Vec<String> = s.weakest.iter().map(|(k, v)| format!("{k} {v}")).collect();
        outln!(
            "poorly determined (a standard deviation above 1 cm or 1 deg): {n}{}",
            if w.is_empty() {
                String::new()
            } else {
                format!(" (weakest coordinate: {})", w.join(", "))
            }
        );
    }
    match (s.pos_err_mean, s.pos_err_max, s.ori_err_mean, s.ori_err_max) {
        (Some(pm), Some(px), Some(om), Some(ox)) => {
            let over = if s.gt_samples < s.samples {
                format!(" (over the {} samples with gt_*)", s.gt_samples)
            } else {
                String::new()
            };
            outln!(
                "position error: mean {:.4} cm, max {:.4} cm{over}",
                pm * 100.0,
                px * 100.0
            );
            outln!(
                "orientation error: mean {:.4} deg, max {:.4} deg{over}",
                om.to_degrees(),
                ox.to_degrees()
            );
        }
        _ => outln!("position/orientation error: no row has a complete gt_* pose, not computed"),
    }
    outln!("iterations: mean {:.3}, max {}", s.iter_mean, s.iter_max);
    outln!(
        "solve time: mean {:.2} us, max {:.2} us",
        s.time_mean_us,
        s.time_max_us
    );
    Ok(())
}

/// The diagnostics columns' channel labels and whitened residuals (row-major).
type DiagColumns<'a> = Option<(&'a [String], &'a [f64])>;

fn write_poses(
    f: &mut impl Write,
    data: &Dataset,
    est: &[SampleEstimate],
    diag: DiagColumns<'_>,
) -> std::io::Result<()> {
    write!(
        f,
        "t,x,y,z,roll,pitch,yaw,status,iterations,time_us,initial_cost,final_cost,pos_err,ori_err"
    )?;
    if let Some((labels, _)) = diag {
        write!(
            f,
            ",sigma_x,sigma_y,sigma_z,sigma_roll,sigma_pitch,sigma_yaw,rank,weakness,weakest,poorly_determined,chi2"
        )?;
        for l in labels {
            write!(f, ",r_{l}")?;
        }
    }
    writeln!(f)?;
    let tcol = data.signal(Signal::Time).expect("t is required");
    for (row, e) in est.iter().enumerate() {
        let p = &e.report.pose;
        // Empty cells for values a failed solve could not compute: never `NaN`.
        let num = |v: f64, prec: usize| {
            if v.is_finite() {
                format!("{v:.prec$e}")
            } else {
                String::new()
            }
        };
        let opt = |v: Option<f64>| v.map(|x| num(x, 9)).unwrap_or_default();
        write!(
            f,
            "{},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{},{},{:.3},{},{},{},{}",
            data.value(row, tcol),
            p[0],
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            e.status_name(),
            e.report.iterations,
            e.time_ns as f64 / 1e3,
            num(e.report.initial_cost, 6),
            num(e.report.final_cost, 6),
            opt(e.position_error),
            opt(e.orientation_error),
        )?;
        if let Some((labels, whitened)) = diag {
            match &e.diagnostics {
                Some(d) => {
                    for k in 0..6 {
                        write!(f, ",{}", opt(d.sigma.map(|s| s[k])))?;
                    }
                    write!(
                        f,
                        ",{},{},{},{},{}",
                        d.rank,
                        num(d.weakness, 6),
                        COORDINATE_NAMES[d.weakest],
                        u8::from(d.poorly_determined),
                        num(d.chi2, 6)
                    )?;
                }
                None => write!(f, ",,,,,,,,,,,")?,
            }
            let m = labels.len();
            for v in whitened.get(row * m..(row + 1) * m).unwrap_or(&[]) {
                write!(f, ",{}", num(*v, 6))?;
            }
        }
        writeln!(f)?;
    }
    f.flush()
}
