//! The loop thread: a thin shell around the pure [`Controller`] that owns the sockets of the
//! real-time path, the commands coming in and the events going out, and the real clock.
//!
//! [`LoopShell::iteration`] is one wake-up and takes the time as an argument, so a test can run
//! it on an injected clock with real sockets; [`run`] is the thread's body with the real clock,
//! absolute sleeps and the overrun policy of [`crate::schedule`]. Nothing here blocks, logs or
//! allocates after start-up.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};

use crossbeam_channel::{Receiver, Sender, TrySendError};
use rhythm_learner::Learner;
use rhythm_wire::{InputSample, JointState, MAX_DATAGRAM, Message, Mode, Modulation, Name};

use crate::config::IpNet;
use crate::controller::{Controller, Outcome, TickRecord};
use crate::schedule::{Schedule, Wake};
use crate::snapshot::Snapshot;
use crate::status::{LoopReport, LoopStats, PortCounters};
use crate::tap::{Command, LoopTap};
use rhythm_rt::{net, time};

/// Why a snapshot of the learner is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// The periodic or mode-switch checkpoint.
    Checkpoint,
    /// `save NAME`.
    Save(Name),
    /// `recognize`.
    Recognize,
    /// The last checkpoint before the loop stops.
    Shutdown,
}

/// A request to the loop, applied at the next tick boundary.
#[derive(Debug)]
pub enum LoopCommand {
    /// Switch mode.
    SetMode {
        /// Request id, echoed in the event.
        id: u64,
        /// The mode.
        mode: Mode,
    },
    /// Modulate the replay.
    Modulate {
        /// Request id.
        id: u64,
        /// The values.
        modulation: Modulation,
    },
    /// Re-seed the targets from the measured posture.
    ResetFault {
        /// Request id.
        id: u64,
    },
    /// Report status.
    Status {
        /// Request id.
        id: u64,
    },
    /// Take a snapshot of the learner.
    Snapshot {
        /// Request id.
        id: u64,
        /// What for.
        purpose: Purpose,
    },
    /// Replace the learner by a loaded one and replay it, with snapshot buffers of its shape.
    Load {
        /// Request id.
        id: u64,
        /// The new learner (built and checked off the loop thread).
        learner: Box<Learner>,
        /// Snapshot buffers shaped for it.
        snapshots: Vec<Snapshot>,
    },
    /// A snapshot buffer coming back.
    ReturnSnapshot(Snapshot),
    /// Take the shutdown snapshot and stop.
    Shutdown,
}

/// What the loop tells the I/O side.
#[derive(Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "boxing the status report would allocate on the loop thread; channel slots are preallocated"
)]
pub enum LoopEvent {
    /// A command was applied.
    Done {
        /// Request id.
        id: u64,
        /// Its outcome.
        outcome: Outcome,
    },
    /// The answer to a status request.
    Status {
        /// Request id.
        id: u64,
        /// The figures.
        report: LoopReport,
    },
    /// A snapshot of the learner; give the buffer back with [`LoopCommand::ReturnSnapshot`].
    Snapshot {
        /// The request id, if it answers one.
        id: Option<u64>,
        /// What for.
        purpose: Purpose,
        /// The daemon's mode when it was taken.
        mode: Mode,
        /// The state.
        snapshot: Snapshot,
    },
    /// No snapshot buffer was free (all in flight); the snapshot was not taken.
    SnapshotSkipped {
        /// The request id, if it answers one.
        id: Option<u64>,
        /// What for.
        purpose: Purpose,
    },
    /// The learner was replaced: the old one and its snapshot buffers, to be dropped off the loop.
    Replaced {
        /// The old learner.
        learner: Box<Learner>,
        /// Its buffers.
        snapshots: Vec<Snapshot>,
    },
    /// A returned buffer that no longer fits the learner, to be dropped off the loop.
    Discard(Snapshot),
    /// The robot link came up or went, or the robot's latched faults changed.
    Robot {
        /// The link now.
        link: crate::controller::LinkState,
        /// The robot's status bits in its newest state.
        status: u32,
        /// Its latched faults.
        faults: u32,
    },
    /// The loop has stopped.
    Stopped,
}

