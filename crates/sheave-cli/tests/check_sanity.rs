//! `sheave check` says out loud what is physically wrong at a pose: interfering cables,
//! tensions that cannot hold the platform, the stiffness's weakest direction; and it
//! refuses singular platforms and absurd magnitudes with one error line.

mod common;
use common::*;

/// `sheave check` that succeeds; returns stdout.
fn checks(args: &[&str]) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "args {args:?}: {err}");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        !text.contains("NaN") && !text.contains("inf"),
        "no NaN or inf: {text}"
    );
    text
}

#[test]
fn crossing_cables_are_reported() {
    // Swap the platform anchors of IRMA4U's cables 1 and 2: the two cables now run
    // from their pulleys across each other (mirror images about y = 0).
    let t = robot_text("irma4u")
        .replacen(
            "platform_anchor = [0.075, -0.075, 0.266]",
            "platform_anchor = [0.075, TMP, 0.266]",
            1,
        )
        .replacen(
            "platform_anchor = [0.075, 0.075, 0.266]",
            "platform_anchor = [0.075, -0.075, 0.266]",
            1,
        )
        .replacen("TMP", "0.075", 1);
    let p = tmp("crossed.toml", &t);
    let out = checks(&["check", s(&p)]);
    let first = out.lines().next().unwrap();
    assert!(
        first.contains("warning") && !first.ends_with("is valid"),
        "{out}"
    );
    assert!(
        out.lines()
            .any(|l| l.starts_with("warning: cables 1 and 2") && l.contains("interfere")),
        "{out}"
    );
    // The shipped robot has no such warning.
    let out = checks(&["check", s(&repo_path("robots/irma4u.toml"))]);
    assert!(
        out.lines().next().unwrap().ends_with("irma4u is valid"),
        "{out}"
    );
    assert!(!out.contains("warning"), "{out}");
    assert!(
        out.contains("closest cables: 1 and 2, 0.1500 m apart"),
        "{out}"
    );
}

#[test]
fn coincident_platform_anchors_are_an_error() {
    let mut t = robot_text("irma4u");
    for a in [
        "[0.075, -0.075, 0.266]",
        "[0.075, 0.075, 0.266]",
        "[-0.075, 0.075, 0.266]",
        "[-0.075, -0.075, 0.266]",
    ] {
        t = t.replacen(
            &format!("platform_anchor = {a}"),
            "platform_anchor = [0.0, 0.0, 0.266]",
            1,
        );
    }
    let e = fails(&["check", s(&tmp("coincident.toml", &t))]);
    assert!(
        e.contains("coincident.toml:") && e.contains("platform anchors coincide"),
        "{e}"
    );
    assert!(e.contains("fix:"), "{e}");
}

#[test]
fn stiffness_names_the_weakest_direction() {
    // IRMA4U's pitch is held by gravity only (m g times the height of G above the
    // anchors' plane), far softer than its cables.
    let out = checks(&["check", s(&repo_path("robots/irma4u.toml"))]);
    assert!(out.contains("weakest direction: pitch, N m/rad"), "{out}");
    // Platform anchors 10 um apart: no stiffness in yaw left.
    let mut t = robot_text("irma4u");
    for (a, b) in [
        ("[0.075, -0.075, 0.266]", "[0.00001, -0.00001, 0.266]"),
        ("[0.075, 0.075, 0.266]", "[0.00001, 0.00001, 0.266]"),
        ("[-0.075, 0.075, 0.266]", "[-0.00001, 0.00001, 0.266]"),
        ("[-0.075, -0.075, 0.266]", "[-0.00001, -0.00001, 0.266]"),
    ] {
        t = t.replacen(
            &format!("platform_anchor = {a}"),
            &format!("platform_anchor = {b}"),
            1,
        );
    }
    let out = checks(&["check", s(&tmp("near-coincident.toml", &t))]);
    assert!(
        out.lines()
            .any(|l| l.starts_with("warning: the stiffness is near zero")
                && l.contains("direction of yaw")),
        "{out}"
    );
    let json = checks(&["check", s(&tmp("near-coincident.toml", &t)), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v["statics"]["stiffness"]["weakest_direction"], "yaw",
        "{json}"
    );
    assert!(!v["warnings"].as_array().unwrap().is_empty(), "{json}");
}

#[test]
fn tensions_outside_the_limits_are_reported() {
    // RoboCrane's 50 kg need about 189 N per cable; allow 100 N.
    let t = robot_text("robocrane").replace("tension_max = 5000.0", "tension_max = 100.0");
    let out = checks(&["check", s(&tmp("weak-crane.toml", &t))]);
    assert!(
        out.contains("warning: the cables cannot hold the platform's weight"),
        "{out}"
    );
    // IRMA4U needs about 59 N per cable; allow 50 N.
    let t = robot_text("irma4u").replace("tension_max = 500.0", "tension_max = 50.0");
    let out = checks(&["check", s(&tmp("weak-irma.toml", &t))]);
    assert!(
        out.contains("warning: cable 1 needs 58.676 N to hold the platform, outside its limits"),
        "{out}"
    );
    // The shipped files are within their limits.
    let out = checks(&["check", s(&repo_path("robots/robocrane.toml")), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["statics"]["tensions"].as_array().unwrap().len(), 6);
    assert!(v["warnings"].as_array().unwrap().is_empty(), "{out}");
}

#[test]
fn absurd_magnitudes_are_refused_not_printed_as_nan() {
    let t = robot_text("irma4u").replacen("r = 0.030", "r = 1e308", 1);
    let e = fails(&["check", s(&tmp("huge-r.toml", &t))]);
    assert!(
        e.contains("cable[1].anchor.r") && e.contains("plausible range"),
        "{e}"
    );
    let t = robot_text("irma4u").replacen(
        "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0]",
        "home = [0.0, 1e308, 0.6, 0.0, 0.0, 0.0]",
        1,
    );
    let e = fails(&["check", s(&tmp("huge-home.toml", &t))]);
    assert!(e.contains("`home`") && e.contains("y = 1e308 m"), "{e}");
    let e = fails(&[
        "check",
        s(&repo_path("robots/irma4u.toml")),
        "--pose",
        "0,0,1e300,0,0,0",
    ]);
    assert!(
        e.contains("--pose z") && e.contains("plausible range"),
        "{e}"
    );
    let t = robot_text("irma4u").replacen(
        "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0]",
        "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0]",
        1,
    );
    let e = fails(&["check", s(&tmp("home8.toml", &t))]);
    assert!(
        e.contains("home8.toml:16:8:") && e.contains("has 8 values"),
        "{e}"
    );
}
