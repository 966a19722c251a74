//! Bad input: one clear error line on stderr saying what, where and how to fix, exit
//! code 2, never a panic.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command;

fn irma() -> String {
    robot_text("irma4u")
}

#[test]
fn malformed_toml() {
    let p = tmp(
        "malformed.toml",
        &irma().replacen("mass = 12.992", "mass = = 12.992", 1),
    );
    let e = fails(&["check", s(&p)]);
    // Line 19 of robots/irma4u.toml holds the mass; column 8 is the second `=`.
    assert!(e.contains("malformed.toml:19:8:"), "{e}");
}

#[test]
fn unknown_key() {
    let p = tmp(
        "unknown-key.toml",
        &irma().replacen("mass = 12.992", "mas = 12.992", 1),
    );
    let e = fails(&["check", s(&p)]);
    assert!(
        e.contains("unknown field `mas`") && e.contains("fix:"),
        "{e}"
    );
}

#[test]
fn non_orthonormal_swivel_frame() {
    // Cable 2's i axis tilted (line 52 of robots/irma4u.toml): no longer a unit vector.
    let t = irma().replacen(
        "d = [1.066, 1.155, 1.839], i = [0.0, 0.0, -1.0]",
        "d = [1.066, 1.155, 1.839], i = [0.0, 0.1, -1.0]",
        1,
    );
    let p = tmp("frame.toml", &t);
    let e = fails(&["check", s(&p)]);
    assert!(
        e.contains("cable[2].anchor.i") && e.contains("not orthonormal") && e.contains("fix:"),
        "{e}"
    );
    assert!(e.contains("frame.toml:52:67:"), "{e}");
}

#[test]
fn left_handed_frame_and_bad_radius_and_index_gap() {
    let t = irma().replacen(
        "k = [1.0, 0.0, 0.0], r = 0.030",
        "k = [-1.0, 0.0, 0.0], r = 0.030",
        1,
    );
    let e = fails(&["check", s(&tmp("left.toml", &t))]);
    assert!(
        e.contains("left-handed") && e.contains("cable[1].anchor.k"),
        "{e}"
    );
    let t = irma().replacen("r = 0.030", "r = -0.030", 1);
    let e = fails(&["check", s(&tmp("radius.toml", &t))]);
    assert!(
        e.contains("cable[1].anchor.r") && e.contains("positive"),
        "{e}"
    );
    let t = irma().replacen("index = 3", "index = 5", 1);
    let e = fails(&["check", s(&tmp("gap.toml", &t))]);
    assert!(e.contains("index 5 is outside 1..=4"), "{e}");
    let t = irma()
        .replacen("d = [1.066, 1.155, 1.839]", "d = [1.065, -1.155, 1.839]", 1)
        .replacen(
            "platform_anchor = [0.075, 0.075, 0.266]",
            "platform_anchor = [0.075, -0.075, 0.266]",
            1,
        );
    let e = fails(&["check", s(&tmp("duplicate.toml", &t))]);
    assert!(
        e.contains("cable 2 runs between the same frame and platform anchors as cable 1"),
        "{e}"
    );
    let t = irma().replacen("mass = 12.992", "mass = nan", 1);
    let e = fails(&["check", s(&tmp("nan.toml", &t))]);
    assert!(
        e.contains("platform.mass") && e.contains("not a finite number"),
        "{e}"
    );
}

#[test]
fn pose_with_undefined_pulley_geometry() {
    // Puts cable 1's platform anchor on its swivel axis (y = -1.155, z = 1.839).
    let e = fails(&[
        "check",
        s(&repo_path("robots/irma4u.toml")),
        "--pose",
        "0,-1.08,1.573,0,0,0",
    ]);
    assert!(e.contains("swivel axis") && e.contains("cable 1"), "{e}");
}

fn dataset(header: &str, row: &str) -> PathBuf {
    tmp(
        &format!("d{}.csv", header.len() + row.len()),
        &format!("{header}\n{row}\n"),
    )
}

const HEAD: &str =
    "t,l_1,l_2,l_3,l_4,sigma_1,sigma_2,sigma_3,sigma_4,tau_1,tau_2,tau_3,tau_4,roll,pitch,yaw";
const ROW: &str = "0,1.7997,1.8002,1.8002,1.7997,0.8375,-0.8375,0.8375,-0.8375,60,60,60,60,0,0,0";

fn estimate(models: &str, data: &Path) -> String {
    fails(&[
        "estimate",
        "--robot",
        s(&repo_path("robots/irma4u.toml")),
        "--errors",
        s(&repo_path(models)),
        "--data",
        s(data),
    ])
}

#[test]
fn csv_problems_are_located() {
    let e = estimate(
        "models/irma4u-constant.toml",
        &dataset(&HEAD.replace(",l_3,", ",l3,"), ROW),
    );
    assert!(e.contains("column `l_3`") && e.contains("missing"), "{e}");
    let e = estimate(
        "models/irma4u-constant.toml",
        &dataset(HEAD, &ROW.replacen("1.8002", "NaN", 1)),
    );
    assert!(
        e.contains(":2 (row 1), column `l_2`") && e.contains("not a finite number"),
        "{e}"
    );
    let e = estimate(
        "models/irma4u-constant.toml",
        &dataset(HEAD, &ROW.replacen("1.8002", "one", 1)),
    );
    assert!(
        e.contains("column `l_2`") && e.contains("`one` is not a number"),
        "{e}"
    );
    let e = estimate(
        "models/irma4u-constant.toml",
        &dataset(HEAD, &ROW.replacen("1.8002", "", 1)),
    );
    assert!(e.contains("column `l_2`") && e.contains("empty"), "{e}");
}

