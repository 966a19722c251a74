//! docs/error-models.md defines the error-model files: every key any shipped
//! `models/*.toml` uses, and every built-in channel and model type, appears there.

use std::collections::BTreeSet;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn keys(prefix: &str, v: &toml::Value, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                out.insert(k.clone());
                if k == "type"
                    && let toml::Value::String(s) = v
                {
                    out.insert(s.clone());
                }
                keys(&format!("{prefix}{k}."), v, out);
            }
        }
        toml::Value::Array(a) => a.iter().for_each(|v| keys(prefix, v, out)),
        _ => {}
    }
}

#[test]
fn every_key_of_the_shipped_error_models_is_documented() {
    let doc = std::fs::read_to_string(root().join("docs/error-models.md")).unwrap();
    let mut all = BTreeSet::new();
    let mut files = 0;
    for e in std::fs::read_dir(root().join("models")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let v: toml::Value = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            keys("", &v, &mut all);
            files += 1;
        }
    }
    assert!(files >= 6, "{files} model files");
    // The built-in types, shipped or not.
    for t in [
        "cable_length",
        "swivel_angle",
        "laser_length",
        "ahrs_roll",
        "ahrs_pitch",
        "ahrs_yaw",
        "constant",
        "linear",
        "inverse",
        "polynomial",
        "offset",
        "coefficients",
    ] {
        all.insert(t.to_string());
    }
    let missing: Vec<&String> = all
        .iter()
        .filter(|k| !doc.contains(&format!("`{k}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "keys missing from docs/error-models.md: {missing:?}"
    );
}
