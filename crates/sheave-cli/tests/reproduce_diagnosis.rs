//! `sheave reproduce diagnosis --quick --json`: the diagnosis, never told the truth,
//! names the right effect and verdict on the quick subset (noise only, a transmission
//! ratio error, an AHRS bias, and a periodic drum error outside the library), as
//! scored by the command (`docs/diagnosis.md`, "Checked on data whose effect was
//! withheld"). A few seconds in release.

use std::process::Command;

#[test]
fn quick_suite_finds_the_right_effects_and_verdicts() {
    let out = Command::new(env!("CARGO_BIN_EXE_sheave"))
        .args(["reproduce", "diagnosis", "--quick", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sheave reproduce diagnosis --quick --json failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cases = v["cases"].as_array().expect("cases");
    let names: Vec<&str> = cases.iter().map(|c| c["case"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "none",
            "transmission_ratio",
            "ahrs_bias",
            "drum (outside the library)"
        ]
    );
    let mut bad = Vec::new();
    for c in cases {
        let name = c["case"].as_str().unwrap();
        for key in ["effect_right", "verdict_right"] {
            if c[key] != serde_json::Value::Bool(true) {
                bad.push(format!(
                    "{name}: {key} is {} (verdict {}, found {})",
                    c[key], c["verdict"], c["found"]
                ));
            }
        }
    }
    assert!(bad.is_empty(), "\n{}", bad.join("\n"));
    let verdict = |k: usize| cases[k]["verdict"].as_str().unwrap();
    assert_eq!(verdict(0), "none");
    assert_eq!(cases[1]["found"][0]["type"], "transmission_ratio");
    assert_eq!(cases[1]["found"][0]["cables"], serde_json::json!([2]));
    assert_eq!(cases[2]["found"][0]["type"], "ahrs_bias");
    assert!(
        ["unexplained", "partly_explained"].contains(&verdict(3)),
        "drum: {}",
        verdict(3)
    );
}
