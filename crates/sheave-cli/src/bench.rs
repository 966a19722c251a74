//! `sheave bench [--json] [--samples N] [--robots DIR] [--models DIR]`: times sheave's
//! pose solvers (IRMA4U Gauss-Newton and Levenberg-Marquardt, IPAnema 3 Gauss-Newton)
//! on random samples; `--effects` times effect-aware solves; `--count WORKLOAD` runs
//! untimed passes for an instruction count under callgrind (docs/estimation.md,
//! "Performance"). The comparison with the `levenberg-marquardt` crate is the
//! separate `sheave-bench` binary (crates/sheave-bench), so this binary does not link
//! the peer. The harness is `sheave_experiments::bench`.

use sheave_experiments::bench::{self, Options, effects};
use std::path::PathBuf;

/// Arguments of `sheave bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Random poses per robot; every solver solves each from the same start.
    #[arg(long, default_value_t = 1000, value_parser = bench::parse_count)]
    pub samples: usize,
    /// Directory holding irma4u.toml and ipanema3.toml (default: ./robots, else the
    /// checkout's robots/).
    #[arg(long)]
    pub robots: Option<PathBuf>,
    /// Directory holding irma4u-constant.toml and ipanema3-lengths.toml (default:
    /// ./models, else the checkout's models/).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Timed passes over all samples, the solvers interleaved.
    #[arg(long, default_value_t = 30, value_parser = bench::parse_count)]
    pub rounds: usize,
    /// Measurement noise in units of each channel's expected error e_i (0: noise-free).
    #[arg(long, default_value_t = 1.0)]
    pub noise: f64,
    /// Seed of the sample generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time effect-aware solves instead: no effects, each supported effect alone, all.
    #[arg(long)]
    pub effects: bool,
    /// Instead of timing, run `--rounds` untimed passes of one workload over the
    /// samples, for an instruction count under callgrind (docs/estimation.md,
    /// "Performance"): `gn`, `lm` (IRMA4U), `ipanema3` (GN), `eval` (one evaluation
    /// of IRMA4U's residuals and rows per sample), `none` (the setup alone).
    #[arg(long, value_name = "WORKLOAD")]
    pub count: Option<String>,
}

/// Runs the benchmark and prints its figures.
pub fn run(args: &BenchArgs) -> Result<(), String> {
    let opts = Options {
        samples: args.samples,
        robots: args.robots.clone(),
        models: args.models.clone(),
        rounds: args.rounds,
        noise: args.noise,
        seed: args.seed,
    };
    let (text, json) = if args.effects {
        let r = effects::run(&opts)?;
        (r.text(), r.json())
    } else if let Some(what) = &args.count {
        outln!("{}", bench::count(&opts, what)?);
        return Ok(());
    } else {
        let r = bench::own(&opts)?;
        (r.text(), r.json())
    };
    if args.json {
        let text = serde_json::to_string_pretty(&json).map_err(|e| format!("bench: JSON: {e}"))?;
        outln!("{text}");
    } else {
        out!("{text}");
    }
    Ok(())
}
