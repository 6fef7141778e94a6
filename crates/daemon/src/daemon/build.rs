//! Construction: [`Daemon::bind`] validates the configuration, reads the model and the keys,
//! prepares the store and the learner and binds every socket; [`Daemon::spawn`] starts the loop,
//! recorder, bridge and I/O threads.

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread::JoinHandle;

use crossbeam_channel::Sender;
use rhythm_learner::{Learner, LearnerParams};
use rhythm_robot::RobotModel;
use rhythm_wire::ControlKey;
use tokio::sync::Notify;

use super::store::{self, CHECKPOINT, Store};
use super::supervisor::Supervisor;
use super::{Addrs, DaemonError, DaemonHandle, Options, Summary};
use crate::channels::Channels;
use crate::config::DaemonConfig;
use crate::control::{Gate, read_key};
use crate::controller::{Controller, Settings, check_learner};
use crate::live::Live;
use crate::record::{RecordError, Sinks};
use crate::runtime::{self, LoopShell, ShellParts, Timing};
use crate::snapshot::Snapshot;
use crate::watch::Watch;

/// Snapshot buffers per learner: enough for a checkpoint, a save and a recognise in flight.
const SNAPSHOTS: usize = 4;

/// The recorder thread: the ticks it wrote.
type RecorderThread = JoinHandle<Result<u64, RecordError>>;

/// A daemon with its sockets bound, not yet running.
#[derive(Debug)]
pub struct Daemon {
    config: DaemonConfig,
    model: RobotModel,
    key: Option<ControlKey>,
    robot_key: Option<ControlKey>,
    input: UdpSocket,
    control: UdpSocket,
    robot: UdpSocket,
    robot_addr: SocketAddr,
    learner: Box<Learner>,
    params: LearnerParams,
    options: Options,
    tap: Option<crate::tap::LoopTap>,
    watch: Option<Sender<crate::TickRecord>>,
    live: Option<Live>,
}

fn bind(what: &'static str, key: &'static str, addr: SocketAddr) -> Result<UdpSocket, DaemonError> {
    let socket = UdpSocket::bind(addr).map_err(|source| DaemonError::Bind {
        what,
        key,
        addr,
        hint: if source.kind() == std::io::ErrorKind::AddrInUse {
            " — is another rhythm daemon running? Stop it, or give this one other ports"
        } else {
            ""
        },
        source,
    })?;
    socket
        .set_nonblocking(true)
        .map_err(|source| DaemonError::Bind {
            what,
            key,
            addr,
            hint: "",
            source,
        })?;
    Ok(socket)
}

impl Daemon {
    /// Validates the configuration, binds every socket, reads the model and the key, prepares the
    /// store and the learner (resumed from the checkpoint with `options.resume`).
    pub fn bind(
        config: &DaemonConfig,
        params: &LearnerParams,
        options: Options,
    ) -> Result<Self, DaemonError> {
        params.validate()?;
        config.validate(params.dt)?;
        let model = if config.robot.model.as_os_str().is_empty() {
            RobotModel::hoap2()
        } else {
            let path = &config.robot.model;
            let text = std::fs::read_to_string(path).map_err(|source| DaemonError::ModelRead {
                path: path.clone(),
                source,
            })?;
            RobotModel::from_toml_str(&text).map_err(|source| DaemonError::Model {
                path: path.clone(),
                source,
            })?
        };
        let key = key_file("daemon.control.key_file", &config.control.key_file)?;
        config.check_exposure(key.is_some())?;
        let robot_key = key_file("daemon.robot.key_file", &config.robot.key_file)?;
        let dir = &config.store.dir;
        std::fs::create_dir_all(dir).map_err(|source| DaemonError::Store {
            path: dir.clone(),
            source,
        })?;
        let n_dof = config.input.dofs.len();
        // The loop's period is the learner's dt (a resumed primitive brings its own).
        let (learner, params) = if options.resume {
            store::open(&dir.join(CHECKPOINT), n_dof, None).map_err(DaemonError::Resume)?
        } else {
            let learner = Learner::new(params, n_dof)?;
            check_learner(&learner, n_dof, (params.dt * 1e9).round() as u64)?;
            (learner, params.clone())
        };
        let net = &config.net;
        let input = bind("input samples", "net.input", net.input)?;
        let control = bind("control commands", "net.control", net.control)?;
        let robot = bind("joint states", "net.joint_state", net.joint_state)?;
        let live = match config.foxglove.addr()? {
            Some(addr) => {
                let channels = Channels::new(config.dof_names(), model.clone());
                let live = Live::start(addr, config.foxglove.backlog, channels.list())?;
                tracing::info!(address = %live.local_addr(), "Foxglove server listening");
                Some(live)
            }
            None => None,
        };
        Ok(Self {
            config: config.clone(),
            model,
            key,
            robot_key,
            input,
            control,
            robot,
            robot_addr: net.robot,
            learner: Box::new(learner),
            params,
            options,
            tap: None,
            watch: None,
            live,
        })
    }

