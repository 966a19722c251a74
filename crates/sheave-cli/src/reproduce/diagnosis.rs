//! `sheave reproduce diagnosis`: the sim-to-real gap diagnosis (docs/diagnosis.md)
//! checked on logs whose effect it is never told (`sheave_experiments::diagnosis`).

use sheave_experiments::Repo;
use sheave_experiments::diagnosis::{Inputs, run as suite};

/// Arguments of `sheave reproduce diagnosis`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A small subset (none, transmission_ratio, ahrs_bias, out-of-library) on fewer
    /// samples, for tests.
    #[arg(long)]
    pub quick: bool,
    /// Print one JSON object with the per-case results.
    #[arg(long)]
    pub json: bool,
    /// Replace the marked section of docs/diagnosis.md with the table.
    #[arg(long)]
    pub write_doc: bool,
    /// Random seed of the simulations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the suite and prints its table (or JSON).
pub fn run(a: &Args, repo: &Repo) -> Result<(), String> {
    let s = suite(
        &Inputs {
            quick: a.quick,
            seed: a.seed,
        },
        repo,
    )?;
    if a.write_doc {
        s.write_doc(&repo.file("docs/diagnosis.md")?)?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&s.json()).expect("json"));
    } else {
        out!("{}", s.text());
    }
    Ok(())
}
