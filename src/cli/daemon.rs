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
    /// Join the ROS 2 graph as a node (`[daemon.ros2]`): publish /joint_states, the targets and
    /// the learner's state, learn from /rhythm/demonstration.
    #[arg(long)]
    pub ros2: bool,
    /// Also serve the browser page (`rhythm web`'s) on this address: its pointer is a
    /// demonstration device (device 1, channels 0 and 1), its buttons and sliders command this
    /// daemon with its key.
    #[arg(long, value_name = "ADDR")]
    pub web: Option<std::net::SocketAddr>,
    /// A host name the page is also reached by (with --web); repeatable.
    #[arg(long = "origin", value_name = "HOST", requires = "web")]
    pub origins: Vec<String>,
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
    let mut daemon = Daemon::bind(&config.daemon, &config.learner, options)?;
    let web = match args.web {
        Some(listen) => Some(super::web::serve(
            listen,
            &args.origins,
            &mut daemon,
            page_key(&config.daemon)?,
            page_model(&config.daemon)?,
        )?),
        None => None,
    };
    let ros2 = &config.daemon.ros2;
    let node = if args.ros2 || ros2.enabled {
        let env = std::env::var("ROS_DOMAIN_ID").ok();
        let settings = rhythm_ros2::Settings {
            config: ros2.clone(),
            domain: ros2.domain(env.as_deref())?,
            dofs: config.daemon.input.dofs.clone(),
            joint_names: rhythm_robot::JOINT_NAMES.map(str::to_owned).to_vec(),
            period_ns: (config.learner.dt * 1e9).round() as u64,
        };
        Some(rhythm_ros2::start(settings, daemon.tap())?)
    } else {
        None
    };
    let summary = daemon.run()?;
    drop(web);
    if let Some(node) = node {
        let s = node.join();
        tracing::info!(
            ticks = s.ticks,
            publish_errors = s.publish_errors,
            cpu_us_per_tick = s.publish_cpu_ns as f64 / 1e3 / s.ticks.max(1) as f64,
            demonstrations = s.demonstrations,
            refused = s.refused,
            dropped = s.dropped,
            "ROS 2 node stopped"
        );
    }
    tracing::info!(checkpoints = summary.checkpoints, "stopped");
    if let Some((path, ticks)) = summary.recorded {
        eprintln!("recording: {} ({ticks} ticks)", path.display());
    }
    Ok(())
}

/// The control key the page signs with (the daemon's own).
fn page_key(d: &rhythm_daemon::DaemonConfig) -> Result<Option<rhythm_wire::ControlKey>> {
    if d.control.key_file.as_os_str().is_empty() {
        return Ok(None);
    }
    rhythm_daemon::control::read_key(&d.control.key_file)
        .map(Some)
        .map_err(|e| anyhow::anyhow!("daemon.control.key_file: {e}"))
}

/// The arm the page draws (the daemon's model).
fn page_model(d: &rhythm_daemon::DaemonConfig) -> Result<rhythm_robot::RobotModel> {
    if d.robot.model.as_os_str().is_empty() {
        return Ok(rhythm_robot::RobotModel::hoap2());
    }
    let text = std::fs::read_to_string(&d.robot.model)
        .with_context(|| format!("{}: cannot read", d.robot.model.display()))?;
    Ok(rhythm_robot::RobotModel::from_toml_str(&text)?)
}
