//! `sheave diagnose` and the effects-file round trips from the command line: a truth
//! file loads as a scenario and as `estimate --effects`; a diagnosis's `-o` file loads
//! in `simulate --scenario` and `estimate --effects`; the JSON contract's keys; a log
//! with slack and missing tensions runs through; bad input is refused with one line
//! and exit code 2 (`docs/diagnosis.md`, `docs/effects.md`).

mod common;
use common::*;

use std::path::Path;

/// Simulates `samples` of the IRMA4U scan under the noise of `irma4u-noise.toml` plus
/// `extra` effect tables; returns the dataset and truth paths.
fn simulate(d: &Path, name: &str, extra: &str, samples: usize) -> (String, String) {
    let base = std::fs::read_to_string(repo("models/scenarios/irma4u-noise.toml")).unwrap();
    let sc = d.join(format!("{name}.toml"));
    std::fs::write(&sc, format!("{base}\n{extra}")).unwrap();
    let data = d.join(format!("{name}.csv")).display().to_string();
    let truth = d.join(format!("{name}-truth.toml")).display().to_string();
    ok(&[
        "simulate",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--scenario",
        &sc.display().to_string(),
        "--trajectory",
        &repo("models/trajectories/irma4u-scan.toml"),
        "--samples",
        &samples.to_string(),
        "-o",
        &data,
        "--truth",
        &truth,
    ]);
    (data, truth)
}

fn mean_position_error(out: &str) -> f64 {
    let v: serde_json::Value = serde_json::from_str(out).unwrap();
    v["pos_err_mean"].as_f64().unwrap()
}