#[test]
fn slack_cable_under_inverse_model_is_estimated_not_refused() {
    // A slack (0 N) or negative load-cell reading is data: under the inverse model,
    // undefined there, the channels reading that tension get weight zero and the
    // sample is estimated from the others (docs/estimation.md).
    for tau in ["0", "-0.59"] {
        let out = Command::new(env!("CARGO_BIN_EXE_sheave"))
            .args([
                "estimate",
                "--robot",
                s(&repo_path("robots/irma4u.toml")),
                "--errors",
                s(&repo_path("models/irma4u-inverse.toml")),
                "--data",
                s(&dataset(
                    HEAD,
                    &ROW.replacen(",60,", &format!(",{tau},"), 1),
                )),
            ])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains("converged: 100.00 %")
                && text.contains("missing, slack or negative tension")
                && text.trim_end().ends_with(": 1"),
            "{text}"
        );
    }
}

#[test]
fn unknown_channel_and_error_model_types() {
    let m = std::fs::read_to_string(repo_path("models/irma4u-constant.toml")).unwrap();
    // (file, the edit of the shipped model file, what the error line must name)
    let cases: [(&str, (&str, &str), &[&str]); 3] = [
        (
            "bad-channel.toml",
            ("type = \"swivel_angle\"", "type = \"swivel\""),
            &["unknown variant `swivel`", "channel[5].measure"],
        ),
        (
            "bad-model.toml",
            ("type = \"constant\"", "type = \"gaussian\""),
            &["unknown variant `gaussian`", "channel[1].error"],
        ),
        (
            "bad-cable.toml",
            ("cable = 4", "cable = 9"),
            &["cable 9", "cables 1 to 4"],
        ),
    ];
    for (name, (from, to), needles) in cases {
        let p = tmp(name, &m.replacen(from, to, 1));
        // `estimate` reads a path from the repository root; an absolute one as given.
        let e = estimate(s(&p), &dataset(HEAD, ROW));
        for n in needles {
            assert!(e.contains(n), "{name}: {e}");
        }
    }
}

#[test]
fn missing_files() {
    let e = fails(&["check", "no/such/robot.toml"]);
    assert!(
        e.contains("no/such/robot.toml") && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn estimate_from_an_undefined_start_pose() {
    // The commanded pose puts cable 1's anchor on its swivel axis: every solve starts
    // where the geometry is undefined, so nothing converges: one located error.
    let head = format!("{HEAD},cmd_x,cmd_y,cmd_z,cmd_roll,cmd_pitch,cmd_yaw");
    let row = format!("{ROW},0,-1.08,1.573,0,0,0");
    let e = estimate("models/irma4u-constant.toml", &dataset(&head, &row));
    assert!(
        e.contains("no sample converged") && e.contains("swivel axis") && e.contains(":2:"),
        "{e}"
    );
}

#[test]
fn non_utf8_files_are_named_as_such_with_their_place() {
    // A Latin-1 `é` in a comment of line 2, column 6 (byte offset 16).
    let latin1 = b"name = \"x\"\n# caf\xe9\n";
    let toml = tmp_bytes("latin1.toml", latin1);
    let csv = tmp_bytes("latin1.csv", b"t,l_1\n0,1\xff\n");
    let robot = repo_path("robots/irma4u.toml");
    let (models, scenario) = (
        repo_path("models/irma4u-constant.toml"),
        repo_path("models/scenarios/irma4u-noise.toml"),
    );
    let cases: [(Vec<&str>, &str, &str); 5] = [
        (vec!["check", s(&toml)], "robot file", "latin1.toml:2:6:"),
        (
            vec![
                "estimate",
                "--robot",
                s(&robot),
                "--errors",
                s(&toml),
                "--data",
                s(&csv),
            ],
            "error-model file",
            "latin1.toml:2:6:",
        ),
        (
            vec![
                "estimate",
                "--robot",
                s(&robot),
                "--errors",
                s(&models),
                "--data",
                s(&csv),
            ],
            "dataset",
            "latin1.csv:2",
        ),
        (
            vec![
                "simulate",
                "--robot",
                s(&robot),
                "--scenario",
                s(&toml),
                "--trajectory",
                s(&toml),
                "-o",
                "/dev/null",
            ],
            "scenario file",
            "latin1.toml:2:6:",
        ),
        (
            vec![
                "simulate",
                "--robot",
                s(&robot),
                "--scenario",
                s(&scenario),
                "--trajectory",
                s(&toml),
                "-o",
                "/dev/null",
            ],
            "trajectory file",
            "latin1.toml:2:6:",
        ),
    ];
    for (args, what, place) in cases {
        let e = fails(&args);
        assert!(e.contains(&format!("the {what} is not UTF-8 text")), "{e}");
        assert!(e.contains(place), "{e}");
        assert!(!e.contains("check the path"), "{e}");
    }
    let e = fails(&["check", s(&toml)]);
    assert!(e.contains("offset 16"), "{e}");
}
