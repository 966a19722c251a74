//! `sheave simulate` on runs that leave the physical regime, on inputs whose work or
//! memory would be unbounded, on effect magnitudes that would write NaN, and on the
//! summary and messages it prints (docs/simulator.md, "Physical sanity" and "Limits").

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::time::Duration;

fn dir() -> PathBuf {
    tmpdir("files")
}

/// Asserts exit 2 with one error line and nothing on stdout; returns the line. A run
/// still going after 300 s is reported as a hang.
fn fails(args: &[&str]) -> String {
    refused(&run_within(args, Duration::from_secs(300)), args)
}

const IRMA: &str = "robots/irma4u.toml";
const NOMINAL: &str = "models/scenarios/nominal.toml";
const CSV5: &str = "models/trajectories/irma4u-csv.toml";

/// `simulate` of `robot` under `scenario` along `trajectory` into `out`, plus `extra`.
fn sim_args(robot: &Path, scenario: &Path, trajectory: &Path, out: &Path) -> Vec<String> {
    vec![
        "simulate".into(),
        "--robot".into(),
        s(robot).into(),
        "--scenario".into(),
        s(scenario).into(),
        "--trajectory".into(),
        s(trajectory).into(),
        "-o".into(),
        s(out).into(),
    ]
}

fn sim_fails(robot: &Path, scenario: &Path, trajectory: &Path, out: &Path) -> String {
    let a = sim_args(robot, scenario, trajectory, out);
    let e = fails(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!out.exists(), "{} must not be written: {e}", out.display());
    e
}

const ELASTIC: &str =
    "[[effect]]\ntype = \"elasticity\"\nstiffness = [1.0e5, 1.0e5, 1.0e5, 1.0e5]\n";

#[test]
fn flipped_platform_is_refused_unless_allowed() {
    // A payload whose centre of gravity is 2 m above the platform: the platform
    // turns upside down (roll pi) under it.
    let sc = tmp(
        "top-payload.toml",
        &format!(
            "name = \"top\"\n{ELASTIC}[[effect]]\ntype = \"payload\"\nmass = 30.0\ncenter_of_gravity = [0.0, 0.0, 2.0]\n"
        ),
    );
    let out = dir().join("flipped.csv");
    let e = sim_fails(&repo_path(IRMA), &sc, &repo_path(CSV5), &out);
    assert!(e.contains("5 off branch (first: sample 1, t = 0 s"), "{e}");
    assert!(e.contains("roll 3.14"), "{e}");
    assert!(
        e.contains("--allow-unphysical") && e.contains("irma4u-csv.toml"),
        "{e}"
    );

    let mut a = sim_args(&repo_path(IRMA), &sc, &repo_path(CSV5), &out);
    a.push("--allow-unphysical".into());
    let o = run_within(
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        Duration::from_secs(300),
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("5 off branch"), "{stdout}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning"));
    assert!(out.exists());
}

#[test]
fn slack_cables_are_counted_and_refused() {
    // Yaw beyond IRMA4U's +-0.01 rad window: cable 1's tension falls below its 5 N
    // tension_min (still positive, so the controller accepts the pose).
    let tr = tmp(
        "yaw-scan.toml",
        "type = \"scan\"\nspeed = 0.01\nsample_period = 0.1\nsamples = 400\nwaypoints = [[0.0, 0.0, 0.6, 0, 0, 0], [0.0, 0.0, 0.6, 0, 0, 0.0135]]\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &tr,
        &dir().join("slack.csv"),
    );
    assert!(e.contains(" slack (first: sample "), "{e}");
    assert!(e.contains("< tension_min 5 N"), "{e}");
    assert!(!e.contains("sanity: 0 slack"), "{e}");
}

