//! `rhythm daemon`: the real-time controller — learns the demonstration arriving on the input
//! port, drives the robot, and serves `rhythm ctl` — until SIGINT, SIGTERM or `rhythm ctl
//! shutdown`, with a final checkpoint. Everything it does is set in the `[daemon]` section of
//! config/rhythm.toml.

use super::ConfigArgs;
use anyhow::{Context, Result};
use rhythm_daemon::config::{LogConfig, LogFormat};
use rhythm_daemon::{Daemon, Options};
use std::io::IsTerminal as _;
use std::path::PathBuf;

/// Arguments of `rhythm daemon`.
#[derive(Debug, clap::Args)]
pub struct DaemonArgs {
    /// Continue replay from the store's checkpoint (after a crash, a kill -9 or a shutdown).
    #[arg(long)]
    pub resume: bool,
    /// Record every tick (inputs, Ω, Φ, lock, y, targets, joint state, mode, loop timing) to this
    /// MCAP file, which Foxglove opens.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Serve the recording's channels live to Foxglove on this address (the Foxglove WebSocket
    /// protocol), e.g. 127.0.0.1:8765; sets `daemon.foxglove.address`.
    #[arg(long, value_name = "HOST:PORT")]
    pub foxglove: Option<String>,
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// Installs the `tracing` subscriber on stderr as `[daemon.log]` says (RUST_LOG overrides the
/// level), with colours only when stderr is a terminal. A subscriber installed before (in the
/// same process) is kept.
pub fn init_logging(log: &LogConfig) -> Result<()> {
    let filter = match tracing_subscriber::EnvFilter::try_from_default_env() {
        Ok(f) => f,
        Err(_) => tracing_subscriber::EnvFilter::try_new(&log.level)
            .with_context(|| format!("`daemon.log.level`: `{}` is not a filter", log.level))?,
    };
    let builder = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(filter);
    let _ = match log.format {
        LogFormat::Plain => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
    Ok(())
}

/// Runs the daemon until it is stopped.
pub fn run(args: DaemonArgs) -> Result<()> {
    let mut config = args.config.load()?;
    if let Some(address) = &args.foxglove {
        config.daemon.foxglove.address = address.clone();
    }
    if let Some(record) = &args.record {
        rhythm_io::distinct(
            &super::daemon_inputs(&args.config, &config.daemon),
            &[("--record", record.as_path())],
        )?;
    }
    init_logging(&config.daemon.log)?;
    let options = Options {
        resume: args.resume,
        record: args.record,
        handle_signals: true,
    };
    let daemon = Daemon::bind(&config.daemon, &config.learner, options)?;
    let summary = daemon.run()?;
    tracing::info!(checkpoints = summary.checkpoints, "stopped");
    if let Some((path, ticks)) = summary.recorded {
        eprintln!("recording: {} ({ticks} ticks)", path.display());
    }
    Ok(())
}
