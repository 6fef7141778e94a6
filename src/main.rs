//! The `rhythm` command line: parses arguments and calls into the crates.

mod bundled;
mod cli;
mod config;

use clap::Parser;
use std::process::ExitCode;

/// Learns a periodic movement from a demonstration without being told its frequency, and
/// replays and modulates it on a robot (Gams, Ijspeert, Schaal and Lenarčič, 2009).
#[derive(Debug, Parser)]
#[command(name = "rhythm", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: cli::Command,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rhythm: {e:#}");
            if e.downcast_ref::<cli::learn::NotUsable>().is_some() {
                ExitCode::from(cli::learn::NOT_USABLE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
