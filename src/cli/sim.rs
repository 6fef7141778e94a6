//! `rhythm sim`: the simulated HOAP-2 joint server (the `rhythm-sim` crate) on UDP, until
//! Ctrl-C, SIGTERM or a `Shutdown` command; prints its report as JSON on exit.
//!
//! Settings, later ones winning: the built-in defaults, `--sim-config` (default
//! `config/sim.toml` if it exists), the dedicated flags (`--listen`, `--peer`, `--state-to`,
//! `--faults`, `--state-faults`, `--no-realtime`), then each `--set KEY=VALUE`. The robot is
//! `--config` (default `config/hoap2.toml`). Outside the repository, the shipped
//! `config/hoap2.toml` and `config/sim.toml` are built into the binary, and a line on stderr
//! says that they were used.

use std::io::{IsTerminal as _, Write as _};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use rhythm_robot::RobotModel;
use rhythm_sim::config::{push_from_pairs, sets_from_pairs};
use rhythm_sim::{Runtime, SimConfig};

const ROBOT_FILE: &str = "config/hoap2.toml";
const SIM_FILE: &str = "config/sim.toml";

/// Arguments of `rhythm sim`.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Robot model (the schema of config/hoap2.toml). Default: config/hoap2.toml, or the copy
    /// built into the binary when the working directory has none.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Simulator settings (the [sim] tables of config/sim.toml). Default: config/sim.toml, or
    /// the copy built into the binary when the working directory has none.
    #[arg(long = "sim-config", value_name = "FILE")]
    pub sim_config: Option<PathBuf>,
    /// UDP address to bind: targets and commands come here [network.listen, 127.0.0.1:7310].
    #[arg(long, value_name = "ADDR")]
    pub listen: Option<SocketAddr>,
    /// The only sender whose targets are accepted; port 0 for any port of that IP
    /// [network.peer, 127.0.0.1:0].
    #[arg(long, value_name = "ADDR")]
    pub peer: Option<SocketAddr>,
    /// Where to send JointState [network.state_to; default: the peer if its port is set, else
    /// the sender of the latest target].
    #[arg(long = "state-to", value_name = "ADDR")]
    pub state_to: Option<SocketAddr>,
    /// Faults injected into received targets, as KEY=VALUE pairs of [sim.faults], e.g.
    /// `drop=0.05,duplicate=0.01,reorder=0.01,delay_ms=20,jitter_ms=5,pause_ms=50,pause_every_ms=5000,seed=7`.
    #[arg(long, value_name = "K=V,...")]
    pub faults: Option<String>,
    /// Faults injected into sent states, as KEY=VALUE pairs of [sim.state_faults].
    #[arg(long = "state-faults", value_name = "K=V,...")]
    pub state_faults: Option<String>,
    /// An external push: `joint=J,torque=NM,duration_ms=MS,at_ms=MS[,every_ms=MS]` (joint 0-7,
    /// simulated time since start); repeatable, in addition to the file's [[sim.push]].
    #[arg(long = "push", value_name = "K=V,...")]
    pub pushes: Vec<String>,
    /// Do not ask for SCHED_FIFO and mlockall [timing.realtime = false].
    #[arg(long = "no-realtime")]
    pub no_realtime: bool,
    /// Override one key of the simulator settings, e.g. `--set watchdog.hold_after_ms=50`;
    /// repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Also write the final report (JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
}

/// Reads `given`, else `default` (from the working directory, or the copy built in).
fn read_or_default(given: Option<&Path>, default: &str) -> Result<(String, String)> {
    let path = given.unwrap_or(Path::new(default));
    let text =
        crate::bundled::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    Ok((text, path.display().to_string()))
}

fn load(args: &SimArgs) -> Result<(RobotModel, SimConfig)> {
    let (text, origin) = read_or_default(args.config.as_deref(), ROBOT_FILE)?;
    let model = RobotModel::from_toml_str(&text).map_err(|e| anyhow!("{origin}: {e}"))?;
    let mut sets = Vec::new();
    if let Some(a) = args.listen {
        sets.push(format!("network.listen={a}"));
    }
    if let Some(a) = args.peer {
        sets.push(format!("network.peer={a}"));
    }
    if let Some(a) = args.state_to {
        sets.push(format!("network.state_to={a}"));
    }
    if let Some(f) = &args.faults {
        sets.extend(sets_from_pairs("faults", f));
    }
    if let Some(f) = &args.state_faults {
        sets.extend(sets_from_pairs("state_faults", f));
    }
    if args.no_realtime {
        sets.push("timing.realtime=false".to_owned());
    }
    sets.extend(args.sets.iter().cloned());
    let (text, origin) = read_or_default(args.sim_config.as_deref(), SIM_FILE)?;
    let mut config = SimConfig::from_toml_with_sets(Some((text.as_str(), origin.as_str())), &sets)?;
    for p in &args.pushes {
        config.push.push(push_from_pairs(p)?);
    }
    Ok((model, config))
}

/// Runs the simulated joint server until stopped; prints the report.
pub fn run(args: SimArgs) -> Result<()> {
    // Another subcommand may have installed a subscriber already; then that one logs.
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .try_init();
    if let Some(report) = &args.report {
        let mut inputs = Vec::new();
        for (role, given) in [
            ("--config", &args.config),
            ("--sim-config", &args.sim_config),
        ] {
            if let Some(p) = given {
                inputs.push((role, p.as_path()));
            }
        }
        rhythm_io::distinct(&inputs, &[("--report", report.as_path())])?;
    }
    let (model, config) = load(&args)?;
    let stop = rhythm_rt::signal::stop_on_signals().context("cannot install signal handlers")?;
    let runtime = Runtime::bind(&model, &config)?;
    let thread = runtime.spawn(stop)?;
    let report = thread
        .join()
        .map_err(|_| anyhow!("the simulator thread panicked"))??;
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &args.report {
        rhythm_io::AtomicFile::write(path, format!("{json}\n").as_bytes())
            .context("cannot write the report")?;
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "{json}")?;
    Ok(())
}
