//! What every CLI test file shares: the checkout's files, scratch folders, running
//! `sheave`, and the checks of a success and of a refusal (one error line, exit code
//! 2, no panic; docs/cli.md, "Errors").
//!
//! Each test file is its own crate and uses a part of these, hence `dead_code`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A file of the checkout, by its path from the repository root.
pub fn repo_path(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// [`repo_path`] as a string, for a command line.
pub fn repo(p: &str) -> String {
    repo_path(p).display().to_string()
}

/// A scratch folder of this test process (one per test binary and `name`), created
/// if missing; what an earlier test of the process wrote there stays.
pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheave-cli-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// [`tmpdir`], emptied first.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = tmpdir(name);
    std::fs::remove_dir_all(&d).unwrap();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to the file `name` of the process's scratch folder `files`.
pub fn tmp(name: &str, text: &str) -> PathBuf {
    tmp_bytes(name, text.as_bytes())
}

/// Writes `bytes` to the file `name` of the process's scratch folder `files`.
pub fn tmp_bytes(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmpdir("files").join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A path as an owned command-line argument.
pub fn arg(p: &Path) -> String {
    p.display().to_string()
}

/// Borrowed words of a command line.
pub fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// The text of a shipped robot file, `robots/<name>.toml`.
pub fn robot_text(name: &str) -> String {
    std::fs::read_to_string(repo_path(&format!("robots/{name}.toml"))).unwrap()
}

/// Runs `sheave args...` with `stdout` as its standard output.
pub fn run_to(args: &[&str], stdout: Stdio) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheave"))
        .args(args)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

/// Runs `sheave args...`, capturing both outputs.
pub fn run(args: &[&str]) -> Output {
    run_to(args, Stdio::piped())
}

/// Runs `sheave args...`; a run still going after `limit` is killed and reported as
/// a hang (this detects endless loops, it does not time anything).
pub fn run_within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sheave"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("sheave {args:?} still running after {limit:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Asserts that the run succeeded; returns its standard output.
pub fn succeeded(out: &Output, args: &[&str]) -> String {
    assert!(
        out.status.success(),
        "sheave {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// Runs `sheave args...`, asserts success, returns stdout.
pub fn ok(args: &[&str]) -> String {
    succeeded(&run(args), args)
}

/// Simulates `samples` samples of IRMA4U's shipped scan with the tension-aware
/// paper's noise and seed `seed` into `data` (and the truth file into `truth`, when
/// given); returns `simulate`'s standard output.
pub fn simulate_irma4u_scan(data: &str, samples: usize, seed: u64, truth: Option<&str>) -> String {
    let (samples, seed) = (samples.to_string(), seed.to_string());
    let (robot, scenario, trajectory) = (
        repo("robots/irma4u.toml"),
        repo("models/scenarios/irma4u-tension-aware.toml"),
        repo("models/trajectories/irma4u-scan.toml"),
    );
    let mut args = vec![
        "simulate",
        "--robot",
        &robot,
        "--scenario",
        &scenario,
        "--trajectory",
        &trajectory,
        "--samples",
        &samples,
        "--seed",
        &seed,
        "-o",
        data,
    ];
    if let Some(t) = truth {
        args.extend(["--truth", t]);
    }
    ok(&args)
}

/// Asserts that the run was refused: exit code 2, no panic, one line on stderr
/// starting `error: `; returns the line.
pub fn one_error(out: &Output, args: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "sheave {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "sheave {args:?} panicked: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected, got: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    lines[0].to_string()
}

/// [`one_error`], and nothing written to stdout (no partial output on error).
pub fn refused(out: &Output, args: &[&str]) -> String {
    let line = one_error(out, args);
    assert!(
        out.stdout.is_empty(),
        "no partial output on error: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    line
}

/// Runs `sheave args...` and asserts it is [`refused`]; returns the error line.
pub fn fails(args: &[&str]) -> String {
    refused(&run(args), args)
}
