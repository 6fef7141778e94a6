//! The subcommands: one module each, with its arguments and its `run`.

pub mod ctl;
mod ctl_status;
pub mod daemon;
pub mod demo;
pub mod feed;
pub mod learn;
pub mod plot;
pub mod recognize;
pub mod replay;
pub mod repro;
pub mod scenario;
pub mod sim;
pub mod soak;
pub mod urdf;
pub mod web;

use crate::config::{self, Config};
use anyhow::Result;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

/// A subcommand of `rhythm`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Learn a primitive from a recorded demonstration, tick by tick as the daemon does.
    Learn(learn::LearnArgs),
    /// Replay a learned primitive, optionally modulated, into a trace.
    Replay(replay::ReplayArgs),
    /// Draw a trace or a daemon recording: demonstration and learned output, Ω and the lock,
    /// Φ, kernel activations, the error, and x–y curves (SVG or PNG).
    Plot(plot::PlotArgs),
    /// Regenerate a figure of the paper with the learner, and print the measured numbers beside
    /// the paper's claims.
    Repro(repro::ReproArgs),
    /// Rank a library of primitives by the similarity of their weights to one primitive.
    Recognize(recognize::RecognizeArgs),
    /// Run the simulated HOAP-2 arms: a 1 kHz joint server that follows JointTargets over UDP
    /// and reports JointState.
    Sim(sim::SimArgs),
    /// Send a demonstration to the daemon: from stdin, a recording, a synthetic movement, a
    /// mouse or a Wii Remote.
    Feed(feed::FeedArgs),
    /// The real-time controller: learns the demonstration arriving over UDP, drives the robot,
    /// and obeys `rhythm ctl`.
    Daemon(daemon::DaemonArgs),
    /// Command a running daemon: mode, modulation, save, load, recognize, status, shutdown.
    Ctl(ctl::CtlArgs),
    /// The simulated arm, the daemon and a lossy feeder together under load, beside a bare timer
    /// probe: a JSON report, and a failure naming every bound that broke.
    Soak(soak::SoakArgs),
    /// The whole system in one command: the simulated arm, the daemon and a hand-like figure-8;
    /// learn, replay, modulate, and report.
    Demo(demo::DemoArgs),
    /// The simulated arm, the daemon and a web page: draw the demonstration in a browser with a
    /// mouse or a finger, watch the arm learn it, and command it from the page.
    Web(web::WebArgs),
    /// Write the URDF of the HOAP-2 arms generated from the robot model (config/hoap2.toml).
    Urdf(urdf::UrdfArgs),
}

impl Command {
    /// Runs the subcommand.
    pub fn run(self) -> Result<()> {
        match self {
            Command::Learn(a) => learn::run(a),
            Command::Replay(a) => replay::run(a),
            Command::Plot(a) => plot::run(a),
            Command::Repro(a) => repro::run(a),
            Command::Recognize(a) => recognize::run(a),
            Command::Sim(a) => sim::run(a),
            Command::Feed(a) => feed::run(a),
            Command::Daemon(a) => daemon::run(a),
            Command::Ctl(a) => ctl::run(a),
            Command::Demo(a) => demo::run(a),
            Command::Soak(a) => soak::run(a),
            Command::Web(a) => web::run(a),
            Command::Urdf(a) => urdf::run(a),
        }
    }
}

/// `--config FILE` and `--set KEY=VALUE`, shared by every subcommand that reads rhythm.toml.
#[derive(Debug, Clone, Args)]
pub struct ConfigArgs {
    /// Configuration file (TOML, the keys of config/rhythm.toml); defaults apply without one.
    #[arg(long, value_name = "FILE", global = true)]
    pub config: Option<PathBuf>,
    /// Override one key of the configuration, e.g. `--set learner.output.n=50`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", global = true)]
    pub sets: Vec<String>,
}

/// The files a daemon configuration reads (key file, robot model), beside `--config` itself,
/// as inputs for [`rhythm_io::distinct`].
pub fn daemon_inputs<'a>(
    args: &'a ConfigArgs,
    daemon: &'a rhythm_daemon::DaemonConfig,
) -> Vec<(&'static str, &'a Path)> {
    let mut inputs = Vec::new();
    if let Some(c) = &args.config {
        inputs.push(("--config", c.as_path()));
    }
    for (role, path) in [
        ("daemon.control.key_file", &daemon.control.key_file),
        ("daemon.robot.model", &daemon.robot.model),
    ] {
        if !path.as_os_str().is_empty() {
            inputs.push((role, path.as_path()));
        }
    }
    inputs
}

impl ConfigArgs {
    /// The configuration these arguments select.
    pub fn load(&self) -> Result<Config> {
        config::load(self.config.as_deref(), &self.sets)
    }
}
