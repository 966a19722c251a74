//! Robot files: located errors for lists of the wrong length, negative accuracies,
//! absurd magnitudes and singular platforms; `docs/robots.md` covers every shipped key.

use sheave_model::{Error, Robot};
use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn irma() -> String {
    std::fs::read_to_string(repo("robots/irma4u.toml")).unwrap()
}

/// Loads `text`, expecting an error; returns it.
fn refused(text: &str) -> Error {
    match Robot::from_toml_str(text, "t.toml") {
        Ok(r) => panic!("accepted a bad file as {}", r.name()),
        Err(e) => e,
    }
}

fn replaced(from: &str, to: &str) -> String {
    let t = irma();
    assert!(t.contains(from), "fixture lacks `{from}`");
    t.replacen(from, to, 1)
}

#[test]
fn extra_list_values_are_refused_with_their_location() {
    let e = refused(&replaced(
        "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0]",
        "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0, 1.0, 2.0]",
    ));
    assert_eq!(e.location.key(), Some("home"), "{e}");
    assert!(e.message.contains("has 8 values, expected 6"), "{e}");
    assert_eq!(
        (e.location.line(), e.location.column()),
        (Some(16), Some(8)),
        "{e}"
    );
    assert!(e.hint.contains("roll, pitch, yaw"), "{e}");

    let e = refused(&replaced(
        "d = [1.065, -1.155, 1.839]",
        "d = [1.065, -1.155, 1.839, 0.0]",
    ));
    assert_eq!(e.location.key(), Some("cable[1].anchor.d"), "{e}");
    assert!(e.message.contains("has 4 values, expected 3"), "{e}");
    assert!(
        e.location.line().is_some() && e.location.column().is_some(),
        "{e}"
    );

    let e = refused(&replaced(
        "accuracy = [0.0087266463, 0.0087266463, 0.0523598776]",
        "accuracy = [0.01, 0.0087266463, 0.0087266463, 0.0523598776]",
    ));
    assert_eq!(e.location.key(), Some("ahrs.accuracy"), "{e}");
    assert!(e.message.contains("has 4 values, expected 3"), "{e}");

    for (from, to, key) in [
        (
            "platform_anchor = [0.075, -0.075, 0.266]",
            "platform_anchor = [0.075, -0.075, 0.266, 1.0]",
            "cable[1].platform_anchor",
        ),
        (
            "center_of_gravity = [0.0, 0.0, 0.173]",
            "center_of_gravity = [0.0, 0.0]",
            "platform.center_of_gravity",
        ),
        (
            "inertia = [0.183961, 0.115448, 0.186434]",
            "inertia = [0.183961, 0.115448, 0.186434, 0.1]",
            "platform.inertia",
        ),
        (
            "k = [1.0, 0.0, 0.0], r = 0.030",
            "k = [1.0, 0.0, 0.0, 0.0], r = 0.030",
            "cable[1].anchor.k",
        ),
    ] {
        let e = refused(&replaced(from, to));
        assert_eq!(e.location.key(), Some(key), "{e}");
        assert!(e.message.contains("values, expected"), "{e}");
    }
}

#[test]
fn negative_ahrs_accuracy_is_refused() {
    let e = refused(&replaced(
        "accuracy = [0.0087266463, 0.0087266463, 0.0523598776]",
        "accuracy = [0.0087266463, -0.0087266463, 0.0523598776]",
    ));
    assert_eq!(e.location.key(), Some("ahrs.accuracy"), "{e}");
    assert!(
        e.message.contains("pitch accuracy must not be negative"),
        "{e}"
    );
}

