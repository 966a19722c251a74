//! The crate graph of `docs/architecture.md` matches the code: its table of each
//! crate's direct dependencies on the other sheave crates is what the crates'
//! `Cargo.toml` files declare under `[dependencies]`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The sheave crates a manifest lists under `[dependencies]` (not dev or build).
fn declared(manifest: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    doc.get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| {
            d.keys()
                .filter(|k| k.as_str() == "sheave" || k.starts_with("sheave-"))
                .cloned()
                .collect()
        })
        .unwrap_or_default()
}

/// The table's rows: crate -> the crates it depends on.
fn documented() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(root().join("docs/architecture.md")).unwrap();
    let mut rows = BTreeMap::new();
    let mut in_table = false;
    for line in text.lines() {
        if line.starts_with("| crate | depends on |") {
            in_table = true;
            continue;
        }
        if in_table {
            if !line.starts_with('|') {
                break;
            }
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if cells[0].starts_with("---") {
                continue;
            }
            let name = cells[0].trim_matches('`').to_string();
            let deps = cells[1]
                .split(',')
                .map(|d| d.trim().trim_matches('`').to_string())
                .filter(|d| d.starts_with("sheave"))
                .collect();
            rows.insert(name, deps);
        }
    }
    rows
}

#[test]
fn the_documented_crate_graph_is_the_declared_one() {
    let doc = documented();
    let mut crates = BTreeMap::new();
    for entry in std::fs::read_dir(root().join("crates")).unwrap() {
        let dir = entry.unwrap().path();
        let manifest = dir.join("Cargo.toml");
        if manifest.exists() {
            let name = dir.file_name().unwrap().to_string_lossy().to_string();
            crates.insert(name, declared(&manifest));
        }
    }
    assert!(crates.len() >= 12, "found only {crates:?}");
    assert_eq!(
        doc.keys().collect::<Vec<_>>(),
        crates.keys().collect::<Vec<_>>(),
        "docs/architecture.md's table must list every crate once"
    );
    for (name, deps) in &crates {
        assert_eq!(
            &doc[name], deps,
            "docs/architecture.md says {name} depends on {:?}; its Cargo.toml says {deps:?}",
            doc[name]
        );
    }
}