#[test]
fn tensions_above_tension_max_are_refused() {
    let sc = tmp(
        "heavy-payload.toml",
        &format!(
            "name = \"heavy\"\n{ELASTIC}[[effect]]\ntype = \"payload\"\nmass = 150.0\ncenter_of_gravity = [0.0, 0.0, 0.0]\n"
        ),
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &sc,
        &repo_path(CSV5),
        &dir().join("heavy.csv"),
    );
    assert!(e.contains("5 overloaded (first: sample 1"), "{e}");
    assert!(e.contains("> tension_max 500 N"), "{e}");
}

#[test]
fn drift_from_the_command_is_refused() {
    // Every drive pays out 0.2 m more than commanded: the platform hangs lower than
    // its command by more than the 0.1 m drift limit.
    let sc = tmp(
        "long-cables.toml",
        &format!(
            "name = \"long\"\n{ELASTIC}[[effect]]\ntype = \"homing_offset\"\nin_drive = true\noffsets = [-0.2, -0.2, -0.2, -0.2]\n"
        ),
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &sc,
        &repo_path(CSV5),
        &dir().join("drift.csv"),
    );
    assert!(e.contains("5 drifted (first: sample 1"), "{e}");
    assert!(e.contains("m and "), "{e}");
}

#[test]
fn a_clean_run_prints_its_summary_and_what_it_wrote() {
    let out = dir().join("clean.csv");
    let truth = dir().join("clean-truth.toml");
    let mut a = sim_args(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &repo_path(CSV5),
        &out,
    );
    a.extend(["--truth".into(), s(&truth).to_string()]);
    let o = run_within(
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        Duration::from_secs(300),
    );
    assert_eq!(o.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    assert!(
        lines[0].starts_with("simulated 5 samples over 0.400 s")
            && lines[0].ends_with("sanity: 0 slack, 0 overloaded, 0 off branch, 0 drifted"),
        "{stdout}"
    );
    assert_eq!(lines[1], format!("wrote {}", out.display()));
    assert_eq!(lines[2], format!("wrote {}", truth.display()));
}

fn scan(name: &str, body: &str) -> PathBuf {
    tmp(
        name,
        &format!("type = \"scan\"\nsample_period = 0.1\n{body}"),
    )
}

#[test]
fn scan_expansions_that_would_never_end_are_refused() {
    let same = scan(
        "same-waypoints.toml",
        "speed = 0.01\nsamples = 10\nwaypoints = [[0.0, 0.0, 0.6, 0, 0, 0], [0.0, 0.0, 0.6, 0, 0, 0]]\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &same,
        &dir().join("same.csv"),
    );
    assert!(
        e.contains("same-waypoints.toml: ") && e.contains("coincide"),
        "{e}"
    );

    let fast = scan(
        "fast.toml",
        "speed = 1e300\nsamples = 10\nwaypoints = [[0.0, 0.0, 0.6, 0, 0, 0], [0.01, 0.0, 0.6, 0, 0, 0]]\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &fast,
        &dir().join("fast.csv"),
    );
    assert!(e.contains("more than the whole path"), "{e}");

    let fine = scan(
        "fine-balance.toml",
        "speed = 0.01\nsamples = 10\n[raster]\nx = [-0.75, 0.75]\ny = [-0.75, 0.75]\nz = [0.6]\nlines = 15\nbalance_yaw = true\nbalance_step = 1e-7\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &fine,
        &dir().join("fine.csv"),
    );
    assert!(
        e.contains("balanced-yaw points") && e.contains("limit of 20000"),
        "{e}"
    );
    assert!(
        e.contains("fix: lengthen `balance_step` to at least"),
        "{e}"
    );
}

#[test]
fn huge_magnitudes_in_the_robot_do_not_hang_the_statics() {
    let text = std::fs::read_to_string(repo_path(IRMA)).unwrap();
    let robot = tmp(
        "huge-radius.toml",
        &text.replacen("r = 0.030 }", "r = 1e308 }", 1),
    );
    let e = sim_fails(
        &robot,
        &repo_path(NOMINAL),
        &repo_path(CSV5),
        &dir().join("radius.csv"),
    );
    assert!(e.contains("huge-radius.toml"), "{e}");

    let heavy = tmp(
        "huge-mass.toml",
        &text.replacen("mass = 12.992", "mass = 1e308", 1),
    );
    let e = sim_fails(
        &heavy,
        &repo_path(NOMINAL),
        &repo_path(CSV5),
        &dir().join("mass.csv"),
    );
    assert!(e.contains("huge-mass.toml"), "{e}");
    assert!(
        !e.contains("keep the commanded poses inside the frame"),
        "{e}"
    );
}

#[test]
fn runs_that_would_not_fit_in_memory_are_refused_with_the_figure() {
    let many = scan(
        "many.toml",
        "speed = 0.01\nsamples = 100000000\nwaypoints = [[0.0, 0.0, 0.6, 0, 0, 0], [0.01, 0.0, 0.6, 0, 0, 0]]\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &many,
        &dir().join("many.csv"),
    );
    assert!(
        e.contains("GB for 100000000 samples") && e.contains("the limit is"),
        "{e}"
    );

    let lines = scan(
        "lines.toml",
        "speed = 0.01\nsamples = 10\n[raster]\nx = [-0.1, 0.1]\ny = [-0.1, 0.1]\nz = [0.6]\nlines = 1000000000\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &lines,
        &dir().join("lines.csv"),
    );
    assert!(e.contains("limit of 1000000 waypoints"), "{e}");

    let zero = tmp(
        "dev-zero.toml",
        "type = \"csv\"\nfile = \"/dev/zero\"\nsample_period = 0.1\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &zero,
        &dir().join("zero.csv"),
    );
    assert!(
        e.contains("/dev/zero: ") && e.contains("not a regular file"),
        "{e}"
    );
}

fn effect(name: &str, body: &str) -> PathBuf {
    tmp(name, &format!("name = \"x\"\n[[effect]]\n{body}"))
}

#[test]
fn absurd_effect_magnitudes_are_refused_with_the_plausible_range() {
    let four = |v: &str| format!("[{v}, {v}, {v}, {v}]");
    let cases = [
        (
            "ahrs.toml",
            "type = \"ahrs_noise\"\nstd = [1e308, 1e308, 1e308]\n".to_string(),
        ),
        (
            "tracker.toml",
            "type = \"tracker_noise\"\nposition_std = 1e308\nrotation_std = 0.0\n".to_string(),
        ),
        (
            "load-cell.toml",
            format!("type = \"load_cell_noise\"\nstd = {}\n", four("1e308")),
        ),
        (
            "yaw.toml",
            "type = \"yaw_drift\"\nrate = 1e308\n".to_string(),
        ),
        (
            "poly.toml",
            format!(
                "type = \"tension_noise\"\nchannel = \"length\"\nenvelopes = {}\n",
                four("{ type = \"polynomial\", coefficients = [0.0, 0.0, 1e300] }")
            ),
        ),
    ];
    for (name, body) in cases {
        let sc = effect(name, &body);
        let e = sim_fails(
            &repo_path(IRMA),
            &sc,
            &repo_path(CSV5),
            &dir().join("absurd.csv"),
        );
        assert!(e.contains(&format!("{name}:2:1: effect `")), "{e}");
        assert!(e.contains("plausible range"), "{e}");
        assert!(
            !e.contains("00000000000000000000"),
            "numbers in short form: {e}"
        );
    }
}

#[test]
fn empty_runs_and_nan_grids_are_errors() {
    let zero = scan(
        "zero-samples.toml",
        "speed = 0.01\nsamples = 0\nwaypoints = [[0.0, 0.0, 0.6, 0, 0, 0], [0.01, 0.0, 0.6, 0, 0, 0]]\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &zero,
        &dir().join("z.csv"),
    );
    assert!(e.contains("`samples` = 0"), "{e}");

    tmp("header-only.csv", "t,x,y,z,roll,pitch,yaw\n");
    let header = tmp(
        "header-only.toml",
        "type = \"csv\"\nfile = \"header-only.csv\"\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &header,
        &dir().join("h.csv"),
    );
    assert!(
        e.contains("header-only.csv: ") && e.contains("no pose row"),
        "{e}"
    );

    let grid = tmp(
        "nan-grid.toml",
        "type = \"grid\"\nx = [0.0]\ny = [0.0]\nz = 0.0\norientation = [nan, 0.0, 0.0]\nsettle = 1.0\nrecord = 1.0\nsample_period = 0.1\n",
    );
    let e = sim_fails(
        &repo_path("robots/ipanema3.toml"),
        &repo_path(NOMINAL),
        &grid,
        &dir().join("g.csv"),
    );
    assert!(
        e.contains("nan-grid.toml: ") && e.contains("`orientation`"),
        "{e}"
    );
}

#[test]
fn errors_name_their_file_and_never_a_fake_position() {
    let tr = scan(
        "unknown-key.toml",
        "speed = 0.01\nsamples = 10\nwaypoints = [[0.0, 0.0, 0.6, 0, 0, 0], [0.01, 0.0, 0.6, 0, 0, 0]]\nbogus = 1\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &tr,
        &dir().join("u.csv"),
    );
    assert!(
        e.contains("unknown-key.toml:6:1: unknown field `bogus`"),
        "{e}"
    );
    assert!(!e.contains(":0:0"), "{e}");

    let missing = tmp("missing-key.toml", "type = \"scan\"\nspeed = 0.01\n");
    let e = sim_fails(
        &repo_path(IRMA),
        &repo_path(NOMINAL),
        &missing,
        &dir().join("m.csv"),
    );
    assert!(
        e.contains("missing-key.toml: ") && !e.contains(":0:0"),
        "{e}"
    );
    assert!(e.contains("fix: add the key"), "{e}");

    // A home outside the static workspace: the hint is about `home`, not the commands.
    let text = std::fs::read_to_string(repo_path(IRMA)).unwrap();
    let robot = tmp(
        "yawed-home.toml",
        &text.replacen(
            "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0]",
            "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.05]",
            1,
        ),
    );
    let e = sim_fails(
        &robot,
        &repo_path(NOMINAL),
        &repo_path(CSV5),
        &dir().join("home.csv"),
    );
    assert!(e.contains("yawed-home.toml: homing of `irma4u`"), "{e}");
    assert!(
        e.contains("choose a `home` inside the static workspace"),
        "{e}"
    );
    assert!(!e.contains("move the commanded pose"), "{e}");

    let sc = tmp(
        "bad-homing.toml",
        "name = \"x\"\n[homing]\ntension_target = -1.0\n",
    );
    let e = sim_fails(
        &repo_path(IRMA),
        &sc,
        &repo_path(CSV5),
        &dir().join("b.csv"),
    );
    assert!(e.contains("bad-homing.toml (scenario `x`): "), "{e}");
}

/// A scenario in the envelopes' former spelling (`model`, a constant's `value`) is
/// refused at its file and line with the key to write (docs/simulator.md, section 3).
#[test]
fn envelopes_in_the_old_spelling_name_the_key_to_write() {
    for (file, new, old, needle) in [
        (
            "irma4u-tension-noise.toml",
            "{ type = \"linear\"",
            "{ model = \"linear\"",
            "the key `model` is now `type`: write `type = \"linear\"`",
        ),
        (
            "irma4u-noise.toml",
            "{ type = \"constant\", std = ",
            "{ type = \"constant\", value = ",
            "the key `value` is now `std`",
        ),
    ] {
        let text = std::fs::read_to_string(repo_path(&format!("models/scenarios/{file}"))).unwrap();
        let spelled = text.replacen(new, old, 1);
        assert_ne!(spelled, text, "{file} holds {new}");
        let sc = tmp(&format!("old-{file}"), &spelled);
        let e = sim_fails(
            &repo_path(IRMA),
            &sc,
            &repo_path(CSV5),
            &dir().join("old.csv"),
        );
        assert!(e.contains(needle), "{e}");
        assert!(e.contains(&format!("old-{file}:")), "located: {e}");
    }
}
