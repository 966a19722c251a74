//! `sheave`: pose estimation and simulation of cable-driven parallel robots from the
//! command line. Every error is one line on stderr and exit code 2.

mod check;
mod estimate;
mod progress;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Pose estimation and sim-to-real diagnosis for cable-driven parallel robots.
#[derive(Parser, Debug)]
#[command(name = "sheave", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a robot file and print a summary (class, cables, mass, and cable
    /// lengths, swivel and wrap angles at a pose).
    Check(check::CheckArgs),
    /// Estimate platform poses from a logged dataset.
    Estimate(estimate::EstimateArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Check(a) => check::run(a),
        Command::Estimate(a) => estimate::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}
