//! `sheave diagnose --robot R --data TRAIN.csv [--holdout TEST.csv] [--errors M]
//! [--effects-library all|LIST] [--json] [-o FITTED.toml] [--report DIR]`: the
//! sim-to-real gap diagnosis (`docs/diagnosis.md`).

use sheave_diagnose::{Options, diagnose};
use sheave_estimate::Dataset;
use sheave_model::Robot;
use std::io::IsTerminal;

/// Arguments of `sheave diagnose`.
#[derive(clap::Args, Debug)]
pub struct DiagnoseArgs {
    /// Robot description (TOML): the nominal model.
    #[arg(long)]
    pub robot: String,
    /// The log (CSV, docs/datasets.md) with ground truth `gt_*`.
    #[arg(long)]
    pub data: String,
    /// Held-out log with the same columns (default: every third segment of `--data`).
    #[arg(long)]
    pub holdout: Option<String>,
    /// Error-model file for the pose-error comparison (default: constant models at
    /// the floors the diagnosis estimates).
    #[arg(long)]
    pub errors: Option<String>,
    /// Effect types to try: `all`, or a comma-separated list of type tags.
    #[arg(long, default_value = "all")]
    pub effects_library: String,
    /// At most this many effects.
    #[arg(long, default_value_t = 3)]
    pub max_effects: usize,
    /// Print one JSON object (the contract of docs/diagnosis.md).
    #[arg(long)]
    pub json: bool,
    /// Write the found effects as an effects file (loads in `simulate --scenario`
    /// and `estimate --effects`).
    #[arg(short = 'o', long = "output")]
    pub output: Option<String>,
    /// Write a report (Markdown and SVG) into this directory.
    #[arg(long)]
    pub report: Option<String>,
    /// Write constant error models at the estimated floors (an error-model file for
    /// `estimate --errors`): what the noise-like effects come out as.
    #[arg(long)]
    pub errors_out: Option<String>,
}

/// Runs the subcommand.
pub fn run(a: &DiagnoseArgs) -> Result<(), String> {
    let mut outputs = crate::io::Outputs::new();
    outputs.input(&a.robot).input(&a.data);
    for p in a.holdout.iter().chain(&a.errors) {
        outputs.input(p);
    }
    for p in a.output.iter().chain(&a.errors_out) {
        outputs.output(p)?;
    }
    if let Some(dir) = &a.report {
        outputs.dir(dir)?;
    }
    let robot = Robot::load(&a.robot).map_err(|e| e.to_string())?;
    let data = Dataset::load(&a.data).map_err(|e| e.to_string())?;
    let holdout = match &a.holdout {
        Some(p) => Some(Dataset::load(p).map_err(|e| e.to_string())?),
        None => None,
    };
    let library = if a.effects_library.trim() == "all" {
        None
    } else {
        let list: Vec<String> = a
            .effects_library
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        if let Some(bad) = list
            .iter()
            .find(|t| !sheave_effects::TAGS.contains(&t.as_str()))
        {
            return Err(format!(
                "--effects-library: `{bad}` is not an effect type; fix: give `all` or types from: {}",
                sheave_effects::TAGS.join(", ")
            ));
        }
        Some(list)
    };
    let opts = Options {
        library,
        max_effects: a.max_effects.min(6),
        errors: a.errors.clone(),
        ..Options::default()
    };
    let tty = std::io::stderr().is_terminal() && !a.json;
    let progress = |stage: &str| {
        if tty {
            eprintln!("diagnose: {stage} ...");
        }
    };
    let out = diagnose(&robot, data, holdout, &opts, &progress).map_err(|e| e.to_string())?;
    let d = &out.diagnosis;
    if let Some(path) = &a.output {
        let text = toml::to_string(&out.scenario).map_err(|e| {
            format!("{path}: cannot serialise the effects: {e}; fix: report this as a bug")
        })?;
        let header = "# Effects found by `sheave diagnose` (docs/diagnosis.md). Loads in\n# `sheave simulate --scenario` and `sheave estimate --effects`.\n";
        outputs.stage(path, format!("{header}{text}"))?;
    }
    if let Some(path) = &a.errors_out {
        let set =
            sheave_diagnose::diagnose::floor_models(&robot, &d.floor).map_err(|e| e.to_string())?;
        let text = set
            .to_toml(
                robot.name(),
                &format!(
                    "constant error models at the noise floors sheave diagnose estimated from {}",
                    a.data
                ),
            )
            .map_err(|e| e.inside(path).with_hint("report this as a bug").to_string())?;
        outputs.stage(path, text)?;
    }
    if let Some(dir) = &a.report {
        let title = format!("Diagnosis of {}", a.data);
        for (name, text) in sheave_diagnose::report::report_files(d, &title) {
            outputs.stage(std::path::Path::new(dir).join(name), text)?;
        }
    }
    outputs.commit()?;
    if a.json {
        let text = serde_json::to_string_pretty(d).map_err(|e| {
            format!("cannot serialise the diagnosis: {e}; fix: report this as a bug")
        })?;
        outln!("{text}");
        return Ok(());
    }
    let top: Vec<String> = {
        let mut v: Vec<(&String, f64)> = d
            .gap
            .channels
            .iter()
            .map(|(k, g)| (k, g.excess / g.floor))
            .collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v.iter()
            .take(3)
            .filter(|x| x.1 > 0.3)
            .map(|(k, r)| format!("{k} ({r:.1}x its floor)"))
            .collect()
    };
    outln!("verdict: {}", d.verdict.name());
    outln!(
        "where: {}",
        if top.is_empty() {
            "no channel exceeds its noise floor".into()
        } else {
            top.join(", ")
        }
    );
    if d.effects.is_empty() {
        outln!("what: no effect of the library explains it");
    }
    for e in &d.effects {
        let cables = if e.cables.is_empty() {
            String::new()
        } else {
            format!(
                " on cable {}",
                e.cables
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let params: Vec<String> = e
            .parameters
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let amb = if e.ambiguous_with.is_empty() {
            String::new()
        } else {
            format!(
                "; indistinguishable here from: {}",
                e.ambiguous_with
                    .iter()
                    .map(|a| if a.cables.is_empty() {
                        a.kind.clone()
                    } else {
                        format!("{} on cable {:?}", a.kind, a.cables)
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        outln!(
            "what: {}{cables}: {} (gain {:.0} %){amb}",
            e.kind,
            params.join(", "),
            100.0 * e.gain
        );
    }
    let s = &d.shrink;
    outln!(
        "how much (held out): whitened excess {:.3} -> {:.3} ({:.0} % explained); pose error {} -> {}{}",
        s.residual_excess_before,
        s.residual_excess_after,
        100.0 * s.fraction_explained,
        s.pose_err_mean_before
            .map_or("-".into(), |v| format!("{:.3} mm", 1e3 * v)),
        s.pose_err_mean_after
            .map_or("-".into(), |v| format!("{:.3} mm", 1e3 * v)),
        match (s.sim_gap_before, s.sim_gap_after) {
            (Some(b), Some(a)) => format!("; simulator replay {:.3} -> {:.3} mm", 1e3 * b, 1e3 * a),
            _ => String::new(),
        }
    );
    if let Some(u) = &d.unexplained {
        let v: Vec<String> = u
            .iter()
            .take(3)
            .map(|r| {
                format!(
                    "{} ({:.1}x floor{})",
                    r.channel,
                    r.ratio,
                    r.driver
                        .as_ref()
                        .map_or(String::new(), |d| format!(", along {d}"))
                )
            })
            .collect();
        outln!("remaining: {}", v.join("; "));
    }
    Ok(())
}
