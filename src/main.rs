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
            eprintln!("rhythm: {}", causes(&e));
            if e.downcast_ref::<cli::learn::NotUsable>().is_some() {
                ExitCode::from(cli::learn::NOT_USABLE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// An error and its causes, `: `-joined, each cause left out when the text before it already
/// says it (an error whose message includes its source's).
fn causes(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::causes;

    #[test]
    fn a_cause_is_said_once() {
        let io = || std::io::Error::other("disk full");
        let says = anyhow::Error::new(io()).context("saving: disk full");
        assert_eq!(causes(&says), "saving: disk full");
        let hides = anyhow::Error::new(io())
            .context("saving")
            .context("rhythm daemon");
        assert_eq!(causes(&hides), "rhythm daemon: saving: disk full");
    }
}
