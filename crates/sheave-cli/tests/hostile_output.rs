//! Hostile outputs (docs/cli.md, "Outputs"): standard output on a full device, an
//! output path that is an input (also through a symlink or `./` spelling), two
//! outputs on one path, an existing file without `--force`, an output on a full
//! device or in a directory that cannot exist. Each is one error line, exit code 2,
//! no panic, and no output file (or temporary) left behind.

mod common;
use common::*;

use std::path::Path;
use std::process::{Output, Stdio};
use std::sync::OnceLock;

/// Runs with stdout = /dev/full.
fn to_full(args: &[&str]) -> Output {
    let full = std::fs::File::options()
        .write(true)
        .open("/dev/full")
        .unwrap();
    run_to(args, Stdio::from(full))
}

/// Refused with one error line (what the command printed before the refused write
/// may stand on stdout).
fn fails(args: &[&str]) -> String {
    one_error(&run(args), args)
}

/// Each case is refused with an error line containing its needle.
fn refused_with(cases: &[(Vec<String>, &str)]) {
    for (args, needle) in cases {
        let err = fails(&strs(args));
        assert!(err.contains(needle), "sheave {args:?}: {err}");
    }
}

/// Owned command-line words.
fn words(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| a.to_string()).collect()
}

/// A small simulated IRMA4U log with ground truth, made once.
fn dataset() -> &'static str {
    static DATA: OnceLock<String> = OnceLock::new();
    DATA.get_or_init(|| {
        let d = fresh_dir("data");
        let data = arg(&d.join("scan.csv"));
        ok(&[
            "simulate",
            "--robot",
            &repo("robots/irma4u.toml"),
            "--scenario",
            &repo("models/scenarios/irma4u-noise.toml"),
            "--trajectory",
            &repo("models/trajectories/irma4u-scan.toml"),
            "--samples",
            "400",
            "-o",
            &data,
        ]);
        data
    })
}

fn robot() -> String {
    repo("robots/irma4u.toml")
}

