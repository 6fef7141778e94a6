//! `rhythm web`: the simulated arm, the daemon and the browser page in one command. Open the
//! printed URL, draw a periodic movement with a mouse, a pen or a finger, and watch the arm
//! learn it; the page's buttons and sliders command the daemon. Runs until SIGINT or SIGTERM.

use super::ConfigArgs;
use super::daemon::init_logging;
use anyhow::{Context, Result, anyhow};
use crossbeam_channel::Receiver;
use rhythm_daemon::config::LogConfig;
use rhythm_daemon::daemon::Addrs;
use rhythm_daemon::{Daemon, TickRecord};
use rhythm_robot::RobotModel;
use rhythm_web::{Web, WebConfig, WebHandle};
use std::io::Write as _;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// How far behind the loop's clock the learner runs at least (`daemon.input.delay_ms`), ms.
const PAGE_DELAY_MS: f64 = 100.0;

/// Arguments of `rhythm web`.
#[derive(Debug, clap::Args)]
pub struct WebArgs {
    /// Where the page is served (HTTP and WebSocket).
    #[arg(long, default_value_t = SocketAddr::from(([127, 0, 0, 1], rhythm_web::DEFAULT_PORT)), value_name = "ADDR")]
    pub listen: SocketAddr,
    /// A host name the page is also reached by (besides IP addresses and localhost); repeatable.
    #[arg(long = "origin", value_name = "HOST")]
    pub origins: Vec<String>,
    /// Directory for the store (the checkpoint, saved primitives).
    #[arg(long, default_value = "out/web", value_name = "DIR")]
    pub out: PathBuf,
    /// Record every tick to this MCAP file.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// Serves the page for `daemon` (bound, not yet running) on `listen`: pointer samples to its
/// input port as device [`rhythm_web::DEFAULT_DEVICE`], commands signed with `key`, the live
/// view from its tap; prints the URL.
pub fn serve(
    listen: SocketAddr,
    origins: &[String],
    daemon: &mut Daemon,
    key: Option<rhythm_wire::ControlKey>,
    model: RobotModel,
) -> Result<WebHandle> {
    let addrs = daemon.addrs();
    let web = page(listen, origins, addrs, key, model, daemon.watch(256))?;
    println!(
        "rhythm web: open {} — draw on the page; its samples go to the daemon's input {} as \
         device {}, channels 0 (x) and 1 (y)",
        web.url(),
        addrs.input,
        rhythm_web::DEFAULT_DEVICE
    );
    let _ = std::io::stdout().flush();
    Ok(web)
}

/// The page for the daemon at `addrs`.
fn page(
    listen: SocketAddr,
    origins: &[String],
    addrs: Addrs,
    key: Option<rhythm_wire::ControlKey>,
    model: RobotModel,
    tap: Receiver<TickRecord>,
) -> Result<WebHandle> {
    let mut config = WebConfig::new(listen, addrs.input, addrs.control);
    config.key = key;
    config.names = origins.to_vec();
    config.model = model;
    Ok(Web::bind(config)?.spawn(Some(tap))?)
}

/// Runs the simulated arm, the daemon and the page until SIGINT or SIGTERM.
pub fn run(args: WebArgs) -> Result<()> {
    let mut config = args.config.load()?;
    let store = args.out.join("store");
    let checkpoint = store.join(rhythm_daemon::daemon::CHECKPOINT);
    let mut outputs = vec![("the checkpoint", checkpoint.as_path())];
    if let Some(r) = &args.record {
        outputs.push(("--record", r.as_path()));
    }
    rhythm_io::distinct(
        &super::daemon_inputs(&args.config, &config.daemon),
        &outputs,
    )
    .context("--out")?;
    let quiet = LogConfig {
        level: "warn".to_owned(),
        ..config.daemon.log.clone()
    };
    init_logging(&quiet)?;
    // The page's socket first: a port in use fails before anything starts.
    let probe = std::net::TcpListener::bind(args.listen)
        .with_context(|| format!("cannot serve the page on {} (--listen)", args.listen))?;
    drop(probe);
    // A browser's events reach the daemon later and less evenly than a feeder's datagrams
    // (a frame's events at once, a phone's Wi-Fi): the learner runs further behind, so that
    // it interpolates between samples that have arrived rather than holding the newest.
    let input = &mut config.daemon.input;
    input.delay_ms = input.delay_ms.max(PAGE_DELAY_MS.min(0.5 * input.stale_ms));
    let mut daemon = config.daemon.clone();
    rhythm_demo::rig::hand_dofs(&mut daemon);
    let setup = rhythm_demo::Setup {
        model: super::demo::model(&daemon)?,
        daemon,
        learner: config.learner.clone(),
        store,
        recording: args.record.clone(),
    };
    let mut started = rhythm_demo::rig::start(setup, rhythm_sim::SimConfig::default(), true)?;
    let tap = started
        .tap
        .take()
        .ok_or_else(|| anyhow!("the daemon gave no tap"))?;
    let web = page(
        args.listen,
        &args.origins,
        started.addrs,
        started.control.key.clone(),
        started.model.clone(),
        tap,
    )?;
    println!(
        "rhythm web: open {} — simulated HOAP-2 (joint server {}), daemon (input {}, control {}); \
         draw a periodic movement, watch the arm learn it; Ctrl-C stops",
        web.url(),
        started.sim_addr,
        started.addrs.input,
        started.addrs.control
    );
    let _ = std::io::stdout().flush();
    while started.rig.running() {
        std::thread::sleep(Duration::from_millis(100));
    }
    web.shutdown();
    let (summary, _) = started.rig.stop();
    if let Some(Some((path, ticks))) = summary.map(|s| s.recorded) {
        eprintln!("recording: {} ({ticks} ticks)", path.display());
    }
    Ok(())
}