#[test]
fn absurd_magnitudes_are_refused_with_the_range() {
    let e = refused(&replaced("r = 0.030", "r = 1e308"));
    assert_eq!(e.location.key(), Some("cable[1].anchor.r"), "{e}");
    assert!(
        e.message.contains("1e308 m is outside the plausible range"),
        "{e}"
    );
    assert!(e.message.contains("to 1 m"), "{e}");
    assert!(e.hint.contains("docs/robots.md"), "{e}");

    let e = refused(&replaced(
        "home = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0]",
        "home = [1e308, 0.0, 0.6, 0.0, 0.0, 0.0]",
    ));
    assert_eq!(e.location.key(), Some("home"), "{e}");
    assert!(e.message.contains("x = 1e308 m"), "{e}");
    assert!(!e.message.contains("00000000"), "readable magnitude: {e}");

    let e = refused(&replaced("mass = 12.992", "mass = 1e308"));
    assert_eq!(e.location.key(), Some("platform.mass"), "{e}");
    assert!(e.message.contains("plausible range"), "{e}");
}

/// Every numeric value of the shipped IRMA4U file, set in turn to a huge, a tiny and a
/// negative huge magnitude: the file is refused, or it loads into a robot whose
/// lengths at home are finite. Never a hang or a NaN.
#[test]
fn every_number_at_an_absurd_magnitude_is_refused_or_harmless() {
    let base: toml::Table = toml::from_str(&irma()).unwrap();
    // Paths to every number: (path of keys/indices).
    fn walk(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        match v {
            toml::Value::Float(_) | toml::Value::Integer(_) => out.push(path.clone()),
            toml::Value::Array(a) => {
                for (k, x) in a.iter().enumerate() {
                    path.push(k.to_string());
                    walk(x, path, out);
                    path.pop();
                }
            }
            toml::Value::Table(t) => {
                for (k, x) in t {
                    path.push(k.clone());
                    walk(x, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    fn at<'a>(v: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
        path.iter().fold(v, |v, k| match v {
            toml::Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
            toml::Value::Table(t) => t.get_mut(k).unwrap(),
            _ => unreachable!(),
        })
    }
    let root = toml::Value::Table(base);
    let mut paths = Vec::new();
    walk(&root, &mut Vec::new(), &mut paths);
    assert!(paths.len() > 100, "{} numbers", paths.len());
    let mut refused = 0;
    for p in &paths {
        if p.last().map(String::as_str) == Some("index") {
            continue;
        }
        for value in [1e308, -1e308, 1e-308, 1e30] {
            let mut v = root.clone();
            *at(&mut v, p) = toml::Value::Float(value);
            let text = toml::to_string(&v).unwrap();
            match Robot::from_toml_str(&text, "t.toml") {
                Err(e) => {
                    refused += 1;
                    assert!(!e.to_string().contains("NaN"), "{p:?} = {value}: {e}");
                }
                Ok(r) => {
                    let l = r.cable_lengths(r.home()).unwrap();
                    assert!(
                        l.iter().all(|x| x.is_finite()),
                        "{p:?} = {value}: lengths {l:?}"
                    );
                }
            }
        }
    }
    assert!(refused > 100, "{refused} refused");
}

#[test]
fn coincident_platform_anchors_are_refused() {
    let mut t = irma();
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
    let e = refused(&t);
    assert_eq!(e.location.key(), Some("cable[4].platform_anchor"), "{e}");
    assert!(e.message.contains("all 4 platform anchors coincide"), "{e}");
    assert!(e.message.contains("zero stiffness"), "{e}");
    assert!(e.location.line().is_some(), "{e}");
}

#[test]
fn missing_actuated_hint_lists_one_name_per_cable() {
    // A 3-cable robot: drop cable 4 and `actuated`.
    let t = irma();
    let cut = t.rfind("[[cable]]").unwrap();
    let t = t[..cut].replacen("actuated = [\"x\", \"y\", \"z\", \"yaw\"]", "", 1);
    let e = refused(&t);
    assert_eq!(e.location.key(), Some("actuated"), "{e}");
    assert!(
        e.hint
            .contains(r#"actuated = ["x", "y", "z"] with 3 names"#),
        "{e}"
    );
}

#[test]
fn shipped_robots_load() {
    for f in ["irma4u", "ipanema3", "robocrane"] {
        Robot::load(repo(&format!("robots/{f}.toml"))).unwrap();
    }
}

/// Every key a shipped robot file uses appears in `docs/robots.md`, and the page
/// marks the required top-level keys as required.
#[test]
fn robots_md_documents_every_shipped_key() {
    let doc = std::fs::read_to_string(repo("docs/robots.md")).unwrap();
    fn keys(v: &toml::Value, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    out.push(k.clone());
                    keys(x, out);
                }
            }
            toml::Value::Array(a) => a.iter().for_each(|x| keys(x, out)),
            _ => {}
        }
    }
    for f in std::fs::read_dir(repo("robots")).unwrap() {
        let f = f.unwrap().path();
        if f.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let v: toml::Value = toml::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        let mut all = Vec::new();
        keys(&v, &mut all);
        for k in all {
            let documented = doc.contains(&format!("{k} =")) || doc.contains(&format!("[{k}]"));
            assert!(
                documented,
                "{}: key `{k}` is not in docs/robots.md",
                f.display()
            );
        }
    }
    for k in ["name", "home", "platform", "cable"] {
        let line = doc
            .lines()
            .find(|l| {
                l.starts_with(&format!("{k} ="))
                    || l.starts_with(&format!("[{k}]"))
                    || l.starts_with(&format!("[[{k}]]"))
            })
            .unwrap_or_else(|| panic!("no line for `{k}`"));
        assert!(
            line.contains("required"),
            "`{k}` not marked required: {line}"
        );
    }
}

/// Geometry offsets go through the robot file's checks again: a radius pushed to
/// zero, platform anchors moved onto one point, and two cables moved onto the same
/// pair of points are refused with the file's messages; small offsets are accepted.
#[test]
fn geometry_offsets_are_checked_again() {
    use nalgebra::Vector3;
    use sheave_model::GeometryOffsets;
    let r = Robot::from_toml_str(&irma(), "irma4u.toml").unwrap();
    let n = r.cable_count();
    let zero = vec![Vector3::zeros(); n];
    let radius = vec![0.0; n];
    let apply = |pa: &[Vector3<f64>], fa: &[Vector3<f64>], pr: &[f64]| {
        r.with_geometry_offsets(
            &GeometryOffsets {
                platform_anchor: pa,
                frame_anchor: fa,
                pulley_radius: pr,
            },
            "test offsets",
        )
    };
    let mut small = zero.clone();
    small[0].x = 1e-3;
    let moved = apply(&small, &zero, &radius).unwrap();
    assert!(
        (moved.cables()[0].platform_anchor.x - r.cables()[0].platform_anchor.x - 1e-3).abs()
            < 1e-15
    );

    let r0 = match &r.cables()[0].anchor {
        sheave_model::FrameAnchor::SwivelPulley(p) => p.r,
        _ => panic!("IRMA4U has swivel pulleys"),
    };
    let mut shrink = radius.clone();
    shrink[0] = -r0;
    let e = apply(&zero, &zero, &shrink).unwrap_err();
    assert!(e.message.contains("pulley radius of cable 1"), "{e}");
    assert!(
        e.to_string().starts_with("test offsets, robot `irma4u`: "),
        "{e}"
    );

    let onto_one: Vec<Vector3<f64>> = r.cables().iter().map(|c| -c.platform_anchor).collect();
    let e = apply(&onto_one, &zero, &radius).unwrap_err();
    assert!(e.message.contains("platform anchors coincide"), "{e}");

    let mut pa = zero.clone();
    let mut fa = zero.clone();
    pa[1] = r.cables()[0].platform_anchor - r.cables()[1].platform_anchor;
    fa[1] = r.cables()[0].anchor.entry_point() - r.cables()[1].anchor.entry_point();
    let e = apply(&pa, &fa, &radius).unwrap_err();
    assert!(
        e.message
            .contains("cable 2 runs between the same frame and platform anchors as cable 1"),
        "{e}"
    );
}