/// The files of `d`, sorted, temporaries included.
fn listing(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

// ---- standard output on a full device ---------------------------------------------

#[test]
fn every_command_to_a_full_stdout() {
    let d = fresh_dir("full-stdout");
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let (sc, tr) = (
        repo("models/scenarios/irma4u-noise.toml"),
        repo("models/trajectories/irma4u-scan.toml"),
    );
    let (models, x) = (arg(&d.join("models")), arg(&d.join("x.csv")));
    let data = dataset();
    // What each command prints (a summary, "wrote ...", JSON) cannot be written.
    let cases: Vec<Vec<&str>> = vec![
        vec!["check", &r],
        vec![
            "estimate", "--robot", &r, "--errors", &m, "--data", data, "--json",
        ],
        vec!["fit-errors", "--robot", &r, "--data", data, "-o", &models],
        vec![
            "simulate",
            "--robot",
            &r,
            "--scenario",
            &sc,
            "--trajectory",
            &tr,
            "--samples",
            "50",
            "-o",
            &x,
        ],
        vec!["diagnose", "--robot", &r, "--data", data],
        vec!["diagnose", "--robot", &r, "--data", data, "--json"],
    ];
    for args in &cases {
        let err = one_error(&to_full(args), args);
        assert!(err.contains("standard output"), "{args:?}: {err}");
        assert!(err.contains("No space left on device"), "{args:?}: {err}");
    }
}

// ---- output files: diagnose -------------------------------------------------------

#[test]
fn diagnose_never_writes_over_an_input() {
    let d = fresh_dir("diag-input");
    let data = d.join("log.csv");
    std::fs::copy(dataset(), &data).unwrap();
    let before = std::fs::read(&data).unwrap();
    std::os::unix::fs::symlink(&data, d.join("link.csv")).unwrap();
    let r = robot();
    let dot = format!("{}/./log.csv", d.display());
    let link = arg(&d.join("link.csv"));
    let mut cases = Vec::new();
    for out in [arg(&data), dot, link.clone()] {
        for flag in ["-o", "--errors-out"] {
            cases.push((
                words(&[
                    "diagnose", "--robot", &r, "--data", &link, flag, &out, "--force",
                ]),
                "also an input",
            ));
        }
    }
    // The robot file is an input too.
    let data_arg = arg(&data);
    cases.push((
        words(&[
            "diagnose", "--robot", &r, "--data", &data_arg, "-o", &r, "--force",
        ]),
        "also an input",
    ));
    refused_with(&cases);
    assert_eq!(std::fs::read(&data).unwrap(), before);
    assert_eq!(listing(&d), ["link.csv", "log.csv"]);
}

#[test]
fn diagnose_refuses_one_path_for_two_outputs() {
    let d = fresh_dir("diag-two");
    let a = arg(&d.join("found.toml"));
    let b = format!("{}/./found.toml", d.display());
    let err = fails(&strs(&diagnose_args(&["-o", &a, "--errors-out", &b])));
    assert!(err.contains("two outputs"), "{err}");
    assert!(listing(&d).is_empty());
}

#[test]
fn diagnose_replaces_an_existing_output_only_with_force() {
    let d = fresh_dir("diag-force");
    let found = d.join("found.toml");
    std::fs::write(&found, "keep me\n").unwrap();
    let err = fails(&strs(&diagnose_args(&["-o", &arg(&found)])));
    assert!(err.contains("--force"), "{err}");
    assert!(err.contains("found.toml"), "{err}");
    assert_eq!(std::fs::read_to_string(&found).unwrap(), "keep me\n");
    // A report over an existing report needs --force too.
    let rep = d.join("report");
    std::fs::create_dir(&rep).unwrap();
    std::fs::write(rep.join("report.md"), "old\n").unwrap();
    let err = fails(&strs(&diagnose_args(&["--report", &arg(&rep)])));
    assert!(err.contains("--force"), "{err}");
    assert_eq!(listing(&rep), ["report.md"]);
    // With --force both are replaced, and nothing else is left in the folder.
    ok(&strs(&diagnose_args(&[
        "-o",
        &arg(&found),
        "--report",
        &arg(&rep),
        "--force",
    ])));
    assert!(
        std::fs::read_to_string(&found)
            .unwrap()
            .contains("sheave diagnose")
    );
    assert!(std::fs::read_to_string(rep.join("report.md")).unwrap() != "old\n");
    assert_eq!(listing(&d), ["found.toml", "report"]);
    assert!(listing(&rep).iter().all(|f| !f.ends_with(".tmp")));
}

#[test]
fn diagnose_on_a_full_device_writes_no_output_at_all() {
    let d = fresh_dir("diag-device");
    let found = arg(&d.join("found.toml"));
    let rep = arg(&d.join("report"));
    let err = fails(&strs(&diagnose_args(&[
        "-o",
        &found,
        "--report",
        &rep,
        "--errors-out",
        "/dev/full",
    ])));
    assert!(err.contains("/dev/full"), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    // Neither the effects file nor a report file exists, and no temporary is left.
    assert!(!Path::new(&found).exists());
    let left: Vec<String> = listing(&d)
        .into_iter()
        .chain(if Path::new(&rep).exists() {
            listing(Path::new(&rep))
        } else {
            vec![]
        })
        .filter(|f| f != "report")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    // /dev/full is still the device.
    assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
}

#[test]
fn diagnose_into_a_directory_that_cannot_exist() {
    let d = fresh_dir("diag-nodir");
    let r = robot();
    let file = d.join("plain");
    std::fs::write(&file, "x").unwrap();
    for out in [
        arg(&d.join("missing/found.toml")),
        arg(&file.join("found.toml")),
        arg(&d),
    ] {
        let err = fails(&["diagnose", "--robot", &r, "--data", dataset(), "-o", &out]);
        assert!(err.contains(&out), "{err}");
    }
    let err = fails(&strs(&diagnose_args(&["--report", &arg(&file)])));
    assert!(err.contains("not a directory"), "{err}");
    assert_eq!(listing(&d), ["plain"]);
}

#[test]
fn diagnose_writes_to_a_device_directly() {
    ok(&strs(&diagnose_args(&["-o", "/dev/null"])));
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
}

// ---- output files: the other commands ---------------------------------------------

#[test]
fn estimate_never_writes_over_an_input() {
    let d = fresh_dir("est-input");
    let data = d.join("log.csv");
    std::fs::copy(dataset(), &data).unwrap();
    let before = std::fs::read(&data).unwrap();
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let data_arg = arg(&data);
    let dot = format!("{}/./log.csv", d.display());
    let cases: Vec<(Vec<String>, &str)> = [arg(&data), dot, r.clone(), m.clone()]
        .iter()
        .map(|out| {
            let args = [
                "estimate", "--robot", &r, "--errors", &m, "--data", &data_arg, "-o", out,
                "--force",
            ];
            (words(&args), "also an input")
        })
        .collect();
    refused_with(&cases);
    assert_eq!(std::fs::read(&data).unwrap(), before);
    assert_eq!(listing(&d), ["log.csv"]);
}

#[test]
fn estimate_replaces_an_existing_output_only_with_force() {
    let d = fresh_dir("est-force");
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let poses = d.join("poses.csv");
    std::fs::write(&poses, "keep me\n").unwrap();
    let args = [
        "estimate",
        "--robot",
        &r,
        "--errors",
        &m,
        "--data",
        dataset(),
        "-o",
        &arg(&poses),
    ];
    let err = fails(&args);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&poses).unwrap(), "keep me\n");
    let mut forced = args.to_vec();
    forced.push("--force");
    ok(&forced);
    assert!(
        std::fs::read_to_string(&poses)
            .unwrap()
            .starts_with("t,x,y,z")
    );
    assert_eq!(listing(&d), ["poses.csv"]);
}

