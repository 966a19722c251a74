//! Why an estimate is off, real logs, error-model sanity, hostile datasets and
//! `fit-errors` output (docs/estimation.md, docs/error-models.md, docs/datasets.md):
//! each test runs the CLI as a user would and asserts what the user sees.

mod common;
use common::*;

use std::process::Output;
use std::sync::OnceLock;

/// A simulated 3442-sample IRMA4U scan with the tension-aware paper's noise (the
/// length of the lab's free-swing log), written once per test run.
fn scan() -> &'static str {
    static SCAN: OnceLock<String> = OnceLock::new();
    SCAN.get_or_init(|| {
        let d = tmpdir("scan");
        let data = d.join("scan.csv").display().to_string();
        simulate_irma4u_scan(&data, 3442, 11, None);
        data
    })
}

/// The scan with `edit(header, cells)` applied to every row index in `rows` (1-based
/// data rows), written to `name`.
fn edited(name: &str, rows: &[usize], edit: impl Fn(&[&str], &mut Vec<String>)) -> String {
    let text = std::fs::read_to_string(scan()).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<String> = lines[0].split(',').map(str::to_string).collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    for &r in rows {
        let mut cells: Vec<String> = lines[r].split(',').map(str::to_string).collect();
        edit(&h, &mut cells);
        lines[r] = cells.join(",");
    }
    let p = tmpdir("edited").join(name).display().to_string();
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    p
}

fn set(h: &[&str], cells: &mut [String], col: &str, v: &str) {
    let k = h.iter().position(|c| *c == col).unwrap();
    cells[k] = v.to_string();
}

