//! Hostile outputs (docs/cli.md, "Outputs"): standard output on a full device, an
//! output path that is an input (also through a symlink or `./` spelling), two
//! outputs on one path, an existing file without `--force`, an output on a full
//! device or in a directory that cannot exist. Each is one error line, exit code 2,
//! no panic, and no output file (or temporary) left behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
        .display()
        .to_string()
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheave-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn sheave(args: &[&str], stdout: Stdio) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheave"))
        .args(args)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

/// Runs with stdout = /dev/full.
fn to_full(args: &[&str]) -> Output {
    let full = std::fs::File::options()
        .write(true)
        .open("/dev/full")
        .unwrap();
    sheave(args, Stdio::from(full))
}

/// The command failed with exit code 2 and one error line; returns it.
fn one_error(out: &Output, args: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "sheave {args:?}: {err}");
    assert!(!err.contains("panicked"), "sheave {args:?} panicked: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    err
}

fn fails(args: &[&str]) -> String {
    let out = sheave(args, Stdio::piped());
    one_error(&out, args)
}

fn ok(args: &[&str]) {
    let out = sheave(args, Stdio::null());
    assert!(
        out.status.success(),
        "sheave {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A small simulated IRMA4U log with ground truth, made once.
fn dataset() -> &'static str {
    static DATA: OnceLock<String> = OnceLock::new();
    DATA.get_or_init(|| {
        let d = tmpdir("data");
        let data = s(&d.join("scan.csv"));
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
fn check_to_a_full_stdout() {
    let args = ["check", &robot()];
    let args: Vec<&str> = args.iter().map(|a| a.as_ref()).collect();
    let err = one_error(&to_full(&args), &args);
    assert!(err.contains("standard output"), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
}

#[test]
fn estimate_json_to_a_full_stdout() {
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let args = [
        "estimate",
        "--robot",
        &r,
        "--errors",
        &m,
        "--data",
        dataset(),
        "--json",
    ];
    let err = one_error(&to_full(&args), &args);
    assert!(err.contains("standard output"), "{err}");
}

#[test]
fn fit_errors_to_a_full_stdout() {
    let d = tmpdir("fit-full");
    let (r, o) = (robot(), s(&d.join("models")));
    let args = ["fit-errors", "--robot", &r, "--data", dataset(), "-o", &o];
    let err = one_error(&to_full(&args), &args);
    assert!(err.contains("standard output"), "{err}");
}

#[test]
fn simulate_to_a_full_stdout() {
    let d = tmpdir("sim-full");
    let o = s(&d.join("x.csv"));
    let (r, sc, tr) = (
        robot(),
        repo("models/scenarios/irma4u-noise.toml"),
        repo("models/trajectories/irma4u-scan.toml"),
    );
    let args = [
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
        &o,
    ];
    // What simulate prints (its summary, "wrote ...") cannot be written.
    let err = one_error(&to_full(&args), &args);
    assert!(err.contains("standard output"), "{err}");
}

#[test]
fn diagnose_to_a_full_stdout() {
    let r = robot();
    for json in [false, true] {
        let mut args = vec!["diagnose", "--robot", &r, "--data", dataset()];
        if json {
            args.push("--json");
        }
        let err = one_error(&to_full(&args), &args);
        assert!(err.contains("standard output"), "{err}");
    }
}

// ---- output files: diagnose -------------------------------------------------------

#[test]
fn diagnose_never_writes_over_an_input() {
    let d = tmpdir("diag-input");
    let data = d.join("log.csv");
    std::fs::copy(dataset(), &data).unwrap();
    let before = std::fs::read(&data).unwrap();
    std::os::unix::fs::symlink(&data, d.join("link.csv")).unwrap();
    let r = robot();
    let dot = format!("{}/./log.csv", d.display());
    let link = s(&d.join("link.csv"));
    for out in [s(&data), dot, link.clone()] {
        for flag in ["-o", "--errors-out"] {
            let args = [
                "diagnose", "--robot", &r, "--data", &link, flag, &out, "--force",
            ];
            let err = fails(&args);
            assert!(err.contains("also an input"), "{err}");
        }
    }
    // The robot file is an input too.
    let err = fails(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        &s(&data),
        "-o",
        &r,
        "--force",
    ]);
    assert!(err.contains("also an input"), "{err}");
    assert_eq!(std::fs::read(&data).unwrap(), before);
    assert_eq!(listing(&d), ["link.csv", "log.csv"]);
}

#[test]
fn diagnose_refuses_one_path_for_two_outputs() {
    let d = tmpdir("diag-two");
    let r = robot();
    let a = s(&d.join("found.toml"));
    let b = format!("{}/./found.toml", d.display());
    let err = fails(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        dataset(),
        "-o",
        &a,
        "--errors-out",
        &b,
    ]);
    assert!(err.contains("two outputs"), "{err}");
    assert!(listing(&d).is_empty());
}

#[test]
fn diagnose_replaces_an_existing_output_only_with_force() {
    let d = tmpdir("diag-force");
    let r = robot();
    let found = d.join("found.toml");
    std::fs::write(&found, "keep me\n").unwrap();
    let err = fails(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        dataset(),
        "-o",
        &s(&found),
    ]);
    assert!(err.contains("--force"), "{err}");
    assert!(err.contains("found.toml"), "{err}");
    assert_eq!(std::fs::read_to_string(&found).unwrap(), "keep me\n");
    // A report over an existing report needs --force too.
    let rep = d.join("report");
    std::fs::create_dir(&rep).unwrap();
    std::fs::write(rep.join("report.md"), "old\n").unwrap();
    let err = fails(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        dataset(),
        "--report",
        &s(&rep),
    ]);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(listing(&rep), ["report.md"]);
    // With --force both are replaced, and nothing else is left in the folder.
    ok(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        dataset(),
        "-o",
        &s(&found),
        "--report",
        &s(&rep),
        "--force",
    ]);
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
    let d = tmpdir("diag-device");
    let r = robot();
    let found = s(&d.join("found.toml"));
    let rep = s(&d.join("report"));
    let err = fails(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        dataset(),
        "-o",
        &found,
        "--report",
        &rep,
        "--errors-out",
        "/dev/full",
    ]);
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
    let d = tmpdir("diag-nodir");
    let r = robot();
    let file = d.join("plain");
    std::fs::write(&file, "x").unwrap();
    for out in [
        s(&d.join("missing/found.toml")),
        s(&file.join("found.toml")),
        s(&d),
    ] {
        let err = fails(&["diagnose", "--robot", &r, "--data", dataset(), "-o", &out]);
        assert!(err.contains(&out), "{err}");
    }
    let err = fails(&[
        "diagnose",
        "--robot",
        &r,
        "--data",
        dataset(),
        "--report",
        &s(&file),
    ]);
    assert!(err.contains("not a directory"), "{err}");
    assert_eq!(listing(&d), ["plain"]);
}