#[test]
fn truth_and_diagnosis_files_load_in_simulate_and_estimate() {
    let d = tmpdir("roundtrip");
    let (data, truth) = simulate(
        &d,
        "ratio",
        "[[effect]]\ntype = \"transmission_ratio\"\nerrors = [0.0, 0.021, 0.0, 0.0]\n",
        2400,
    );
    let robot = repo("robots/irma4u.toml");
    let errors = repo("models/irma4u-constant.toml");
    let traj = repo("models/trajectories/irma4u-scan.toml");
    // The truth file is an effects file: the estimator loads it ...
    let plain = mean_position_error(&ok(&[
        "estimate",
        "--robot",
        &robot,
        "--errors",
        &errors,
        "--data",
        &data,
        "--json",
        "--no-residual-stop",
    ]));
    let aware = mean_position_error(&ok(&[
        "estimate",
        "--robot",
        &robot,
        "--errors",
        &errors,
        "--data",
        &data,
        "--json",
        "--no-residual-stop",
        "--effects",
        &truth,
    ]));
    assert!(
        aware < 0.2 * plain,
        "truth as effects: {aware} vs plain {plain}"
    );
    // ... and so does the simulator, as a scenario.
    let again = d.join("again.csv").display().to_string();
    ok(&[
        "simulate",
        "--robot",
        &robot,
        "--scenario",
        &truth,
        "--trajectory",
        &traj,
        "--samples",
        "50",
        "-o",
        &again,
    ]);
    // The diagnosis finds the ratio error and writes a file both tools load.
    let found = d.join("found.toml").display().to_string();
    let report = d.join("report").display().to_string();
    let json = ok(&[
        "diagnose", "--robot", &robot, "--data", &data, "--json", "-o", &found, "--report", &report,
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    for key in [
        "verdict",
        "effects",
        "floor",
        "gap",
        "shrink",
        "unexplained",
    ] {
        assert!(v.get(key).is_some(), "JSON lacks `{key}`: {json}");
    }
    for key in [
        "residual_excess_before",
        "residual_excess_after",
        "fraction_explained",
        "pose_err_mean_before",
        "pose_err_mean_after",
        "sim_gap_before",
        "sim_gap_after",
    ] {
        assert!(v["shrink"].get(key).is_some(), "shrink lacks `{key}`");
    }
    assert_eq!(v["verdict"], "explained", "{json}");
    let e = &v["effects"][0];
    assert_eq!(e["type"], "transmission_ratio");
    assert_eq!(e["cables"], serde_json::json!([2]));
    let got = e["parameters"]["errors"][1].as_f64().unwrap();
    let sigma = e["uncertainty"]["errors"][1].as_f64().unwrap();
    assert!(
        (got - 0.021).abs() < 0.002 && sigma > 0.0 && sigma < 0.002,
        "{e}"
    );
    assert!(Path::new(&report).join("report.md").is_file());
    ok(&[
        "simulate",
        "--robot",
        &robot,
        "--scenario",
        &found,
        "--trajectory",
        &traj,
        "--samples",
        "50",
        "-o",
        &again,
        // The first simulation wrote this file: replacing it needs --force.
        "--force",
    ]);
    let fitted = mean_position_error(&ok(&[
        "estimate",
        "--robot",
        &robot,
        "--errors",
        &errors,
        "--data",
        &data,
        "--json",
        "--no-residual-stop",
        "--effects",
        &found,
    ]));
    assert!(
        fitted < 0.2 * plain,
        "found effects: {fitted} vs plain {plain}"
    );
}

#[test]
fn a_log_without_effects_is_none_and_slack_tensions_do_not_abort() {
    let d = tmpdir("none");
    let (data, _) = simulate(&d, "none", "", 1500);
    let robot = repo("robots/irma4u.toml");
    let json = ok(&["diagnose", "--robot", &robot, "--data", &data, "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["verdict"], "none", "{json}");
    assert_eq!(v["effects"], serde_json::json!([]));
    // A real-like log: slack, negative and missing tension cells, estimated with an
    // elastic effect model: the run goes on and counts them.
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let k = header.iter().position(|c| *c == "tau_3").unwrap();
    for (i, line) in lines.iter_mut().enumerate().skip(1).step_by(97) {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        cells[k] = if i % 2 == 0 {
            "-0.59".into()
        } else {
            String::new()
        };
        *line = cells.join(",");
    }
    let slack = d.join("slack.csv").display().to_string();
    std::fs::write(&slack, lines.join("\n") + "\n").unwrap();
    let fx = d.join("elastic.toml");
    std::fs::write(
        &fx,
        "name = \"e\"\n[[effect]]\ntype = \"elasticity\"\nstiffness = [1e5, 1e5, 1e5, 1e5]\n",
    )
    .unwrap();
    let out = ok(&[
        "estimate",
        "--robot",
        &robot,
        "--errors",
        &repo("models/irma4u-constant.toml"),
        "--data",
        &slack,
        "--effects",
        &fx.display().to_string(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["samples"], 1500);
    assert_eq!(v["slack_tension_samples"], 16, "{out}");
    assert_eq!(v["converged"], 1.0);
}

fn refused(args: &[&str], needle: &str) {
    let out = run(args);
    assert_eq!(out.status.code(), Some(2), "sheave {args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
}

#[test]
fn bad_input_is_refused_with_what_and_why() {
    let d = tmpdir("bad");
    let (data, _) = simulate(&d, "b", "", 300);
    let robot = repo("robots/irma4u.toml");
    // No ground truth.
    let text = std::fs::read_to_string(&data).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&k| !header[k].starts_with("gt_"))
        .collect();
    let strip = |t: &str, cols: &[usize]| -> String {
        t.lines()
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                cols.iter().map(|&k| c[k]).collect::<Vec<_>>().join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    let no_gt = d.join("no-gt.csv").display().to_string();
    std::fs::write(&no_gt, strip(&text, &keep)).unwrap();
    refused(
        &["diagnose", "--robot", &robot, "--data", &no_gt],
        "needs the tracker columns",
    );
    // A held-out file with other columns.
    let keep2: Vec<usize> = (0..header.len()).filter(|&k| header[k] != "yaw").collect();
    let other = d.join("other.csv").display().to_string();
    std::fs::write(&other, strip(&text, &keep2)).unwrap();
    refused(
        &[
            "diagnose",
            "--robot",
            &robot,
            "--data",
            &data,
            "--holdout",
            &other,
        ],
        "only in training: [yaw]",
    );
    refused(
        &[
            "diagnose",
            "--robot",
            &robot,
            "--data",
            &data,
            "--effects-library",
            "magic",
        ],
        "`magic` is not an effect type",
    );
    // A missing channel drops the candidates that need it, and says so.
    let keep3: Vec<usize> = (0..header.len())
        .filter(|&k| !matches!(header[k], "roll" | "pitch" | "yaw"))
        .collect();
    let no_ahrs = d.join("no-ahrs.csv").display().to_string();
    std::fs::write(&no_ahrs, strip(&text, &keep3)).unwrap();
    let json = ok(&["diagnose", "--robot", &robot, "--data", &no_ahrs, "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let dropped = v["dropped_candidates"].to_string();
    assert!(
        dropped.contains("ahrs_bias") && dropped.contains("channel roll"),
        "{dropped}"
    );
}
