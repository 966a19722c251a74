//! `sheave reproduce <paper>`: the papers' experiments, run on the simulator.

pub mod dclm;
pub mod diagnosis;
pub mod tension_aware;

use std::path::{Path, PathBuf};

/// Which reproduction.
#[derive(clap::Subcommand, Debug)]
pub enum Paper {
    /// The tension-aware error-models paper on IRMA4U: Tables 1 and 2.
    TensionAware(tension_aware::Args),
    /// The DCLM paper on IPAnema 3: Table 4, Figs. 6-7 (--realtime: 1 ms controller).
    Dclm(dclm::Args),
    /// The sim-to-real gap diagnosis scored on simulated logs (docs/diagnosis.md).
    Diagnosis(diagnosis::Args),
}

/// Arguments of `sheave reproduce`.
#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    #[command(subcommand)]
    /// The paper.
    pub paper: Paper,
}

/// Runs the subcommand.
pub fn run(a: &ReproduceArgs) -> Result<(), String> {
    match &a.paper {
        Paper::TensionAware(x) => tension_aware::run(x),
        Paper::Dclm(x) => dclm::run(x),
        Paper::Diagnosis(x) => diagnosis::run(x),
    }
}

/// Resolves a shipped file: as given if it exists, else relative to the checkout
/// (so the command works from any folder of the repository).
pub fn shipped(path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.exists() {
        return p.to_path_buf();
    }
    let alt = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path);
    if alt.exists() { alt } else { p.to_path_buf() }
}
