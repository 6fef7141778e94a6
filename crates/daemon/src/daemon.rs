//! The daemon assembled: sockets bound, the loop thread, the recorder thread, and the tokio side
//! that serves control, writes checkpoints, saves, loads and recognises primitives, and shuts
//! everything down cleanly on SIGINT, SIGTERM or a `Shutdown` command.
//!
//! [`Daemon::bind`] binds every socket first, so a port in use is an error naming the port and
//! the key that sets it before any thread starts; [`Daemon::spawn`] starts the threads and
//! returns a [`DaemonHandle`].

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;
use rhythm_io::primitive_file;
use rhythm_learner::recognize::{Compare, rank};
use rhythm_learner::{Learner, LearnerParams, Primitive};
use rhythm_robot::RobotModel;
use rhythm_wire::{Command, ControlKey, MAX_DATAGRAM, Message, Reply, ReplyCode};
use serde_json::json;
use tokio::sync::Notify;

use crate::channels::Channels;
use crate::config::{ConfigError, DaemonConfig};
use crate::control::{Gate, read_key, reply_text};
use crate::controller::{Controller, ControllerError, Settings, check_learner};
use crate::live::{Live, LiveError};
use crate::record::{RecordError, Sinks};
use crate::runtime::{self, LoopCommand, LoopEvent, LoopShell, Purpose, ShellParts, Timing};
use crate::snapshot::Snapshot;
use crate::watch::Watch;
use rhythm_rt::LogLimit;

/// The checkpoint's file name in the store.
pub const CHECKPOINT: &str = "checkpoint.json";

/// Snapshot buffers per learner: enough for a checkpoint, a save and a recognise in flight.
const SNAPSHOTS: usize = 4;

/// The recorder thread: the ticks it wrote.
type RecorderThread = JoinHandle<Result<u64, RecordError>>;

/// How `rhythm daemon` was started.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Continue replay from the store's checkpoint.
    pub resume: bool,
    /// Record every tick to this MCAP file.
    pub record: Option<PathBuf>,
    /// Stop cleanly on SIGINT and SIGTERM.
    pub handle_signals: bool,
}