#[test]
fn estimate_to_a_full_device() {
    let err = fails(&strs(&estimate_args(&["-o", "/dev/full"])));
    assert!(err.contains("No space left on device"), "{err}");
}

/// `sheave diagnose` of the IRMA4U log, then `extra`.
fn diagnose_args(extra: &[&str]) -> Vec<String> {
    let mut v = words(&["diagnose", "--robot", &robot(), "--data", dataset()]);
    v.extend(words(extra));
    v
}

/// `sheave estimate` of the IRMA4U log with constant error models, then `extra`.
fn estimate_args(extra: &[&str]) -> Vec<String> {
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let mut v = words(&[
        "estimate",
        "--robot",
        &r,
        "--errors",
        &m,
        "--data",
        dataset(),
    ]);
    v.extend(words(extra));
    v
}

fn simulate_args<'a>(o: &'a str, extra: &[&'a str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "simulate",
        "--robot",
        &robot(),
        "--scenario",
        &repo("models/scenarios/irma4u-noise.toml"),
        "--trajectory",
        &repo("models/trajectories/irma4u-scan.toml"),
        "--samples",
        "50",
        "-o",
        o,
    ]
    .iter()
    .map(|a| a.to_string())
    .collect();
    v.extend(extra.iter().map(|a| a.to_string()));
    v
}

#[test]
fn simulate_truth_on_a_full_device_writes_no_dataset() {
    let d = fresh_dir("sim-truth-full");
    let o = arg(&d.join("x.csv"));
    let args = simulate_args(&o, &["--truth", "/dev/full"]);
    let err = fails(&strs(&args));
    assert!(err.contains("/dev/full"), "{err}");
    assert!(listing(&d).is_empty(), "left behind: {:?}", listing(&d));
}

#[test]
fn simulate_refuses_one_path_for_dataset_and_truth_and_inputs() {
    let d = fresh_dir("sim-same");
    let o = arg(&d.join("x.csv"));
    let dot = format!("{}/./x.csv", d.display());
    let sc = repo("models/scenarios/irma4u-noise.toml");
    refused_with(&[
        (simulate_args(&o, &["--truth", &dot]), "two outputs"),
        (simulate_args(&sc, &["--force"]), "also an input"),
        (
            simulate_args(&o, &["--truth", &robot(), "--force"]),
            "also an input",
        ),
    ]);
    assert!(listing(&d).is_empty());
}

#[test]
fn simulate_replaces_an_existing_dataset_only_with_force() {
    let d = fresh_dir("sim-force");
    let o = d.join("x.csv");
    std::fs::write(&o, "keep me\n").unwrap();
    let err = fails(&strs(&simulate_args(&arg(&o), &[])));
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&o).unwrap(), "keep me\n");
    ok(&strs(&simulate_args(&arg(&o), &["--force"])));
    assert!(std::fs::read_to_string(&o).unwrap().starts_with('t'));
    assert_eq!(listing(&d), ["x.csv"]);
}

#[test]
fn fit_errors_replaces_model_files_only_with_force() {
    let d = fresh_dir("fit-force");
    let r = robot();
    let out = d.join("models");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("linear.toml"), "keep me\n").unwrap();
    let args = [
        "fit-errors",
        "--robot",
        &r,
        "--data",
        dataset(),
        "-o",
        &arg(&out),
        "--plots",
    ];
    let err = fails(&args);
    assert!(
        err.contains("linear.toml") && err.contains("--force"),
        "{err}"
    );
    // Refused before anything was written.
    assert_eq!(listing(&out), ["linear.toml"]);
    assert_eq!(
        std::fs::read_to_string(out.join("linear.toml")).unwrap(),
        "keep me\n"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    ok(&forced);
    assert!(std::fs::read_to_string(out.join("linear.toml")).unwrap() != "keep me\n");
    assert!(listing(&out).iter().all(|f| !f.ends_with(".tmp")));
}

#[test]
fn fit_errors_never_writes_into_an_input_or_a_file() {
    let d = fresh_dir("fit-input");
    let r = robot();
    let file = d.join("plain");
    std::fs::write(&file, "x").unwrap();
    let err = fails(&[
        "fit-errors",
        "--robot",
        &r,
        "--data",
        dataset(),
        "-o",
        &arg(&file),
    ]);
    assert!(err.contains("not a directory"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}
