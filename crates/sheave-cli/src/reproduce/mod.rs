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
    /// The sheave checkout whose robots/, models/ and docs/ the reproduction reads
    /// (default: the current directory or the nearest folder above it holding them).
    /// Files given as paths that exist are read as given.
    #[arg(long, global = true, value_name = "DIR")]
    pub repo: Option<std::path::PathBuf>,
}

/// Runs the subcommand.
pub fn run(a: &ReproduceArgs) -> Result<(), String> {
    let repo = Repo::discover(a.repo.as_deref())?;
    match &a.paper {
        Paper::TensionAware(x) => tension_aware::run(x, &repo),
        Paper::Dclm(x) => dclm::run(x, &repo),
        Paper::Diagnosis(x) => diagnosis::run(x, &repo),
    }
}

/// Progress bars on a terminal's stderr.
pub const PROGRESS: Progress = Progress::Terminal;