#[test]
fn diagnose_writes_to_a_device_directly() {
    ok(&[
        "diagnose",
        "--robot",
        &robot(),
        "--data",
        dataset(),
        "-o",
        "/dev/null",
    ]);
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
}

// ---- output files: the other commands ---------------------------------------------

#[test]
fn estimate_never_writes_over_an_input() {
    let d = tmpdir("est-input");
    let data = d.join("log.csv");
    std::fs::copy(dataset(), &data).unwrap();
    let before = std::fs::read(&data).unwrap();
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let dot = format!("{}/./log.csv", d.display());
    for out in [s(&data), dot, r.clone(), m.clone()] {
        let err = fails(&[
            "estimate",
            "--robot",
            &r,
            "--errors",
            &m,
            "--data",
            &s(&data),
            "-o",
            &out,
            "--force",
        ]);
        assert!(err.contains("also an input"), "{err}");
    }
    assert_eq!(std::fs::read(&data).unwrap(), before);
    assert_eq!(listing(&d), ["log.csv"]);
}

#[test]
fn estimate_replaces_an_existing_output_only_with_force() {
    let d = tmpdir("est-force");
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
        &s(&poses),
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
    let (r, m) = (robot(), repo("models/irma4u-constant.toml"));
    let err = fails(&[
        "estimate",
        "--robot",
        &r,
        "--errors",
        &m,
        "--data",
        dataset(),
        "-o",
        "/dev/full",
    ]);
    assert!(err.contains("No space left on device"), "{err}");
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

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn simulate_truth_on_a_full_device_writes_no_dataset() {
    let d = tmpdir("sim-truth-full");
    let o = s(&d.join("x.csv"));
    let args = simulate_args(&o, &["--truth", "/dev/full"]);
    let err = fails(&strs(&args));
    assert!(err.contains("/dev/full"), "{err}");
    assert!(listing(&d).is_empty(), "left behind: {:?}", listing(&d));
}

#[test]
fn simulate_refuses_one_path_for_dataset_and_truth_and_inputs() {
    let d = tmpdir("sim-same");
    let o = s(&d.join("x.csv"));
    let dot = format!("{}/./x.csv", d.display());
    let err = fails(&strs(&simulate_args(&o, &["--truth", &dot])));
    assert!(err.contains("two outputs"), "{err}");
    let sc = repo("models/scenarios/irma4u-noise.toml");
    let err = fails(&strs(&simulate_args(&sc, &["--force"])));
    assert!(err.contains("also an input"), "{err}");
    let err = fails(&strs(&simulate_args(&o, &["--truth", &robot(), "--force"])));
    assert!(err.contains("also an input"), "{err}");
    assert!(listing(&d).is_empty());
}

#[test]
fn simulate_replaces_an_existing_dataset_only_with_force() {
    let d = tmpdir("sim-force");
    let o = d.join("x.csv");
    std::fs::write(&o, "keep me\n").unwrap();
    let err = fails(&strs(&simulate_args(&s(&o), &[])));
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&o).unwrap(), "keep me\n");
    ok(&strs(&simulate_args(&s(&o), &["--force"])));
    assert!(std::fs::read_to_string(&o).unwrap().starts_with('t'));
    assert_eq!(listing(&d), ["x.csv"]);
}

#[test]
fn fit_errors_replaces_model_files_only_with_force() {
    let d = tmpdir("fit-force");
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
        &s(&out),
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
    let d = tmpdir("fit-input");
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
        &s(&file),
    ]);
    assert!(err.contains("not a directory"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}