fn estimate(models: &str, data: &str, extra: &[&str]) -> Output {
    let robot = repo("robots/irma4u.toml");
    let mut args = vec![
        "estimate", "--robot", &robot, "--errors", models, "--data", data,
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn write(name: &str, text: &str) -> String {
    let p = tmpdir("files").join(name).display().to_string();
    std::fs::write(&p, text).unwrap();
    p
}

// ---------------------------------------------------------------- diagnostics

#[test]
fn diagnostics_columns_are_opt_in_and_count_poorly_determined_samples() {
    let d = tmpdir("diag");
    let plain = d.join("plain.csv").display().to_string();
    let diag = d.join("diag.csv").display().to_string();
    let models = repo("models/irma4u-inverse.toml");
    let out = estimate(&models, scan(), &["-o", &plain]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(!text.contains("poorly determined"), "{text}");
    let header = std::fs::read_to_string(&plain).unwrap();
    assert_eq!(
        header.lines().next().unwrap(),
        "t,x,y,z,roll,pitch,yaw,status,iterations,time_us,initial_cost,final_cost,pos_err,ori_err",
        "the default columns are unchanged"
    );
    let out = estimate(&models, scan(), &["-o", &diag, "--diagnostics"]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{text}");
    assert!(text.contains("poorly determined"), "{text}");
    let csv = std::fs::read_to_string(&diag).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "sigma_x",
        "sigma_yaw",
        "rank",
        "weakness",
        "weakest",
        "poorly_determined",
        "chi2",
        "r_l_1",
        "r_sigma_4",
        "r_yaw",
    ] {
        assert!(head.contains(&c), "column {c} in {head:?}");
    }
    let col = |n: &str| head.iter().position(|c| *c == n).unwrap();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(row.len(), head.len());
    let sx: f64 = row[col("sigma_x")].parse().unwrap();
    let syaw: f64 = row[col("sigma_yaw")].parse().unwrap();
    // Millimetre lengths and sub-degree AHRS angles: sigmas of mm and mrad.
    assert!(sx > 1e-5 && sx < 1e-2, "sigma_x = {sx}");
    assert!(syaw > 1e-5 && syaw < 0.05, "sigma_yaw = {syaw}");
    assert_eq!(row[col("rank")], "6");
    assert!(!csv.contains("NaN") && !csv.contains("inf"));

    // Without the AHRS and swivel angles, IRMA4U's four lengths and roll and pitch
    // leave yaw barely observable: the summary says so and names it.
    let weak = write(
        "weak-yaw.toml",
        &(1..=4)
            .map(|c| format!("[[channel]]\nmeasure = {{ type = \"cable_length\", cable = {c} }}\nerror = {{ type = \"constant\", std = 5e-3 }}\n"))
            .chain(["ahrs_roll", "ahrs_pitch"].map(|a| format!("[[channel]]\nmeasure = {{ type = \"{a}\" }}\nerror = {{ type = \"constant\", std = 5e-3 }}\n")))
            .collect::<String>(),
    );
    let out = estimate(&weak, scan(), &["--diagnostics", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let poor = v["poorly_determined_samples"].as_u64().unwrap();
    assert!(poor > 0, "{v}");
    assert!(v["weakest"].as_object().unwrap().contains_key("yaw"), "{v}");
}

// ---------------------------------------------------------------- real logs

#[test]
fn negative_and_missing_tensions_are_estimated_and_counted() {
    // Every 97th sample: tau_3 = -0.59 N, every 101st: tau_1 empty (the lab's log).
    let neg: Vec<usize> = (1..=3442).step_by(97).collect();
    let miss: Vec<usize> = (50..=3442).step_by(101).collect();
    let data = edited("negative-tension.csv", &neg, |h, c| {
        set(h, c, "tau_3", "-0.59")
    });
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let h: Vec<String> = lines[0].split(',').map(str::to_string).collect();
    let k = h.iter().position(|c| c == "tau_1").unwrap();
    for &r in &miss {
        let mut cells: Vec<String> = lines[r].split(',').map(str::to_string).collect();
        cells[k] = String::new();
        lines[r] = cells.join(",");
    }
    std::fs::write(&data, lines.join("\n") + "\n").unwrap();
    let out = estimate(&repo("models/irma4u-inverse.toml"), &data, &["--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["samples"], 3442);
    assert_eq!(
        v["slack_tension_samples"].as_u64().unwrap() as usize,
        neg.len() + miss.iter().filter(|r| !neg.contains(r)).count(),
        "{v}"
    );
    assert_eq!(v["converged"], 1.0, "{v}");
    // Still refused: a file that is malformed.
    let bad = edited("malformed-tension.csv", &[7], |h, c| {
        set(h, c, "tau_3", "-0.5.9")
    });
    let e = fails(&[
        "estimate",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--errors",
        &repo("models/irma4u-inverse.toml"),
        "--data",
        &bad,
    ]);
    assert!(e.contains(":8 (row 7), column `tau_3`"), "{e}");
}

// ---------------------------------------------------------------- error models

fn load_error(name: &str, model: &str) -> String {
    let p = write(name, model);
    let robot = repo("robots/irma4u.toml");
    fails(&[
        "estimate",
        "--robot",
        &robot,
        "--errors",
        &p,
        "--data",
        scan(),
    ])
}

const L1: &str = "[[channel]]\nmeasure = { type = \"cable_length\", cable = 1 }\n";

fn full_set_with(first_error: &str) -> String {
    let mut s = format!("{L1}error = {first_error}\n");
    for c in 2..=4 {
        s += &format!(
            "[[channel]]\nmeasure = {{ type = \"cable_length\", cable = {c} }}\nerror = {{ type = \"constant\", std = 1e-3 }}\n"
        );
    }
    for c in 1..=4 {
        s += &format!(
            "[[channel]]\nmeasure = {{ type = \"swivel_angle\", cable = {c} }}\nerror = {{ type = \"constant\", std = 5e-3 }}\n"
        );
    }
    s
}

#[test]
fn a_model_negative_in_the_tension_range_needs_an_explicit_floor() {
    // a + b tau = 0 at 24.2 N, inside cable 1's 5 to 500 N.
    let e = load_error(
        "negative.toml",
        &full_set_with("{ type = \"linear\", a = 9.213e-3, b = -3.8e-4 }"),
    );
    assert!(
        e.contains("negative.toml:3:")
            && e.contains("reaches zero at tau = 24.2")
            && e.contains("floor"),
        "{e}"
    );
    // With the floor given it is what the user asked for, and accepted.
    let p = write(
        "floored.toml",
        &full_set_with("{ type = \"linear\", a = 9.213e-3, b = -3.8e-4, floor = 1e-3 }"),
    );
    let out = estimate(&p, scan(), &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn too_few_channels_for_the_pose_are_refused_at_load() {
    let e = load_error(
        "one-channel.toml",
        &format!("{L1}error = {{ type = \"constant\", std = 1e-3 }}\n"),
    );
    assert!(
        e.contains("the 1 channel determines only 1 of the pose's 6 coordinates"),
        "{e}"
    );
}

#[test]
fn absurd_standard_deviations_are_refused_with_the_plausible_range() {
    for std in ["1e200", "1e-160"] {
        let e = load_error(
            &format!("std-{std}.toml"),
            &full_set_with(&format!("{{ type = \"constant\", std = {std} }}")),
        );
        assert!(
            e.contains("outside the plausible range 1e-9 to 1e3"),
            "{std}: {e}"
        );
    }
}

#[test]
fn error_model_key_errors_point_to_the_error_model_page() {
    let e = load_error(
        "bad-key.toml",
        &full_set_with("{ type = \"constant\", st = 1e-3 }"),
    );
    assert!(e.contains("docs/error-models.md"), "{e}");
    assert!(!e.contains("docs/robots.md"), "{e}");
    let e = load_error(
        "extra-key.toml",
        &format!(
            "{}extra = 1\n",
            full_set_with("{ type = \"constant\", std = 1e-3 }")
        ),
    );
    assert!(
        e.contains("docs/error-models.md") && !e.contains("robots.md"),
        "{e}"
    );
}

// ---------------------------------------------------------------- datasets

#[test]
fn impossible_readings_are_not_good_estimates() {
    let models = repo("models/irma4u-constant.toml");
    // One row with l_1 = 0: the solve converges somewhere, but it is not a good
    // estimate.
    let data = edited("l1-zero.csv", &[20], |h, c| set(h, c, "l_1", "0"));
    let out = estimate(&models, &data, &["--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["converged"].as_f64().unwrap() < 1.0, "{v}");
    assert_eq!(v["implausible_samples"], 1, "{v}");
    assert_eq!(v["failures"]["impossible_reading"], 1, "{v}");
    // Rows whose lengths are all 100 m converge 98 m below the floor: outside the
    // frame, not good; a file of only those is refused.
    let rows: Vec<usize> = (1..=20).collect();
    let text = std::fs::read_to_string(edited("far.csv", &rows, |h, c| {
        for k in 0..h.len() {
            if h[k].starts_with("l_") {
                c[k] = "100".into();
            }
        }
    }))
    .unwrap();
    let p = write(
        "far-only.csv",
        &(text.lines().take(21).collect::<Vec<_>>().join("\n") + "\n"),
    );
    let e = fails(&[
        "estimate",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--errors",
        &models,
        "--data",
        &p,
    ]);
    assert!(e.contains("outside_frame"), "{e}");
}

#[test]
fn unknown_columns_are_refused_by_name() {
    let text = std::fs::read_to_string(scan()).unwrap();
    let mut lines: Vec<String> = text.lines().take(30).map(str::to_string).collect();
    lines[0] += ",l_5";
    for l in lines.iter_mut().skip(1) {
        *l += ",1.5";
    }
    let p = write("l5.csv", &(lines.join("\n") + "\n"));
    let e = fails(&[
        "estimate",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--errors",
        &repo("models/irma4u-constant.toml"),
        "--data",
        &p,
    ]);
    assert!(
        e.contains(":1, column `l_5`") && e.contains("not a dataset column"),
        "{e}"
    );
}

const HEAD: &str =
    "t,l_1,l_2,l_3,l_4,sigma_1,sigma_2,sigma_3,sigma_4,tau_1,tau_2,tau_3,tau_4,roll,pitch,yaw";
const ROW: &str = "0,1.7997,1.8002,1.8002,1.7997,0.8375,-0.8375,0.8375,-0.8375,60,60,60,60,0,0,0";

fn csv_error(name: &str, text: &str) -> String {
    let p = write(name, text);
    fails(&[
        "estimate",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--errors",
        &repo("models/irma4u-constant.toml"),
        "--data",
        &p,
    ])
}

#[test]
fn csv_messages_are_short_named_and_located() {
    // A 10 MB cell is echoed truncated.
    let big = "7".repeat(5) + &"x".repeat(10_000_000);
    let e = csv_error(
        "big-cell.csv",
        &format!("{HEAD}\n{}\n", ROW.replacen("1.8002", &big, 1)),
    );
    assert!(e.len() < 400, "{} bytes", e.len());
    assert!(
        e.contains("(10000005 bytes)") && e.contains("column `l_2`"),
        "{e}"
    );
    // An unterminated quote says so, with its row.
    let e = csv_error(
        "quote.csv",
        &format!(
            "{HEAD}\n{ROW}\n{}\n{ROW}\n",
            ROW.replacen("1.8002", "\"1.8002", 1)
        ),
    );
    assert!(
        e.contains("unterminated quote") && e.contains(":3 (row 2)"),
        "{e}"
    );
    // After a quoted cell holding a newline, lines and rows differ: both are right.
    let e = csv_error(
        "newline.csv",
        &format!(
            "{HEAD}\n{}\n{}\n",
            ROW.replacen("1.8002", "\"1.8002\n\"", 1),
            ROW.replacen("0,1.7997", "0.1,abc", 1)
        ),
    );
    assert!(e.contains(":4 (row 2), column `l_1`"), "{e}");
}

// ---------------------------------------------------------------- fit-errors

#[test]
fn fit_errors_writes_valid_files_for_any_path_and_robot_name() {
    let d = tmpdir("fit-quotes");
    let weird = d.join("we\"ird\\dir\nx");
    std::fs::create_dir_all(&weird).unwrap();
    let data = weird.join("scan.csv");
    std::fs::copy(scan(), &data).unwrap();
    let robot_text = std::fs::read_to_string(repo("robots/irma4u.toml")).unwrap();
    let robot = d.join("robot.toml");
    let renamed: String = robot_text
        .lines()
        .map(|l| {
            if l.starts_with("name = ") {
                "name = \"ir\\\"ma\"".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&robot, renamed).unwrap();
    let out_dir = d.join("out");
    let text = ok(&[
        "fit-errors",
        "--robot",
        robot.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--plots",
    ]);
    let plots = out_dir.join("plots");
    assert!(
        text.contains(&format!("(plots in {})", plots.display())),
        "{text}"
    );
    assert!(plots.join("l_1.svg").exists());
    for kind in ["constant", "linear", "inverse", "polynomial"] {
        let model = out_dir.join(format!("{kind}.toml"));
        // The file parses (and names the robot, quote and all).
        ok(&[
            "estimate",
            "--robot",
            robot.to_str().unwrap(),
            "--errors",
            model.to_str().unwrap(),
            "--data",
            scan(),
        ]);
    }
}

#[test]
fn fit_errors_refuses_a_non_finite_fit_with_its_row() {
    let data = edited("gt-huge.csv", &[40], |h, c| set(h, c, "gt_x", "1e300"));
    let d = tmpdir("fit-huge");
    let e = fails(&[
        "fit-errors",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--data",
        &data,
        "-o",
        d.join("out").to_str().unwrap(),
        "--plots",
    ]);
    assert!(e.contains(":41 (row 40)") && e.contains("gt_*"), "{e}");
    assert!(!d.join("out").join("constant.toml").exists());
}

#[test]
fn fit_errors_omits_the_swivel_table_of_a_robot_without_swivels() {
    // RoboCrane (point anchors): a dataset of lengths with tension-dependent noise
    // around poses near home, made from the model itself.
    let robot = sheave_model::Robot::load(repo("robots/robocrane.toml")).unwrap();
    let mut csv = String::from("t");
    for i in 1..=6 {
        csv += &format!(",l_{i}");
    }
    for i in 1..=6 {
        csv += &format!(",tau_{i}");
    }
    csv += ",gt_x,gt_y,gt_z,gt_roll,gt_pitch,gt_yaw\n";
    for k in 0..600 {
        let s = k as f64;
        let pose = sheave_model::Pose::new(
            0.1 * (s * 0.01).sin(),
            0.1 * (s * 0.013).cos(),
            1.5,
            0.0,
            0.0,
            0.02 * (s * 0.007).sin(),
        );
        let l = robot.cable_lengths(&pose).unwrap();
        csv += &format!("{}", s * 0.01);
        let taus: Vec<f64> = (0..6)
            .map(|i| 20.0 + 100.0 * ((s * 0.37 + i as f64) % 1.0))
            .collect();
        for (i, li) in l.iter().enumerate() {
            // Deterministic "noise" that shrinks with tension.
            let e = (0.2 / taus[i]) * ((s * 1.7 + i as f64).sin());
            csv += &format!(",{}", li + e);
        }
        for t in &taus {
            csv += &format!(",{t}");
        }
        csv += &format!(
            ",{},{},{},{},{},{}\n",
            pose.position.x,
            pose.position.y,
            pose.position.z,
            0.0,
            0.0,
            0.02 * (s * 0.007).sin()
        );
    }
    let data = write("robocrane.csv", &csv);
    let d = tmpdir("fit-crane");
    let text = ok(&[
        "fit-errors",
        "--robot",
        &repo("robots/robocrane.toml"),
        "--data",
        &data,
        "-o",
        d.join("out").to_str().unwrap(),
    ]);
    assert!(text.contains("Cable-length error models"), "{text}");
    assert!(!text.contains("Swivel-angle"), "{text}");
}

// ---------------------------------------------------------------- printing

#[test]
fn summaries_print_centimetres_and_degrees() {
    let text = ok(&[
        "estimate",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--errors",
        &repo("models/irma4u-constant.toml"),
        "--data",
        scan(),
    ]);
    let pos = text
        .lines()
        .find(|l| l.starts_with("position error"))
        .unwrap();
    let ori = text
        .lines()
        .find(|l| l.starts_with("orientation error"))
        .unwrap();
    assert!(pos.contains(" cm") && !pos.contains(" m,"), "{pos}");
    assert!(ori.contains(" deg") && !ori.contains("rad"), "{ori}");
}