/// Whether the loop goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Next tick.
    Continue,
    /// The shutdown snapshot is out; the thread ends.
    Stop,
}

/// The sockets and channels of the loop, around the core.
#[derive(Debug)]
pub struct LoopShell {
    controller: Controller,
    /// Timing statistics.
    pub stats: LoopStats,
    input: UdpSocket,
    robot: UdpSocket,
    robot_addr: SocketAddr,
    input_counters: PortCounters,
    robot_counters: PortCounters,
    input_allow: Vec<IpNet>,
    max_per_tick: usize,
    commands: Receiver<LoopCommand>,
    events: Sender<LoopEvent>,
    record: Option<Sender<TickRecord>>,
    watch: Option<Sender<TickRecord>>,
    record_sent: u64,
    record_dropped: u64,
    tap: Option<LoopTap>,
    pool: Vec<Snapshot>,
    buf: Box<[u8; MAX_DATAGRAM]>,
    scratch: Box<TickRecord>,
    started: Option<u64>,
    /// The robot's link and faults as last told to the I/O side.
    robot_told: (crate::controller::LinkState, u32),
    fifo: bool,
    kernel_timestamps: bool,
}

/// What a [`LoopShell`] is built from.
#[derive(Debug)]
pub struct ShellParts {
    /// The core.
    pub controller: Controller,
    /// Bound, non-blocking input socket.
    pub input: UdpSocket,
    /// Bound, non-blocking robot socket (receives JointState, sends JointTargets).
    pub robot: UdpSocket,
    /// Where targets go.
    pub robot_addr: SocketAddr,
    /// Networks input samples are taken from; others are refused (counted as foreign).
    pub input_allow: Vec<IpNet>,
    /// Datagram limit per socket per tick.
    pub max_per_tick: usize,
    /// Commands in.
    pub commands: Receiver<LoopCommand>,
    /// Events out.
    pub events: Sender<LoopEvent>,
    /// Tick records out, when recording.
    pub record: Option<Sender<TickRecord>>,
    /// Snapshot buffers for the controller's learner.
    pub snapshots: Vec<Snapshot>,
    /// Take each datagram's arrival time from the kernel's receive timestamp (the sockets must
    /// have [`rhythm_rt::net::enable_timestamps`]); otherwise a datagram arrives when the loop reads it.
    pub kernel_timestamps: bool,
}

impl LoopShell {
    /// A shell from its parts; sockets must be non-blocking.
    pub fn new(parts: ShellParts) -> Self {
        Self {
            stats: LoopStats::new(parts.controller.period_ns()),
            controller: parts.controller,
            input: parts.input,
            robot: parts.robot,
            robot_addr: parts.robot_addr,
            input_counters: PortCounters::default(),
            robot_counters: PortCounters::default(),
            input_allow: parts.input_allow,
            max_per_tick: parts.max_per_tick,
            commands: parts.commands,
            events: parts.events,
            record: parts.record,
            watch: None,
            record_sent: 0,
            record_dropped: 0,
            tap: None,
            pool: parts.snapshots,
            buf: Box::new([0; MAX_DATAGRAM]),
            scratch: Box::default(),
            started: None,
            robot_told: (crate::controller::LinkState::Waiting, 0),
            fifo: false,
            kernel_timestamps: parts.kernel_timestamps,
        }
    }

    /// Feeds `tap` too: each tick's record goes out on it and its samples are learned like
    /// input datagrams.
    pub fn with_tap(mut self, tap: LoopTap) -> Self {
        self.tap = Some(tap);
        self
    }