/// Why the daemon could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// A socket could not be bound.
    #[error("cannot listen for {what} on {addr} (`daemon.{key}`): {source}{hint}")]
    Bind {
        /// What the socket is for.
        what: &'static str,
        /// The configuration key of its address.
        key: &'static str,
        /// The address.
        addr: SocketAddr,
        /// The OS error.
        source: std::io::Error,
        /// Advice.
        hint: &'static str,
    },
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Real-time scheduling was required and refused.
    #[error(transparent)]
    Realtime(#[from] rhythm_rt::RealtimeRefused),
    /// The robot model could not be read.
    #[error("robot model: {0}")]
    Model(String),
    /// The control key could not be read.
    #[error("control key: {0}")]
    Key(String),
    /// The store could not be used.
    #[error("store {path}: {source}")]
    Store {
        /// The directory.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// `--resume` found nothing usable.
    #[error("cannot resume: {0}")]
    Resume(String),
    /// The learner does not fit the configuration.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The learner's parameters are invalid.
    #[error("{0}")]
    Learner(String),
    /// The live Foxglove server could not start.
    #[error("{0}")]
    Live(#[from] LiveError),
    /// The recording failed.
    #[error("recording: {0}")]
    Record(#[from] RecordError),
    /// A thread failed.
    #[error("{0}")]
    Thread(String),
}

/// The addresses the daemon listens on (with the ports the OS chose for port 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Addrs {
    /// Input samples.
    pub input: SocketAddr,
    /// Control.
    pub control: SocketAddr,
    /// Joint states (targets are sent from here).
    pub joint_state: SocketAddr,
    /// The live Foxglove WebSocket server, if one runs.
    pub foxglove: Option<SocketAddr>,
}

/// What a daemon did, when it has stopped.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    /// Checkpoints written.
    pub checkpoints: u64,
    /// The recording and its tick count, if recording.
    pub recorded: Option<(PathBuf, u64)>,
    /// The last status JSON, taken while stopping.
    pub final_status: Option<String>,
}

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
        params
            .validate()
            .map_err(|e| DaemonError::Learner(e.to_string()))?;
        config.validate(params.dt)?;
        let model = if config.robot.model.as_os_str().is_empty() {
            RobotModel::hoap2()
        } else {
            let path = &config.robot.model;
            let text = std::fs::read_to_string(path)
                .map_err(|e| DaemonError::Model(format!("{}: {e}", path.display())))?;
            RobotModel::from_toml_str(&text)
                .map_err(|e| DaemonError::Model(format!("{}: {e}", path.display())))?
        };
        let key = if config.control.key_file.as_os_str().is_empty() {
            None
        } else {
            Some(read_key(&config.control.key_file).map_err(DaemonError::Key)?)
        };
        config.check_exposure(key.is_some())?;
        let robot_key = if config.robot.key_file.as_os_str().is_empty() {
            None
        } else {
            Some(
                read_key(&config.robot.key_file)
                    .map_err(|e| DaemonError::Key(format!("daemon.robot.key_file: {e}")))?,
            )
        };
        let dir = &config.store.dir;
        std::fs::create_dir_all(dir).map_err(|source| DaemonError::Store {
            path: dir.clone(),
            source,
        })?;
        let n_dof = config.input.dofs.len();
        let (learner, params) = if options.resume {
            let path = dir.join(CHECKPOINT);
            let p = primitive_file::load(&path).map_err(|e| DaemonError::Resume(e.to_string()))?;
            let learner = Learner::from_primitive(&p)
                .map_err(|e| DaemonError::Resume(format!("{}: {e}", path.display())))?;
            (learner, p.params)
        } else {
            let learner =
                Learner::new(params, n_dof).map_err(|e| DaemonError::Learner(e.to_string()))?;
            (learner, params.clone())
        };
        // The loop's period is the learner's dt (a resumed primitive brings its own).
        check_learner(&learner, n_dof, (params.dt * 1e9).round() as u64).map_err(|e| {
            if options.resume {
                DaemonError::Resume(e.to_string())
            } else {
                e.into()
            }
        })?;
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
        let Daemon {
            config,
            model,
            key,
            robot_key,
            input,
            control,
            robot,
            robot_addr,
            learner,
            params,
            options,
            tap,
            watch,
            live,
        } = self;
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
                .map_err(|e| DaemonError::Thread(format!("cannot start the recorder: {e}")))?;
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
        let mut shell = match tap {
            Some(tap) => shell.with_tap(tap),
            None => shell,
        };
        if let Some(watch) = watch {
            shell.set_watch(watch);
        }
        let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel(1);
        let loop_thread = std::thread::Builder::new()
            .name("rhythm-loop".into())
            .spawn(move || runtime::run(shell, timing, ready_tx))
            .map_err(|e| DaemonError::Thread(format!("cannot start the loop thread: {e}")))?;
        ready_rx
            .recv()
            .map_err(|_| DaemonError::Thread("the loop thread ended before starting".into()))??;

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
            .map_err(|e| DaemonError::Thread(format!("cannot start the event bridge: {e}")))?;

        let stop = Arc::new(Notify::new());
        let stop_io = stop.clone();
        control
            .set_nonblocking(true)
            .map_err(|e| DaemonError::Thread(e.to_string()))?;
        let floor = crate::client::next_counter();
        let gate = Gate::new(config.allowlist(), key, floor);
        let supervisor = Supervisor {
            names: config.dof_names(),
            store: config.store.dir.clone(),
            n_dof: config.input.dofs.len(),
            period_ns: settings.period_ns,
            params,
            gate,
            commands: command_tx,
            pending: Vec::new(),
            next_id: 1,
            checkpoints: 0,
            stopping: false,
            final_status: None,
            watch: Watch::new(config.dof_names(), addrs.joint_state),
            write_errors: LogLimit::new(Duration::from_secs(10)),
            handle_signals: options.handle_signals,
            robot_control: match config.robot.control.trim() {
                // A joint server given after binding (`set_robot`) serves control there too.
                "" => robot_addr,
                _ => config.robot_control()?,
            },
            robot_key,
            robot_faults: 0,
            teaching: false,
        };
        let io_thread = std::thread::Builder::new()
            .name("rhythm-io".into())
            .spawn(move || -> Result<Summary, DaemonError> {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .map_err(|e| DaemonError::Thread(format!("cannot start tokio: {e}")))?;
                let mut supervisor = supervisor;
                let served = rt.block_on(supervisor.serve(control, bridge_rx, stop_io));
                let shell = loop_thread
                    .join()
                    .map_err(|_| DaemonError::Thread("the loop thread panicked".into()))?;
                drop(shell);
                let mut summary = Summary {
                    checkpoints: supervisor.checkpoints,
                    recorded: None,
                    final_status: supervisor.final_status.take(),
                };
                if let Some((path, handle)) = recorder {
                    let ticks = handle
                        .join()
                        .map_err(|_| DaemonError::Thread("the recorder panicked".into()))??;
                    if let Some(path) = path {
                        tracing::info!(path = %path.display(), ticks, "recording written");
                        summary.recorded = Some((path, ticks));
                    }
                }
                served?;
                Ok(summary)
            })
            .map_err(|e| DaemonError::Thread(format!("cannot start the I/O thread: {e}")))?;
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

fn snapshot_pool(learner: &Learner) -> Vec<Snapshot> {
    let mut pool = Vec::with_capacity(SNAPSHOTS);
    for _ in 0..SNAPSHOTS {
        pool.push(Snapshot::for_learner(learner));
    }
    pool
}

/// A running daemon.
#[derive(Debug)]
pub struct DaemonHandle {
    addrs: Addrs,
    stop: Arc<Notify>,
    thread: JoinHandle<Result<Summary, DaemonError>>,
}

impl DaemonHandle {
    /// The bound addresses.
    pub fn addrs(&self) -> Addrs {
        self.addrs
    }

    /// Asks the daemon to stop cleanly (final checkpoint, recording closed).
    pub fn shutdown(&self) {
        self.stop.notify_one();
    }

    /// Waits until the daemon has stopped.
    pub fn join(self) -> Result<Summary, DaemonError> {
        self.thread
            .join()
            .map_err(|_| DaemonError::Thread("the I/O thread panicked".into()))?
    }

    /// Whether the daemon has stopped.
    pub fn is_finished(&self) -> bool {
        self.thread.is_finished()
    }
}

#[derive(Debug)]
enum Waiting {
    /// The reply is the loop's outcome.
    Outcome,
    /// The reply is the status JSON.
    Status,
    /// A status for the periodic log, no reply.
    Log,
    /// The final status, while stopping.
    Final,
    /// Save the snapshot under this name.
    Save(String),
    /// Rank the store against the snapshot.
    Recognize,
    /// A load; its parameters become current when done.
    Load(Box<LearnerParams>),
    /// A reset of the targets, after the joint server's answer to the forwarded ResetFault.
    Reset(Result<String, String>),
}

#[derive(Debug)]
struct Pending {
    id: u64,
    to: Option<(SocketAddr, u64)>,
    deadline: Instant,
    waiting: Waiting,
}

struct Supervisor {
    names: Vec<String>,
    store: PathBuf,
    n_dof: usize,
    period_ns: u64,
    params: LearnerParams,
    gate: Gate,
    commands: Sender<LoopCommand>,
    pending: Vec<Pending>,
    next_id: u64,
    checkpoints: u64,
    stopping: bool,
    final_status: Option<String>,
    watch: Watch,
    write_errors: LogLimit,
    handle_signals: bool,
    /// Where ResetFault is forwarded, and its key.
    robot_control: SocketAddr,
    robot_key: Option<ControlKey>,
    /// The robot's latched faults as last reported by the loop.
    robot_faults: u32,
    /// Whether the joint server was put in guided mode for teach (and must be made stiff
    /// again when the daemon leaves it).
    teaching: bool,
}

impl Supervisor {
    async fn serve(
        &mut self,
        control: UdpSocket,
        mut events: tokio::sync::mpsc::Receiver<LoopEvent>,
        stop: Arc<Notify>,
    ) -> Result<(), DaemonError> {
        let socket = tokio::net::UdpSocket::from_std(control)
            .map_err(|e| DaemonError::Thread(format!("control socket: {e}")))?;
        // Looked at on each housekeeping tick: a stop signal is served within 100 ms.
        let signalled = match self.handle_signals {
            true => Some(rhythm_rt::signal::stop_on_signals().map_err(|e| {
                DaemonError::Thread(format!("cannot install the signal handlers: {e}"))
            })?),
            false => None,
        };
        let mut buf = [0u8; MAX_DATAGRAM];
        let mut housekeeping = tokio::time::interval(Duration::from_millis(100));
        // The first look at the counters (and at a robot that never answered) comes after 3 s,
        // then one every second.
        let mut last_log = Instant::now() + Duration::from_secs(2);
        loop {
            tokio::select! {
                received = socket.recv_from(&mut buf) => {
                    if let Ok((n, from)) = received {
                        self.on_datagram(&socket, &buf[..n], from).await;
                    }
                }
                event = events.recv() => match event {
                    Some(LoopEvent::Stopped) | None => break,
                    Some(event) => self.on_event(&socket, event).await,
                },
                _ = stop.notified() => self.begin_shutdown("requested"),
                _ = housekeeping.tick() => {
                    if signalled.as_ref().is_some_and(|s| s.load(Ordering::SeqCst)) {
                        self.begin_shutdown("SIGINT or SIGTERM");
                    }
                    self.expire(&socket).await;
                    if last_log.elapsed() >= Duration::from_secs(1) {
                        last_log = Instant::now();
                        self.ask(LoopCommand::Status { id: 0 }, None, Waiting::Log);
                    }
                }
            }
        }
        // Answer whatever is still waiting: the loop is gone.
        for p in std::mem::take(&mut self.pending) {
            if let Some((to, counter)) = p.to {
                send_reply(
                    &socket,
                    to,
                    counter,
                    ReplyCode::Failed,
                    "the daemon stopped",
                )
                .await;
            }
        }
        Ok(())
    }

    fn begin_shutdown(&mut self, why: &str) {
        if self.stopping {
            return;
        }
        self.stopping = true;
        tracing::info!("stopping ({why}): final checkpoint");
        self.ask(LoopCommand::Status { id: 0 }, None, Waiting::Final);
        // Shutdown is not a request with an id: the loop answers with its last snapshot.
        let _ = self.commands.send(LoopCommand::Shutdown);
    }

    /// Sends a command with a fresh id to the loop and remembers who waits for it.
    fn ask(
        &mut self,
        command: LoopCommand,
        to: Option<(SocketAddr, u64)>,
        waiting: Waiting,
    ) -> bool {
        let id = self.next_id;
        self.next_id += 1;
        let command = match command {
            LoopCommand::SetMode { mode, .. } => LoopCommand::SetMode { id, mode },
            LoopCommand::Modulate { modulation, .. } => LoopCommand::Modulate { id, modulation },
            LoopCommand::ResetFault { .. } => LoopCommand::ResetFault { id },
            LoopCommand::Status { .. } => LoopCommand::Status { id },
            LoopCommand::Snapshot { purpose, .. } => LoopCommand::Snapshot { id, purpose },
            LoopCommand::Load {
                learner, snapshots, ..
            } => LoopCommand::Load {
                id,
                learner,
                snapshots,
            },
            other => other,
        };
        if self.commands.try_send(command).is_err() {
            return false;
        }
        self.pending.push(Pending {
            id,
            to,
            deadline: Instant::now() + Duration::from_secs(2),
            waiting,
        });
        true
    }

    async fn on_datagram(
        &mut self,
        socket: &tokio::net::UdpSocket,
        bytes: &[u8],
        from: SocketAddr,
    ) {
        let Ok(control) = self.gate.admit(bytes, from, Instant::now()) else {
            return;
        };
        let to = Some((from, control.counter));
        let asked = match control.command {
            Command::SetMode(mode) => {
                // Teach needs the arm guided (it yields to the hand); leaving teach needs it
                // stiff again before anything else moves it. Either is asked of the joint
                // server first, and the switch is refused if it does not answer.
                if mode == rhythm_wire::Mode::Teach || self.teaching {
                    let guided = mode == rhythm_wire::Mode::Teach;
                    let robot_mode = if guided {
                        rhythm_wire::Mode::Teach
                    } else {
                        rhythm_wire::Mode::Hold
                    };
                    if let Err(e) = self.forward_robot(Command::SetMode(robot_mode)).await {
                        let what = if guided { "enter" } else { "leave" };
                        let text = format!("the joint server did not {what} guided mode: {e}");
                        tracing::warn!("{text}");
                        send_reply(socket, from, control.counter, ReplyCode::Failed, &text).await;
                        return;
                    }
                    self.teaching = guided;
                }
                self.ask(LoopCommand::SetMode { id: 0, mode }, to, Waiting::Outcome)
            }
            Command::Modulate(modulation) => self.ask(
                LoopCommand::Modulate { id: 0, modulation },
                to,
                Waiting::Outcome,
            ),
            Command::ResetFault => {
                let robot = self.forward_reset().await;
                self.ask(LoopCommand::ResetFault { id: 0 }, to, Waiting::Reset(robot))
            }
            Command::Status => self.ask(LoopCommand::Status { id: 0 }, to, Waiting::Status),
            Command::Save(name) => self.ask(
                LoopCommand::Snapshot {
                    id: 0,
                    purpose: Purpose::Save(name),
                },
                to,
                Waiting::Save(name.as_str().to_owned()),
            ),
            Command::Recognize => self.ask(
                LoopCommand::Snapshot {
                    id: 0,
                    purpose: Purpose::Recognize,
                },
                to,
                Waiting::Recognize,
            ),
            Command::Load(name) => match self.prepare_load(name.as_str()) {
                Ok((learner, params)) => {
                    let snapshots = snapshot_pool(&learner);
                    self.ask(
                        LoopCommand::Load {
                            id: 0,
                            learner,
                            snapshots,
                        },
                        to,
                        Waiting::Load(Box::new(params)),
                    )
                }
                Err((code, text)) => {
                    send_reply(socket, from, control.counter, code, &text).await;
                    return;
                }
            },
            Command::Shutdown => {
                send_reply(socket, from, control.counter, ReplyCode::Ok, "stopping").await;
                self.begin_shutdown("Shutdown command");
                return;
            }
            Command::Push(_) => {
                send_reply(
                    socket,
                    from,
                    control.counter,
                    ReplyCode::Unsupported,
                    "the daemon does not serve Push: send it to the simulator",
                )
                .await;
                return;
            }
        };
        if !asked {
            send_reply(
                socket,
                from,
                control.counter,
                ReplyCode::Failed,
                "the loop is busy",
            )
            .await;
        }
    }

    /// Forwards a ResetFault to the joint server's control address (signed with its key, if
    /// configured): its answer, or why there was none.
    async fn forward_reset(&self) -> Result<String, String> {
        self.forward_robot(Command::ResetFault).await
    }

    /// Sends `command` to the joint server's control address (signed with its key, if
    /// configured): its answer, or why there was none.
    async fn forward_robot(&self, command: Command) -> Result<String, String> {
        let (to, key) = (self.robot_control, self.robot_key.clone());
        let timeout = Duration::from_millis(500);
        let asked = tokio::task::spawn_blocking(move || {
            crate::client::request(to, key.as_ref(), command, timeout)
        })
        .await;
        match asked {
            Ok(Ok(reply)) if reply.code == ReplyCode::Ok => Ok(reply.text.as_str().to_owned()),
            Ok(Ok(reply)) => Err(format!(
                "the joint server at {to} answered {:?}: {}",
                reply.code,
                reply.text.as_str()
            )),
            Ok(Err(crate::client::ClientError::Timeout { .. })) => Err(format!(
                "no answer from the joint server's control at {to} within {timeout:?}: check \
                 daemon.robot.control, and that daemon.robot.key_file holds the joint server's \
                 key if it has one (a refused command gets no answer)"
            )),
            Ok(Err(e)) => Err(format!("the joint server at {to}: {e}")),
            Err(e) => Err(format!("the joint server at {to}: {e}")),
        }
    }

    fn prepare_load(
        &self,
        name: &str,
    ) -> Result<(Box<Learner>, LearnerParams), (ReplyCode, String)> {
        let path = self.store.join(format!("{name}.json"));
        if !path.exists() {
            return Err((
                ReplyCode::NotFound,
                format!("no primitive `{name}` in {}", self.store.display()),
            ));
        }
        let p = primitive_file::load(&path).map_err(|e| (ReplyCode::Failed, e.to_string()))?;
        let learner = Learner::from_primitive(&p)
            .map_err(|e| (ReplyCode::Failed, format!("{}: {e}", path.display())))?;
        check_learner(&learner, self.n_dof, self.period_ns)
            .map_err(|e| (ReplyCode::Rejected, format!("{}: {e}", path.display())))?;
        Ok((Box::new(learner), p.params))
    }

    fn take_pending(&mut self, id: u64) -> Option<Pending> {
        let i = self.pending.iter().position(|p| p.id == id)?;
        Some(self.pending.swap_remove(i))
    }

    async fn on_event(&mut self, socket: &tokio::net::UdpSocket, event: LoopEvent) {
        match event {
            LoopEvent::Done { id, outcome } => {
                let Some(p) = self.take_pending(id) else {
                    return;
                };
                if let (Waiting::Load(params), ReplyCode::Ok) = (&p.waiting, outcome.code) {
                    self.params = (**params).clone();
                }
                let (code, text) = match &p.waiting {
                    Waiting::Reset(Ok(robot)) => {
                        tracing::info!(robot = %robot, "reset-fault: forwarded to the robot");
                        (outcome.code, format!("robot: {robot}; {}", outcome.message))
                    }
                    Waiting::Reset(Err(e)) => {
                        tracing::warn!("reset-fault: {e}");
                        (
                            ReplyCode::Failed,
                            format!(
                                "the robot's faults were not cleared: {e}; {}",
                                outcome.message
                            ),
                        )
                    }
                    _ => {
                        self.robot_faults = outcome.robot_faults.bits();
                        let note = crate::status::fault_note(self.robot_faults);
                        (outcome.code, format!("{}{note}", outcome.message))
                    }
                };
                if let Some((to, counter)) = p.to {
                    send_reply(socket, to, counter, code, &text).await;
                }
            }
            LoopEvent::Status { id, report } => {
                let Some(p) = self.take_pending(id) else {
                    return;
                };
                self.robot_faults = report.core.robot_faults;
                let text = report.to_json(&self.gate.counters, self.checkpoints);
                match p.waiting {
                    Waiting::Final => {
                        tracing::info!(status = %text, "final status");
                        self.final_status = Some(text);
                    }
                    Waiting::Log => self.watch.observe(&report, Instant::now()),
                    _ => {
                        if let Some((to, counter)) = p.to {
                            send_reply(socket, to, counter, ReplyCode::Ok, &text).await;
                        }
                    }
                }
            }
            LoopEvent::Snapshot {
                id,
                purpose,
                snapshot,
                ..
            } => {
                let primitive = snapshot.to_primitive(&self.params, &self.names);
                let _ = self
                    .commands
                    .try_send(LoopCommand::ReturnSnapshot(snapshot));
                match purpose {
                    Purpose::Checkpoint | Purpose::Shutdown => self.checkpoint(&primitive),
                    Purpose::Save(_) | Purpose::Recognize => {
                        let Some(p) = id.and_then(|id| self.take_pending(id)) else {
                            return;
                        };
                        let (code, text) = match &p.waiting {
                            Waiting::Save(name) => {
                                let (code, text) = self.save(name, &primitive);
                                (code, text + &crate::status::fault_note(self.robot_faults))
                            }
                            _ => (ReplyCode::Ok, self.recognize(&primitive)),
                        };
                        if let Some((to, counter)) = p.to {
                            send_reply(socket, to, counter, code, &text).await;
                        }
                    }
                }
            }
            LoopEvent::SnapshotSkipped { id, purpose } => {
                if matches!(purpose, Purpose::Checkpoint | Purpose::Shutdown) {
                    tracing::warn!(
                        ?purpose,
                        "checkpoint skipped: every snapshot buffer was in flight"
                    );
                }
                if let Some(p) = id.and_then(|id| self.take_pending(id))
                    && let Some((to, counter)) = p.to
                {
                    send_reply(socket, to, counter, ReplyCode::Failed, "busy: try again").await;
                }
            }
            LoopEvent::Robot {
                link,
                status,
                faults,
            } => {
                self.robot_faults = faults;
                self.watch.robot(link, status, faults);
            }
            LoopEvent::Replaced { learner, snapshots } => drop((learner, snapshots)),
            LoopEvent::Discard(snapshot) => drop(snapshot),
            LoopEvent::Stopped => {}
        }
    }

    fn checkpoint(&mut self, primitive: &Primitive) {
        let path = self.store.join(CHECKPOINT);
        match primitive_file::save(&path, primitive) {
            Ok(()) => self.checkpoints += 1,
            Err(e) => {
                if let Some(held_back) = self.write_errors.allow(Instant::now()) {
                    tracing::error!(held_back, "checkpoint {}: {e}", path.display());
                }
            }
        }
    }

    /// Saves `primitive` in the store, unless what it learned is not usable (its quality's
    /// verdict), which `rhythm learn` would refuse the same way.
    fn save(&self, name: &str, primitive: &Primitive) -> (ReplyCode, String) {
        if let Some(q) = primitive.quality.as_ref().filter(|q| !q.verdict.usable()) {
            return (
                ReplyCode::Rejected,
                format!("not saved: what was learned is not usable: {}", q.verdict),
            );
        }
        let path = self.store.join(format!("{name}.json"));
        match primitive_file::save(&path, primitive) {
            Ok(()) => (ReplyCode::Ok, format!("saved {}", path.display())),
            Err(e) => (ReplyCode::Failed, e.to_string()),
        }
    }

    fn recognize(&self, current: &Primitive) -> String {
        let library = stored_primitives(&self.store);
        let ranking = rank(current, &library.0, Compare::INVARIANT);
        let mut ranked: Vec<serde_json::Value> = Vec::new();
        let mut text = String::new();
        for (name, similarity) in &ranking.ranked {
            ranked.push(json!([name, (similarity * 1e4).round() / 1e4]));
            let candidate = json!({
                "best": ranking.ranked.first().map(|(n, _)| *n),
                "ranking": ranked,
                "refused": library.1.len() + ranking.refused.len(),
            })
            .to_string();
            if candidate.len() > rhythm_wire::TEXT_CAPACITY {
                break;
            }
            text = candidate;
        }
        if text.is_empty() {
            text = json!({
                "best": null, "ranking": [],
                "refused": library.1.len() + ranking.refused.len(),
            })
            .to_string();
        }
        text
    }

    async fn expire(&mut self, socket: &tokio::net::UdpSocket) {
        let now = Instant::now();
        let (expired, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pending)
            .into_iter()
            .partition(|p| p.deadline <= now);
        self.pending = kept;
        for p in expired {
            if let Some((to, counter)) = p.to {
                send_reply(
                    socket,
                    to,
                    counter,
                    ReplyCode::Failed,
                    "the loop did not answer in time",
                )
                .await;
            }
        }
    }
}

/// The stored primitives (`NAME.json` except the checkpoint), and the files that could not be
/// read.
fn stored_primitives(dir: &Path) -> (Vec<(String, Primitive)>, Vec<String>) {
    let mut ok = Vec::new();
    let mut bad = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (ok, bad);
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        let (Some(stem), Some("json")) = (
            path.file_stem().and_then(|s| s.to_str()),
            path.extension().and_then(|s| s.to_str()),
        ) else {
            continue;
        };
        if path.file_name().and_then(|n| n.to_str()) == Some(CHECKPOINT) || stem.starts_with('.') {
            continue;
        }
        match primitive_file::load(&path) {
            Ok(p) => ok.push((stem.to_owned(), p)),
            Err(e) => bad.push(e.to_string()),
        }
    }
    (ok, bad)
}

async fn send_reply(
    socket: &tokio::net::UdpSocket,
    to: SocketAddr,
    counter: u64,
    code: ReplyCode,
    text: &str,
) {
    let reply = Reply {
        counter,
        code,
        text: reply_text(text),
    };
    let mut buf = [0u8; MAX_DATAGRAM];
    if let Ok(n) = reply.encode(&mut buf) {
        let _ = socket.send_to(&buf[..n], to).await;
    }
}
