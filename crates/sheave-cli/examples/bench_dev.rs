//! Development driver for `sheave bench` until the CLI mounts the module: the same
//! arguments, `cargo run --release -p sheave-cli --example bench_dev -- --json`.

#[path = "../src/bench.rs"]
mod bench;

use clap::Parser;

/// `sheave bench` stand-in.
#[derive(Parser, Debug)]
struct Cli {
    #[command(flatten)]
    args: bench::BenchArgs,
}

fn main() -> std::process::ExitCode {
    match bench::run(&Cli::parse().args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            std::process::ExitCode::from(2)
        }
    }
}