    /// The core.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// Offers every tick's record to `watch` too (`try_send`: a full queue drops records, and
    /// the loop never waits for it), for a live view that is not the recording.
    pub fn set_watch(&mut self, watch: Sender<TickRecord>) {
        self.watch = Some(watch);
    }

    /// Marks the loop as running SCHED_FIFO (for status).
    pub fn set_fifo(&mut self, fifo: bool) {
        self.fifo = fifo;
    }

    /// One wake-up at `now`, judged by the schedule as `wake`; `clock` reads the time for the
    /// execution time in the tick's record. Never blocks, never allocates.
    pub fn iteration(&mut self, now: u64, wake: Wake, clock: impl Fn() -> u64) -> Flow {
        self.started.get_or_insert(now);
        self.stats.wake(&wake);
        // Wall clock minus monotonic clock, to place kernel timestamps on the monotonic clock.
        let wall_minus_mono = if self.kernel_timestamps {
            time::realtime_ns().wrapping_sub(time::monotonic_ns())
        } else {
            0
        };
        self.drain_input(now, wall_minus_mono);
        self.drain_tap(now);
        self.drain_robot(now, wall_minus_mono);
        let flow = self.apply_commands(now);
        let out = self.controller.tick(&wake);
        if let Some(targets) = &out.targets {
            match targets.encode(&mut self.buf[..]) {
                Ok(len) => match self.robot.send_to(&self.buf[..len], self.robot_addr) {
                    Ok(_) => self.robot_counters.sent += 1,
                    Err(_) => self.robot_counters.send_errors += 1,
                },
                // Unreachable: the controller sends finite values only.
                Err(_) => self.robot_counters.send_errors += 1,
            }
        }
        if out.checkpoint {
            self.snapshot(None, Purpose::Checkpoint);
        }
        let robot = (
            self.controller.link(),
            self.controller.robot_faults().bits(),
        );
        if robot != self.robot_told {
            let status = self.controller.robot_status().bits();
            if self
                .events
                .try_send(LoopEvent::Robot {
                    link: robot.0,
                    status,
                    faults: robot.1,
                })
                .is_ok()
            {
                self.robot_told = robot;
            }
        }
        if flow == Flow::Stop {
            self.snapshot(None, Purpose::Shutdown);
            let _ = self.events.try_send(LoopEvent::Stopped);
        }
        if self.record.is_some() || self.tap.is_some() || self.watch.is_some() {
            self.controller.record(&wake, &out, now, &mut self.scratch);
            self.scratch.exec_ns = clock().saturating_sub(now);
        }
        if let Some(watch) = &self.watch {
            let _ = watch.try_send(*self.scratch);
        }
        if let Some(record) = &self.record {
            match record.try_send(*self.scratch) {
                Ok(()) => self.record_sent += 1,
                Err(TrySendError::Full(_)) => self.record_dropped += 1,
                Err(TrySendError::Disconnected(_)) => {
                    self.record_dropped += 1;
                }
            }
        }
        if let Some(tap) = &mut self.tap {
            tap.offer(&self.scratch);
        }
        flow
    }

    fn drain_tap(&mut self, now: u64) {
        let Some(tap) = &mut self.tap else {
            return;
        };
        for _ in 0..self.max_per_tick {
            let Some(arrived) = tap.take() else {
                break;
            };
            self.controller
                .on_input(arrived.arrival_ns.min(now), &arrived.sample);
        }
        // One command a tick at most, as `rhythm ctl mode` and `rhythm ctl set` apply them.
        if let Some(command) = self.tap.as_mut().and_then(LoopTap::take_command) {
            let outcome = match command {
                Command::Mode(mode) => self.controller.set_mode(mode),
                Command::Modulate(m) => self.controller.modulate(&m),
            };
            if outcome.checkpoint {
                self.snapshot(None, Purpose::Checkpoint);
            }
            if let Some(tap) = &mut self.tap {
                tap.count_command(outcome.code == rhythm_wire::ReplyCode::Ok);
            }
        }
    }