    /// A side link for a bridge (the ROS 2 node): each tick's record out and input samples in,
    /// `daemon.ros2.queue` deep. The loop never waits on it.
    pub fn tap(&mut self) -> crate::tap::Tap {
        let (tap, link) = crate::tap::channel(self.config.ros2.queue);
        self.tap = Some(link);
        tap
    }

    /// The bound addresses.
    pub fn addrs(&self) -> Addrs {
        let local = |s: &UdpSocket, fallback| s.local_addr().unwrap_or(fallback);
        Addrs {
            input: local(&self.input, self.config.net.input),
            control: local(&self.control, self.config.net.control),
            joint_state: local(&self.robot, self.config.net.joint_state),
            foxglove: self.live.as_ref().map(Live::local_addr),
        }
    }

    /// Sends targets to `addr` instead of `daemon.net.robot` (for a joint server started after
    /// the daemon's sockets were bound, as `rhythm demo` does).
    pub fn set_robot(&mut self, addr: SocketAddr) {
        self.robot_addr = addr;
    }

    /// A live copy of every tick's record, at most `capacity` waiting: the loop offers each
    /// with `try_send` and drops it when the receiver is behind (or gone), never waiting.
    pub fn watch(&mut self, capacity: usize) -> crossbeam_channel::Receiver<crate::TickRecord> {
        let (tx, rx) = crossbeam_channel::bounded(capacity.max(1));
        self.watch = Some(tx);
        rx
    }

    /// Whether the learner starts replaying (resumed).
    pub fn resumed(&self) -> bool {
        self.options.resume
    }

