//! `sheave`: pose estimation and simulation of cable-driven parallel robots from the
//! command line. Every error is one line on stderr and exit code 2 (docs/cli.md).

// First: its `outln!` and `out!` macros are in scope in every module below.
#[macro_use]
mod io;

mod bench;
mod check;
mod diagnose;
mod estimate;
mod fit_errors;
mod progress;
mod reproduce;
mod simulate;

use clap::{Parser, Subcommand};
use std::io::Write as _;
use std::process::ExitCode;

/// Pose estimation and sim-to-real diagnosis for cable-driven parallel robots.
#[derive(Parser, Debug)]
#[command(name = "sheave", version, about, long_about = None)]
struct Cli {
    /// Replace output files that exist (never an input of the command).
    #[arg(long, global = true)]
    force: bool,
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
    /// Diagnose a log against the nominal model: where the gap lies, which effect
    /// explains it, how far it shrinks once added.
    Diagnose(diagnose::DiagnoseArgs),
    /// Identify tension-dependent error models (constant, linear, inverse, polynomial)
    /// from a dataset with ground truth.
    FitErrors(fit_errors::FitErrorsArgs),
    /// Simulate a robot along a trajectory and write the dataset (and the truth).
    Simulate(simulate::SimulateArgs),
    /// Time the pose solvers (the comparison with the levenberg-marquardt crate is
    /// `cargo run --release -p sheave-bench`).
    Bench(bench::BenchArgs),
    /// Reproduce a paper's experiment on the simulator and print its tables.
    Reproduce(reproduce::ReproduceArgs),
}

/// Restores the default SIGPIPE action, so that `sheave ... | head` ends quietly
/// like any Unix tool instead of panicking on a closed stdout (Rust ignores SIGPIPE).
#[cfg(unix)]
#[allow(unsafe_code)]
fn default_sigpipe() {
    // SAFETY: called once at start-up, before any thread exists; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn default_sigpipe() {}

pub use io::write_atomic;

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    io::set_force(cli.force);
    let result = match &cli.command {
        Command::Check(a) => check::run(a),
        Command::Estimate(a) => estimate::run(a),
        Command::Diagnose(a) => diagnose::run(a),
        Command::FitErrors(a) => fit_errors::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result.and_then(|()| io::flush_stdout()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            // Not `eprintln!`: a failing standard error must not turn into a panic.
            let _ = writeln!(std::io::stderr(), "error: {msg}");
            ExitCode::from(2)
        }
    }
}
