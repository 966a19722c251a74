//! `sheave reproduce <paper>`: the papers' experiments, run on the simulator. The
//! pipelines live in `sheave-experiments`; this front parses the options, calls them
//! and prints.

pub mod dclm;
pub mod diagnosis;
pub mod tension_aware;

use sheave_experiments::{Progress, Repo};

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

/// Where the shipped files are found: as given if they exist, else relative to the
/// checkout.
pub fn repo() -> Repo {
    Repo::at(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
}

/// Progress bars on a terminal's stderr.
pub const PROGRESS: Progress = Progress::Terminal;
