//! Every key a shipped scenario or trajectory file uses is documented: it appears, in
//! backticks, in docs/simulator.md or docs/effects.md.

use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn keys(v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                out.push(k.clone());
                keys(v, out);
            }
        }
        toml::Value::Array(a) => a.iter().for_each(|v| keys(v, out)),
        _ => {}
    }
}

#[test]
fn every_key_of_the_shipped_scenarios_and_trajectories_is_documented() {
    let docs = std::fs::read_to_string(repo("docs/simulator.md")).unwrap()
        + &std::fs::read_to_string(repo("docs/effects.md")).unwrap();
    let mut missing = Vec::new();
    let mut files = 0;
    for dir in ["models/scenarios", "models/trajectories"] {
        for e in std::fs::read_dir(repo(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_none_or(|x| x != "toml") {
                continue;
            }
            files += 1;
            let v: toml::Value = toml::from_str(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let mut ks = Vec::new();
            keys(&v, &mut ks);
            // Type tags and enum values are keys' values, documented as such.
            if let Some(t) = v.get("type").and_then(|t| t.as_str()) {
                ks.push(t.to_string());
            }
            for k in ks {
                let documented = [format!("`{k}`"), format!("`[{k}]`"), format!("`[[{k}]]`")]
                    .iter()
                    .any(|d| docs.contains(d.as_str()));
                if !documented {
                    missing.push(format!("{}: `{k}`", p.display()));
                }
            }
        }
    }
    assert!(files > 30, "found {files} shipped files");
    missing.sort();
    missing.dedup();
    assert!(
        missing.is_empty(),
        "undocumented keys:\n{}",
        missing.join("\n")
    );
}