    fn arrival(&self, now: u64, stamp: Option<u64>, wall_minus_mono: u64) -> u64 {
        match stamp {
            Some(wall) if self.kernel_timestamps => wall.wrapping_sub(wall_minus_mono).min(now),
            _ => now,
        }
    }

    fn drain_input(&mut self, now: u64, wall_minus_mono: u64) {
        for _ in 0..self.max_per_tick {
            match net::recv_stamped(&self.input, &mut self.buf[..]) {
                Ok(r) => {
                    self.input_counters.received += 1;
                    if !self.input_allow.iter().any(|n| n.contains(r.from.ip())) {
                        self.input_counters.foreign += 1;
                        continue;
                    }
                    match InputSample::decode(&self.buf[..r.len]) {
                        Ok(sample) => {
                            self.input_counters.accepted += 1;
                            let arrival = self.arrival(now, r.stamp_ns, wall_minus_mono);
                            self.controller.on_input(arrival, &sample);
                        }
                        Err(e) => self.input_counters.refuse(&e),
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                // ICMP errors of earlier sends, or an interrupted call: try again next tick.
                Err(_) => break,
            }
        }
    }

    fn drain_robot(&mut self, now: u64, wall_minus_mono: u64) {
        for _ in 0..self.max_per_tick {
            match net::recv_stamped(&self.robot, &mut self.buf[..]) {
                Ok(r) => {
                    self.robot_counters.received += 1;
                    if r.from.ip() != self.robot_addr.ip() {
                        self.robot_counters.foreign += 1;
                        continue;
                    }
                    match JointState::decode(&self.buf[..r.len]) {
                        Ok(state) => {
                            self.robot_counters.accepted += 1;
                            let arrival = self.arrival(now, r.stamp_ns, wall_minus_mono);
                            self.controller.on_joint_state(arrival, &state);
                        }
                        Err(e) => self.robot_counters.refuse(&e),
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(_) => break,
            }
        }
    }

    /// Answers command `id` with `outcome` and the robot's latched faults now.
    fn done(&mut self, id: u64, mut outcome: Outcome) {
        outcome.robot_faults = self.controller.robot_faults();
        self.send(LoopEvent::Done { id, outcome });
    }

    fn apply_commands(&mut self, now: u64) -> Flow {
        let mut flow = Flow::Continue;
        // A bounded number per tick: commands are rare; a flood waits in the channel.
        for _ in 0..16 {
            let Ok(command) = self.commands.try_recv() else {
                break;
            };
            match command {
                LoopCommand::SetMode { id, mode } => {
                    let outcome = self.controller.set_mode(mode);
                    if outcome.checkpoint {
                        self.snapshot(None, Purpose::Checkpoint);
                    }
                    self.done(id, outcome);
                }
                LoopCommand::Modulate { id, modulation } => {
                    let outcome = self.controller.modulate(&modulation);
                    self.done(id, outcome);
                }
                LoopCommand::ResetFault { id } => {
                    let outcome = self.controller.reset_fault();
                    self.done(id, outcome);
                }
                LoopCommand::Status { id } => {
                    let report = self.report(now);
                    self.send(LoopEvent::Status { id, report });
                }
                LoopCommand::Snapshot { id, purpose } => self.snapshot(Some(id), purpose),
                LoopCommand::Load {
                    id,
                    learner,
                    snapshots,
                } => {
                    let old = self.controller.replace_learner(learner);
                    let old_snapshots = std::mem::replace(&mut self.pool, snapshots);
                    self.send(LoopEvent::Replaced {
                        learner: old,
                        snapshots: old_snapshots,
                    });
                    self.snapshot(None, Purpose::Checkpoint);
                    self.done(
                        id,
                        Outcome {
                            code: rhythm_wire::ReplyCode::Ok,
                            message: "loaded; replaying",
                            checkpoint: true,
                            robot_faults: rhythm_wire::FaultFlags::empty(),
                        },
                    );
                }
                LoopCommand::ReturnSnapshot(s) => {
                    if s.fits(self.controller.learner()) && self.pool.len() < self.pool.capacity() {
                        self.pool.push(s);
                    } else {
                        self.send(LoopEvent::Discard(s));
                    }
                }
                LoopCommand::Shutdown => flow = Flow::Stop,
            }
        }
        flow
    }

    fn send(&self, event: LoopEvent) {
        // The events channel is sized for every request in flight; a full one means the I/O
        // side is stuck, and dropping the event (which drops its box here) is the lesser harm.
        let _ = self.events.try_send(event);
    }

    fn snapshot(&mut self, id: Option<u64>, purpose: Purpose) {
        let mode = self.controller.mode();
        match self.pool.pop() {
            Some(mut snapshot) => {
                if snapshot.fill(self.controller.learner()) {
                    self.send(LoopEvent::Snapshot {
                        id,
                        purpose,
                        mode,
                        snapshot,
                    });
                } else {
                    self.send(LoopEvent::Discard(snapshot));
                    self.send(LoopEvent::SnapshotSkipped { id, purpose });
                }
            }
            None => self.send(LoopEvent::SnapshotSkipped { id, purpose }),
        }
    }

    /// The loop's figures at `now`.
    pub fn report(&self, now: u64) -> LoopReport {
        LoopReport {
            core: self.controller.status(now),
            timing: self.stats.summary(),
            input: self.input_counters,
            robot: self.robot_counters,
            record_sent: self.record_sent,
            record_dropped: self.record_dropped,
            tap: self.tap.as_ref().map(LoopTap::counters),
            fifo: self.fifo,
            uptime_ns: self.started.map_or(0, |s| now.saturating_sub(s)),
        }
    }
}

/// Scheduling of the loop thread.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Period (ns).
    pub period_ns: u64,
    /// Grid offset (ns).
    pub offset_ns: u64,
    /// Spin before each deadline (ns).
    pub spin_ns: u64,
    /// What the loop thread asks of the kernel.
    pub realtime: rhythm_rt::Request,
}

/// The loop thread's body: real-time set-up, whose outcome goes to `ready` (a refusal of
/// required real-time scheduling ends the thread before its first wake-up), then wake-ups on
/// absolute deadlines until a shutdown. Returns the shell (its sockets close when it is
/// dropped).
pub fn run(
    mut shell: LoopShell,
    timing: Timing,
    ready: std::sync::mpsc::SyncSender<Result<(), rhythm_rt::RealtimeRefused>>,
) -> LoopShell {
    let granted = match rhythm_rt::sched::make_realtime(&timing.realtime) {
        Ok(granted) => granted,
        Err(refused) => {
            let _ = ready.send(Err(refused));
            return shell;
        }
    };
    let _ = ready.send(Ok(()));
    shell.set_fifo(granted.fifo());
    if granted.complete() {
        tracing::info!(granted = %granted.describe(), "loop thread: real-time scheduling");
    } else {
        tracing::warn!(
            granted = %granted.describe(),
            "loop thread: real-time scheduling refused; running as a normal thread with 1 ns timer slack"
        );
    }
    let mut schedule = Schedule::new(timing.period_ns, timing.offset_ns, time::monotonic_ns());
    loop {
        let now = time::wait_until(schedule.deadline(), timing.spin_ns);
        let cpu = time::thread_cpu_ns();
        let wake = schedule.wake(now);
        let flow = shell.iteration(now, wake, time::monotonic_ns);
        shell.stats.work(
            time::monotonic_ns().saturating_sub(now),
            time::thread_cpu_ns().saturating_sub(cpu),
        );
        if flow == Flow::Stop {
            return shell;
        }
    }
}
