//! `rhythm demo --scenario kinesthetic|drumming`: the paper's other two demonstrations
//! (Sect. 5.3), each one command that starts the simulated arms and the daemon in this process,
//! teaches, replays, modulates, measures the simulated joints and writes `report.json`; the runs
//! and their checks are `rhythm_demo::kinesthetic`'s and `rhythm_demo::drumming`'s, and this
//! module reads the arguments, prints the checks and writes the report.
//!
//! Every scenario also checks that the joint server clamped no target (none beyond a limit).
//! The process exits non-zero when a check fails.

use super::demo::{DemoArgs, hand_text, options, prepare};
use anyhow::{Result, bail};
use rhythm_demo::{ScenarioReport, drumming, kinesthetic};
use rhythm_signals::HandParams;
use serde::Serialize;
use std::f64::consts::TAU;

/// Which demonstration `rhythm demo` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scenario {
    /// A mouse-like figure-8 in task space → the right hand.
    Figure8,
    /// Kinesthetic teaching: a simulated hand guides the arm; joint space.
    Kinesthetic,
    /// Two-handed drumming: both hands, task space, one common clock.
    Drumming,
}

/// Runs `--scenario kinesthetic` or `--scenario drumming`.
pub fn run(args: DemoArgs) -> Result<()> {
    match args.scenario {
        Scenario::Figure8 => super::demo::run(args),
        Scenario::Kinesthetic => run_kinesthetic(&args),
        Scenario::Drumming => run_drumming(&args),
    }
}

fn run_kinesthetic(args: &DemoArgs) -> Result<()> {
    let options = options(args);
    kinesthetic::check(&options)?;
    let config = args.config.load()?;
    let setup = prepare(args, &config, "kinesthetic")?;
    let teacher = kinesthetic::teacher(args.seed);
    let report = kinesthetic::run(setup, &options, |addrs| {
        println!(
            "rhythm demo --scenario kinesthetic: simulated HOAP-2, daemon (control {}); a simulated \
             hand guides the right arm (joints {:?}) at {} Hz ± {:.0} % tempo wander; the daemon \
             learns the measured joints in joint space",
            addrs.control,
            teacher.joints,
            teacher.frequency_hz,
            100.0 * teacher.wander
        );
    })?;
    let omega0 = report.figures.omega_learned;
    match (report.lock_s, report.settled_s) {
        (Some(l), Some(s)) => println!(
            "teaching: locked {l:.1} s after the hand took hold; settled at {s:.1} s; Ω learned \
             {omega0:.4} rad/s ({:.3} Hz)",
            omega0 / TAU
        ),
        _ => println!(
            "teaching: not settled within {:.0} s; replaying what was learned",
            args.lock_timeout
        ),
    }
    finish(args, &report)
}

fn run_drumming(args: &DemoArgs) -> Result<()> {
    let params = HandParams::default();
    let options = options(args);
    let config = args.config.load()?;
    let setup = prepare(args, &config, "drumming")?;
    let report = drumming::run(setup, &options, params, |addrs| {
        println!(
            "rhythm demo --scenario drumming: simulated HOAP-2, daemon (control {}); two hands \
             (devices 1 and 2) alternate on a vertical beat at {}; 4 DOF in task space → both \
             hands, one common clock",
            addrs.control,
            hand_text(&params)
        );
    })?;
    let omega0 = report
        .figures
        .omega_learned
        .first()
        .copied()
        .unwrap_or(f64::NAN);
    let demo_hz = report
        .figures
        .hands
        .first()
        .map_or(f64::NAN, |h| h.demonstration.frequency_hz);
    match (report.lock_s, report.settled_s) {
        (Some(l), Some(s)) => println!(
            "learning: locked {l:.1} s after the first sample; settled at {s:.1} s; Ω learned \
             {omega0:.4} rad/s ({:.3} Hz), the demonstration's {demo_hz:.3} Hz",
            omega0 / TAU
        ),
        _ => println!(
            "learning: not settled within {:.0} s; replaying what was learned",
            args.lock_timeout
        ),
    }
    finish(args, &report)
}

/// Prints the checks, writes the report, and fails if a check did.
fn finish<F: Serialize>(args: &DemoArgs, report: &ScenarioReport<F>) -> Result<()> {
    println!("\nchecks, measured on the simulated joints:");
    for c in &report.checks {
        println!(
            "  {:<6} {}: asked {:.4}, measured {:.4} (± {:.4})",
            if c.ok { "ok" } else { "FAILED" },
            c.what,
            c.asked,
            c.measured,
            c.tolerance,
        );
    }
    let path = args.out.join("report.json");
    rhythm_io::AtomicFile::write(&path, report.to_json()?.as_bytes())?;
    println!(
        "\nrecording: {}; report: {}",
        args.out.join("demo.mcap").display(),
        path.display()
    );
    if !report.ok {
        bail!("a check of the {} scenario failed", report.scenario);
    }
    Ok(())
}