    /// Starts the loop, the recorder and the I/O side.
    pub fn spawn(self) -> Result<DaemonHandle, DaemonError> {
        let addrs = self.addrs();
        let (config, options, robot_addr) = (self.config, self.options, self.robot_addr);
        let (params, learner, live) = (self.params, self.learner, self.live);
        let (input, control, robot) = (self.input, self.control, self.robot);
        let model = self.model;
        let settings = Settings::new(&config, params.dt);
        let timing = Timing {
            period_ns: settings.period_ns,
            offset_ns: config.timing.offset_us * 1000,
            spin_ns: config.timing.spin_us * 1000,
            realtime: config.timing.realtime(),
        };
        let snapshots = snapshot_pool(&learner);
        let kernel_timestamps = rhythm_rt::net::enable_timestamps(&input).is_ok()
            && rhythm_rt::net::enable_timestamps(&robot).is_ok();
        let controller = Controller::new(&config, settings.clone(), &model, learner)?;
        let (command_tx, command_rx) = crossbeam_channel::bounded(64);
        let (event_tx, event_rx) = crossbeam_channel::bounded(256);

        let mut recorder: Option<(Option<PathBuf>, RecorderThread)> = None;
        let record_tx = if options.record.is_some() || live.is_some() {
            if let Some(path) = &options.record {
                // Fail now, not in the thread, if the file cannot be created.
                std::fs::File::create(path).map_err(|source| RecordError::Io {
                    path: path.clone(),
                    source,
                })?;
            }
            let (tx, rx) = crossbeam_channel::bounded(config.record.queue);
            let (mono, wall) = (
                rhythm_rt::time::monotonic_ns(),
                rhythm_rt::time::realtime_ns(),
            );
            let channels = Channels::new(config.dof_names(), model.clone());
            let sinks = Sinks {
                file: options
                    .record
                    .clone()
                    .map(|p| (p, config.record.compression)),
                live,
            };
            let handle = std::thread::Builder::new()
                .name("rhythm-record".into())
                .spawn(move || crate::record::record(&channels, sinks, rx, mono, wall))
                .map_err(spawn("the recorder"))?;
            recorder = Some((options.record.clone(), handle));
            Some(tx)
        } else {
            None
        };
        let shell = LoopShell::new(ShellParts {
            controller,
            input,
            robot,
            robot_addr,
            input_allow: config.input_allowlist(),
            max_per_tick: config.net.max_datagrams_per_tick,
            commands: command_rx,
            events: event_tx,
            record: record_tx,
            snapshots,
            kernel_timestamps,
        });
        let mut shell = match self.tap {
            Some(tap) => shell.with_tap(tap),
            None => shell,
        };
        if let Some(watch) = self.watch {
            shell.set_watch(watch);
        }
        let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel(1);
        let loop_thread = std::thread::Builder::new()
            .name("rhythm-loop".into())
            .spawn(move || runtime::run(shell, timing, ready_tx))
            .map_err(spawn("the loop thread"))?;
        ready_rx.recv().map_err(|_| DaemonError::LoopEnded)??;

        let (bridge_tx, bridge_rx) = tokio::sync::mpsc::channel(256);
        std::thread::Builder::new()
            .name("rhythm-bridge".into())
            .spawn(move || {
                for event in event_rx.iter() {
                    if bridge_tx.blocking_send(event).is_err() {
                        break;
                    }
                }
            })
            .map_err(spawn("the event bridge"))?;

        let stop = Arc::new(Notify::new());
        let stop_io = stop.clone();
        control
            .set_nonblocking(true)
            .map_err(DaemonError::ControlSocket)?;
        let floor = crate::client::next_counter();
        let gate = Gate::new(config.allowlist(), self.key, floor);
        let supervisor = Supervisor {
            names: config.dof_names(),
            store: Store::new(config.store.dir.clone()),
            n_dof: config.input.dofs.len(),
            period_ns: settings.period_ns,
            params,
            gate,
            commands: command_tx,
            pending: Vec::new(),
            next_id: 1,
            stopping: false,
            final_status: None,
            watch: Watch::new(config.dof_names(), addrs.joint_state),
            handle_signals: options.handle_signals,
            robot_control: match config.robot.control.trim() {
                // A joint server given after binding (`set_robot`) serves control there too.
                "" => robot_addr,
                _ => config.robot_control()?,
            },
            robot_key: self.robot_key,
            robot_faults: 0,
            teaching: false,
        };
        let io_thread = std::thread::Builder::new()
            .name("rhythm-io".into())
            .spawn(move || -> Result<Summary, DaemonError> {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .map_err(spawn("tokio"))?;
                let mut supervisor = supervisor;
                let served = rt.block_on(supervisor.serve(control, bridge_rx, stop_io));
                let shell = loop_thread.join().map_err(|_| DaemonError::Panicked {
                    what: "the loop thread",
                })?;
                drop(shell);
                let mut summary = Summary {
                    checkpoints: supervisor.store.checkpoints(),
                    recorded: None,
                    final_status: supervisor.final_status.take(),
                };
                if let Some((path, handle)) = recorder {
                    let ticks = handle.join().map_err(|_| DaemonError::Panicked {
                        what: "the recorder",
                    })??;
                    if let Some(path) = path {
                        tracing::info!(path = %path.display(), ticks, "recording written");
                        summary.recorded = Some((path, ticks));
                    }
                }
                served?;
                Ok(summary)
            })
            .map_err(spawn("the I/O thread"))?;
        tracing::info!(
            input = %addrs.input, control = %addrs.control, joint_state = %addrs.joint_state,
            robot = %robot_addr, "daemon running"
        );
        Ok(DaemonHandle {
            addrs,
            stop,
            thread: io_thread,
        })
    }

    /// Runs until SIGINT, SIGTERM or a `Shutdown` command.
    pub fn run(self) -> Result<Summary, DaemonError> {
        self.spawn()?.join()
    }
}

/// Turns a failed thread start into the error naming `what`.
fn spawn(what: &'static str) -> impl FnOnce(std::io::Error) -> DaemonError {
    move |source| DaemonError::Spawn { what, source }
}

/// The key in the file `path` names, if `path` is set; `key` is its configuration key.
fn key_file(key: &'static str, path: &Path) -> Result<Option<ControlKey>, DaemonError> {
    if path.as_os_str().is_empty() {
        return Ok(None);
    }
    read_key(path)
        .map(Some)
        .map_err(|source| DaemonError::Key { key, source })
}

/// A learner's snapshot buffers.
pub(super) fn snapshot_pool(learner: &Learner) -> Vec<Snapshot> {
    let mut pool = Vec::with_capacity(SNAPSHOTS);
    for _ in 0..SNAPSHOTS {
        pool.push(Snapshot::for_learner(learner));
    }
    pool
}
