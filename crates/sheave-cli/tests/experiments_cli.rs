//! `sheave reproduce` and `sheave bench` as a user outside the build machine's checkout
//! meets them: the shipped files are found from the current directory (or `--repo`),
//! never through a path compiled into the binary; the tension-aware reproduction says
//! what its Table 1 can show and prints the paper's headline figure; a benchmark size
//! that cannot fit in memory is refused with the figure it would need.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sheave(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheave"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// An empty folder outside the checkout.
fn elsewhere(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sheave-exp-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn checkout() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn one_error_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "one error line, got: {err}");
    err
}

#[test]
fn reproduce_outside_a_checkout_says_how_to_fix() {
    let dir = elsewhere("nowhere");
    let out = sheave(&["reproduce", "dclm", "--poses", "1"], &dir);
    let err = one_error_line(&out);
    assert!(
        err.contains("robots/ipanema3.toml") && err.contains("--repo"),
        "names the file and the fix: {err}"
    );
}

#[test]
fn reproduce_with_repo_runs_from_any_folder() {
    let dir = elsewhere("repo");
    let repo = checkout();
    let out = sheave(
        &[
            "reproduce",
            "--repo",
            repo.to_str().unwrap(),
            "dclm",
            "--poses",
            "1",
            "--json",
        ],
        &dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["ik"]["pos_mean_mm"].as_f64().unwrap() > 0.0);
    let bad = sheave(
        &["reproduce", "--repo", dir.to_str().unwrap(), "dclm"],
        &dir,
    );
    let err = one_error_line(&bad);
    assert!(err.contains("not a sheave checkout"), "{err}");
}

#[test]
fn tension_aware_says_table1_is_a_round_trip_and_prints_the_headline() {
    let out = sheave(
        &["reproduce", "tension-aware", "--samples", "3000"],
        &checkout(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("the paper's Table 1 envelopes") && text.contains("round trip"),
        "{text}"
    );
    let head = text
        .lines()
        .find(|l| l.starts_with("against the standard deviation: mean time per solve"))
        .unwrap_or_else(|| panic!("no headline line in {text}"));
    assert!(
        head.contains("linear") && head.contains("inverse") && head.contains("[paper -57.1 %]"),
        "{head}"
    );
}

#[test]
fn bench_refuses_a_size_that_does_not_fit_with_the_figure() {
    let out = sheave(&["bench", "--samples", "1000000000000"], &checkout());
    let err = one_error_line(&out);
    assert!(
        err.contains("--samples 1000000000000")
            && err.contains("needs about")
            && err.contains("PB"),
        "{err}"
    );
}
