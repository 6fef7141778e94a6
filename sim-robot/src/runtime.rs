//! The joint server around the simulation core: the UDP socket, the 1 kHz loop on absolute
//! deadlines, catch-up after pauses, fault injection, states out and commands in.
//!
//! # The loop
//!
//! One thread owns the socket, the [`Simulator`] and a [`Clock`]. Tick `n` is due at
//! `origin + n ms + lost`, where `origin` is a whole millisecond of the monotonic clock plus
//! `phase_offset_us` (so the loop does not tick in step with other periodic work that wakes on
//! round milliseconds) and `lost` is the time given up after pauses beyond the cap (below). The
//! thread sleeps until `spin_us` before the deadline with an absolute-deadline
//! `clock_nanosleep`, spins the rest, and on waking:
//!
//! 1. records its lateness (wake-up − deadline) in a fixed-memory histogram;
//! 2. asks the [`Pacer`] how many 1 ms steps are due: normally one; after a late wake-up (this
//!    machine's host pauses the whole VM for 1–110 ms many times a minute, and a real robot's
//!    controller would not have paused) all the missed ones, up to `catch_up_cap_ms`. A longer
//!    pause integrates the cap, drops the rest from simulated time (it now lags the wall clock
//!    by the lost time), counts a pause beyond the cap and latches CLOCK_SLIP;
//! 3. reads up to `max_datagrams_per_tick` datagrams without blocking: targets from the peer go
//!    into the target fault injector, stamped with the simulated time the catch-up will reach
//!    (datagrams read now arrived no earlier than the previous wake-up, so none is applied to
//!    the steps that replay the past); commands are served at once;
//! 4. runs the due steps, delivering each target to the simulator when it falls due and
//!    starting scheduled pushes;
//! 5. if a state fell due during those steps, takes one (the latest: a catch-up never sends a
//!    burst of stale states), passes it through the state fault injector and sends what is due.
//!
//! The loop never bursts in real time: the steps of a catch-up are computed back to back, then
//! the next deadline is one step ahead of the simulated time.
//!
//! Nothing in the loop allocates, except a log line, and log lines are rate-limited.
//!
//! # Addresses
//!
//! Targets are accepted from the senders `peer` admits (port 0: any port of its IP), one sender
//! at a time ([`crate::session`]); targets of others are counted (wrong-peer, other-sender) and
//! dropped. States go to `state_to` if set, else to `peer` if its port is set, else to the
//! sender followed. Commands are accepted only from `control_allow` (loopback by default;
//! refused sources are counted as `control_source`), and if a key is set only signed commands
//! whose counter passes the per-sender [`CounterGuard`], started at the start time in µs since
//! the UNIX epoch (so that commands captured before a restart are refused too), on the wall
//! clock in the same unit; refused commands get no reply. The simulator serves `Status`,
//! `ResetFault`, `Push` and `Shutdown`, and answers the
//! other commands `Unsupported`.

use std::fmt::Write as _;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::ops::Deref;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime};

use rhythm_robot::RobotModel;
use rhythm_rt::LogLimit;
use rhythm_wire::{
    Command, Control, ControlKey, CounterGuard, Datagram, DecodeError, ErrorCategory, FaultFlags,
    IpNet, JointState, JointTargets, MAX_DATAGRAM, Message, Mode, Reply, ReplyCode, ReplyText,
};
use tracing::{info, warn};

use crate::config::{ConfigError, SimConfig};
use crate::faults::{FaultInjector, PauseSchedule, PushSchedule};
use crate::report::{FaultNames, Injected, LoopReport, Rejected, Report, Rounded, Scheduling};
use crate::session::{Admission, Senders};
use crate::simulator::{Phase, SimError, Simulator};
use crate::time::{STEP, STEP_NS, SimTime};
use rhythm_histogram::Histogram;
use rhythm_rt::{Clock, MonotonicClock};

/// Capacity of each fault injector's queue.
const INJECTOR_CAPACITY: usize = 256;

/// A datagram held back for reordering goes anyway after this long without a successor.
const REORDER_MAX_HOLD: Duration = Duration::from_millis(50);

/// What a wake-up must do, from [`Pacer::plan`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    /// 1 ms steps to run now.
    pub steps: u64,
    /// Time given up because the pause exceeded the cap.
    pub lost: Duration,
}

/// Maps the wall clock to simulated time: which steps are due at a wake-up, and when the next
/// one is. Pure, so the catch-up policy is tested on injected times.
///
/// Simulated time `s` corresponds to wall time `origin + lost + s`; the step from `s` to
/// `s + 1 ms` is due once the wall clock reaches the wall time of `s + 1 ms`, so after the steps
/// of a wake-up the simulated state is that of the wall clock's last whole tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pacer {
    origin: Duration,
    lost: Duration,
    cap_steps: u64,
}

impl Pacer {
    /// A pacer whose simulated time 0 is the first whole millisecond after `start`, plus
    /// `phase_offset`, integrating at most `cap` after a late wake-up.
    pub fn new(start: Duration, phase_offset: Duration, cap: Duration) -> Self {
        let ms = start.as_nanos() / u128::from(STEP_NS) + 1;
        let origin = Duration::from_nanos(u64::try_from(ms).unwrap_or(u64::MAX) * STEP_NS);
        Self {
            origin: origin + phase_offset,
            lost: Duration::ZERO,
            cap_steps: (cap.as_nanos() / u128::from(STEP_NS)).max(1) as u64,
        }
    }

    /// The wall time at which the step after `now` (simulated) is due.
    pub fn deadline(&self, now: SimTime) -> Duration {
        self.origin + self.lost + Duration::from_nanos(now.as_nanos()) + STEP
    }

    /// The time lost to pauses beyond the cap so far.
    pub fn lost(&self) -> Duration {
        self.lost
    }

    /// The steps due at wall time `wake` when the simulator is at `now`; a pause beyond the cap
    /// is recorded as lost time.
    pub fn plan(&mut self, wake: Duration, now: SimTime) -> Plan {
        let wall = wake.saturating_sub(self.origin + self.lost);
        let due_ns = u64::try_from(wall.as_nanos()).unwrap_or(u64::MAX);
        let due = (due_ns / STEP_NS).saturating_sub(now.as_nanos() / STEP_NS);
        if due > self.cap_steps {
            let lost = Duration::from_nanos((due - self.cap_steps) * STEP_NS);
            self.lost += lost;
            Plan {
                steps: self.cap_steps,
                lost,
            }
        } else {
            Plan {
                steps: due,
                lost: Duration::ZERO,
            }
        }
    }
}

/// Why the joint server could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Real-time scheduling was required and refused.
    #[error(transparent)]
    Realtime(#[from] rhythm_rt::RealtimeRefused),
    /// The simulator rejected its parameters.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The socket could not be bound.
    #[error("cannot bind UDP {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The OS error.
        source: io::Error,
    },
    /// A socket operation failed.
    #[error("UDP socket: {0}")]
    Socket(#[source] io::Error),
    /// The loop thread could not be started or panicked.
    #[error("simulator thread: {0}")]
    Thread(String),
}

/// The wall clock in the control counters' unit: µs since the UNIX epoch.
fn unix_us() -> u64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}

/// At most one log line per second per kind of event, on the simulation's clock.
#[derive(Debug)]
struct Logs {
    rejected: LogLimit<Duration>,
    wrong_peer: LogLimit<Duration>,
    control: LogLimit<Duration>,
    send: LogLimit<Duration>,
    pause: LogLimit<Duration>,
    clamp: LogLimit<Duration>,
}

impl Default for Logs {
    fn default() -> Self {
        let second = || LogLimit::new(Duration::from_secs(1));
        Self {
            rejected: second(),
            wrong_peer: second(),
            control: second(),
            send: second(),
            pause: second(),
            clamp: second(),
        }
    }
}

/// The runtime's own counts.
#[derive(Debug, Default)]
struct Counts {
    rejected: Rejected,
    loop_timing: LoopReport,
    states_sent: u64,
    send_errors: u64,
    commands: u64,
}

/// The simulated joint server: bind it, then [`run`](Self::run) or [`spawn`](Self::spawn).
pub struct Runtime<C: Clock = MonotonicClock> {
    config: SimConfig,
    socket: UdpSocket,
    clock: C,
    sim: Simulator,
    targets_in: FaultInjector<(JointTargets, SocketAddr)>,
    states_out: FaultInjector<JointState>,
    pauses: PauseSchedule,
    push_schedule: PushSchedule,
    key: Option<ControlKey>,
    control_allow: Vec<IpNet>,
    counters_seen: CounterGuard,
    state_to: Option<SocketAddr>,
    senders: Senders,
    /// The sender of the last target delivered to the simulator.
    delivered_from: Option<SocketAddr>,
    state_period: Duration,
    next_state: SimTime,
    lateness: Histogram,
    counts: Counts,
    logs: Logs,
    scheduling: Scheduling,
    shutdown: bool,
}

impl Runtime<MonotonicClock> {
    /// Binds `config.network.listen` and builds the simulator of `model`, on the real clock.
    pub fn bind(model: &RobotModel, config: &SimConfig) -> Result<Self, RuntimeError> {
        let spin = Duration::from_micros(u64::from(config.timing.spin_us));
        Self::with_clock(model, config, MonotonicClock::since_boot().spinning(spin))
    }
}

impl<C: Clock + Send + 'static> Runtime<C> {
    /// Binds `config.network.listen` and builds the simulator of `model`, on `clock`.
    pub fn with_clock(
        model: &RobotModel,
        config: &SimConfig,
        clock: C,
    ) -> Result<Self, RuntimeError> {
        config.validate()?;
        let addr = config.network.listen;
        let socket = UdpSocket::bind(addr).map_err(|source| RuntimeError::Bind { addr, source })?;
        socket.set_nonblocking(true).map_err(RuntimeError::Socket)?;
        let sim = Simulator::new(model, config.sim_params())?;
        let key = config.control_key()?;
        let control_allow = config.control_allow()?;
        let counters_seen = if key.is_some() {
            CounterGuard::after(unix_us())
        } else {
            CounterGuard::new()
        };
        let peer = config.network.peer;
        let state_to = config.state_to()?.or((peer.port() != 0).then_some(peer));
        let state_period =
            Duration::from_nanos(1_000_000_000 / u64::from(config.network.state_rate_hz));
        Ok(Self {
            targets_in: FaultInjector::new(
                config.target_faults(),
                INJECTOR_CAPACITY,
                REORDER_MAX_HOLD,
            ),
            states_out: FaultInjector::new(
                config.state_faults(),
                INJECTOR_CAPACITY,
                REORDER_MAX_HOLD,
            ),
            pauses: config.pauses(),
            push_schedule: PushSchedule::new(&config.push),
            config: config.clone(),
            socket,
            clock,
            sim,
            key,
            control_allow,
            counters_seen,
            state_to,
            senders: Senders::new(
                peer,
                Duration::from_millis(u64::from(config.watchdog.hold_after_ms)),
            ),
            delivered_from: None,
            state_period,
            next_state: SimTime::ZERO + state_period,
            lateness: Histogram::new(),
            counts: Counts::default(),
            logs: Logs::default(),
            scheduling: Scheduling::Normal,
            shutdown: false,
        })
    }

    /// The address the socket is bound to (useful with port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, RuntimeError> {
        self.socket.local_addr().map_err(RuntimeError::Socket)
    }

    /// The simulator.
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// Runs the loop on the calling thread until `stop` is set or a `Shutdown` command comes;
    /// returns the final report.
    pub fn run(mut self, stop: &AtomicBool) -> Result<Report, RuntimeError> {
        self.scheduling = self.enter_realtime()?;
        let mut pacer = Pacer::new(
            self.clock.now(),
            Duration::from_micros(u64::from(self.config.timing.phase_offset_us)),
            Duration::from_millis(u64::from(self.config.timing.catch_up_cap_ms)),
        );
        info!(
            listen = %self.local_addr()?,
            peer = %self.config.network.peer,
            scheduling = ?self.scheduling,
            "simulated HOAP-2 joint server running at 1 kHz"
        );
        let mut buf = [0u8; MAX_DATAGRAM];
        while !stop.load(Ordering::Relaxed) && !self.shutdown {
            let deadline = pacer.deadline(self.sim.time());
            self.clock.sleep_until(deadline);
            let wake = self.clock.now();
            self.wake_up(&mut pacer, wake, deadline, &mut buf);
        }
        let report = self.report();
        info!(
            time = %self.sim.time(),
            success_rate = ?report.success_rate.map(|r| r.0),
            "simulated joint server stopped"
        );
        Ok(report)
    }

    /// Starts [`run`](Self::run) on its own thread, named `rhythm-sim`; `stop` is an
    /// `Arc<AtomicBool>` or a `&'static AtomicBool` (such as `rhythm_rt::signal::stop_on_signals`'s).
    pub fn spawn<S>(self, stop: S) -> Result<JoinHandle<Result<Report, RuntimeError>>, RuntimeError>
    where
        S: Deref<Target = AtomicBool> + Send + 'static,
    {
        std::thread::Builder::new()
            .name("rhythm-sim".to_owned())
            .spawn(move || self.run(&stop))
            .map_err(|e| RuntimeError::Thread(e.to_string()))
    }

    fn enter_realtime(&mut self) -> Result<Scheduling, RuntimeError> {
        let t = &self.config.timing;
        let granted = rhythm_rt::sched::make_realtime(&rhythm_rt::Request {
            fifo_priority: if t.realtime { t.fifo_priority } else { 0 },
            mlock: t.realtime,
            cpu: t.cpu,
            require: t.require_realtime,
        })?;
        if !granted.complete() {
            warn!(
                granted = %granted.describe(),
                "real-time scheduling refused in part: expect more lateness"
            );
        }
        Ok(match (granted.fifo(), granted.locked()) {
            (true, true) => Scheduling::Fifo,
            (true, false) => Scheduling::FifoUnlocked,
            (false, _) => Scheduling::Normal,
        })
    }

    /// Everything one wake-up does; see the module documentation.
    fn wake_up(&mut self, pacer: &mut Pacer, wake: Duration, deadline: Duration, buf: &mut [u8]) {
        let plan = pacer.plan(wake, self.sim.time());
        if plan.steps == 0 && plan.lost.is_zero() {
            // Woken before the deadline (the clock returned early): sleep again.
            return;
        }
        let lt = &mut self.counts.loop_timing;
        lt.wakeups += 1;
        let late = wake.saturating_sub(deadline);
        self.lateness
            .record(u64::try_from(late.as_nanos()).unwrap_or(u64::MAX));
        if plan.steps > 1 {
            lt.pauses_integrated += 1;
            lt.steps_caught_up += plan.steps - 1;
        }
        if !plan.lost.is_zero() {
            lt.pauses_beyond_cap += 1;
            lt.lost_ms += u64::try_from(plan.lost.as_millis()).unwrap_or(u64::MAX);
            self.sim.latch_clock_slip();
            if let Some(suppressed) = self.logs.pause.allow(wake) {
                warn!(
                    lost_ms = plan.lost.as_millis() as u64,
                    suppressed,
                    "paused longer than the catch-up cap: simulated time now lags the wall clock"
                );
            }
        }
        let arrival = self.sim.time() + Duration::from_nanos(plan.steps * STEP_NS);
        self.receive(arrival, wake, buf);

        let faults_before = self.sim.faults();
        let phase_before = self.sim.phase();
        let mut state_due = false;
        for _ in 0..plan.steps {
            let t = self.sim.time();
            while let Some(((targets, src), due)) = self.targets_in.pop_due(t) {
                if self.delivered_from != Some(src) {
                    self.sim.begin_session();
                    self.delivered_from = Some(src);
                }
                let outcome = self.sim.on_targets(&targets, due);
                if let crate::simulator::TargetOutcome::Applied { clamped: true } = outcome
                    && let Some(suppressed) = self.logs.clamp.allow(wake)
                {
                    warn!(
                        sequence = targets.sequence,
                        suppressed, "target beyond a joint limit: clamped"
                    );
                }
            }
            while let Some((push, at)) = self.push_schedule.due(t) {
                self.sim.push(
                    usize::from(push.joint),
                    push.torque,
                    Duration::from_millis(u64::from(push.duration_ms)),
                    at,
                );
            }
            self.sim.step_1ms();
            if self.sim.time() >= self.next_state {
                state_due = true;
                while self.next_state <= self.sim.time() {
                    self.next_state += self.state_period;
                }
            }
        }
        self.log_transitions(phase_before, faults_before);

        if state_due && let Some(_dest) = self.destination() {
            let state = self.sim.next_state();
            self.states_out.push(state, self.sim.time());
        }
        while let Some((state, _)) = self.states_out.pop_due(self.sim.time()) {
            self.send_state(&state, wake, buf);
        }

        if let Some(pause) = self.pauses.due(self.sim.time()) {
            self.counts.loop_timing.pauses_injected += 1;
            let until = self.clock.now() + pause;
            self.clock.sleep_until(until);
        }
    }

    fn log_transitions(&self, phase_before: Phase, faults_before: FaultFlags) {
        let phase = self.sim.phase();
        if phase != phase_before && matches!(phase, Phase::Holding | Phase::Faulted) {
            warn!(phase = ?phase, time = %self.sim.time(), "targets stopped");
        }
        let faults = self.sim.faults();
        if faults != faults_before && !faults.is_empty() {
            warn!(faults = ?faults, time = %self.sim.time(), "fault latched");
        }
    }

    fn destination(&self) -> Option<SocketAddr> {
        self.state_to.or(self.senders.current())
    }

    fn send_state(&mut self, state: &JointState, wake: Duration, buf: &mut [u8]) {
        let Some(dest) = self.destination() else {
            return;
        };
        let result = state
            .encode(buf)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
            .and_then(|len| self.socket.send_to(&buf[..len], dest));
        match result {
            Ok(_) => self.counts.states_sent += 1,
            Err(e) => {
                self.counts.send_errors += 1;
                if let Some(suppressed) = self.logs.send.allow(wake) {
                    warn!(%dest, suppressed, "cannot send JointState: {e}");
                }
            }
        }
    }

    /// Reads the socket until it is empty or the per-tick limit is reached.
    fn receive(&mut self, arrival: SimTime, wake: Duration, buf: &mut [u8]) {
        for _ in 0..self.config.network.max_datagrams_per_tick {
            let (len, src) = match self.socket.recv_from(buf) {
                Ok(got) => got,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => return,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    // e.g. ECONNREFUSED reported for an earlier send; the socket stays usable.
                    if let Some(suppressed) = self.logs.rejected.allow(wake) {
                        warn!(suppressed, "UDP receive: {e}");
                    }
                    continue;
                }
            };
            match Datagram::decode(&buf[..len], self.key.as_ref()) {
                Ok(Datagram::JointTargets(targets)) => match self.senders.admit(src, arrival) {
                    Admission::Follow => self.targets_in.push((targets, src), arrival),
                    Admission::NotPeer => {
                        self.counts.rejected.wrong_peer += 1;
                        if let Some(suppressed) = self.logs.wrong_peer.allow(wake) {
                            warn!(%src, suppressed, "JointTargets from a sender other than the peer: dropped");
                        }
                    }
                    Admission::OtherSender => {
                        self.counts.rejected.other_sender += 1;
                        if let Some(suppressed) = self.logs.wrong_peer.allow(wake) {
                            warn!(
                                %src,
                                followed = ?self.senders.current(),
                                suppressed,
                                "JointTargets while another sender is followed: dropped"
                            );
                        }
                    }
                },
                Ok(Datagram::Control(control)) => self.serve(control, src, arrival, wake, buf),
                Ok(_) => self.counts.rejected.wrong_kind += 1,
                Err(e) => self.reject(e, src, wake),
            }
        }
    }

    fn reject(&mut self, error: DecodeError, src: SocketAddr, wake: Duration) {
        let r = &mut self.counts.rejected;
        match error.category() {
            ErrorCategory::Framing => r.framing += 1,
            ErrorCategory::Version => r.version += 1,
            ErrorCategory::Auth => r.auth += 1,
            ErrorCategory::Value => r.value += 1,
        }
        if let Some(suppressed) = self.logs.rejected.allow(wake) {
            warn!(%src, suppressed, "datagram rejected: {error}");
        }
    }

    fn serve(
        &mut self,
        control: Control,
        src: SocketAddr,
        now: SimTime,
        wake: Duration,
        buf: &mut [u8],
    ) {
        if !self.control_allow.iter().any(|net| net.contains(src.ip())) {
            self.counts.rejected.control_source += 1;
            if let Some(suppressed) = self.logs.control.allow(wake) {
                warn!(%src, suppressed, "command from a source not on network.control_allow: refused");
            }
            return;
        }
        if self.key.is_some()
            && let Err(e) = self.counters_seen.accept(src, control.counter, unix_us())
        {
            self.counts.rejected.control += 1;
            if let Some(suppressed) = self.logs.control.allow(wake) {
                warn!(%src, suppressed, "command refused: {e}");
            }
            return;
        }
        self.counts.commands += 1;
        let mut text = ReplyText::new();
        let code = match control.command {
            Command::Status => {
                let mut json = [0u8; rhythm_wire::TEXT_CAPACITY];
                match self.report().write_reply_json(&mut json) {
                    Some(len) => {
                        // serde_json writes UTF-8; the length fits by construction.
                        let _ = text.push_str(std::str::from_utf8(&json[..len]).unwrap_or(""));
                        ReplyCode::Ok
                    }
                    None => {
                        let _ = text.push_str("the status does not fit a reply");
                        ReplyCode::Failed
                    }
                }
            }
            Command::ResetFault => {
                let _ = write!(text, "cleared {:?}", self.sim.faults());
                self.sim.reset_faults();
                ReplyCode::Ok
            }
            Command::Push(p) => {
                self.sim.push(
                    usize::from(p.joint),
                    p.torque,
                    Duration::from_millis(u64::from(p.duration_ms)),
                    now,
                );
                ReplyCode::Ok
            }
            Command::Shutdown => {
                self.shutdown = true;
                ReplyCode::Ok
            }
            Command::SetMode(mode) => {
                let guided = mode == Mode::Teach;
                let changed = self.sim.set_guided(guided);
                let _ = text.push_str(match (guided, changed) {
                    (true, true) => "guided: the joints yield to a hand",
                    (true, false) => "already guided",
                    (false, true) => "stiff: the joints follow the targets",
                    (false, false) => "already stiff",
                });
                if changed {
                    info!(
                        guided,
                        "guided mode {}",
                        if guided { "entered" } else { "left" }
                    );
                }
                ReplyCode::Ok
            }
            _ => {
                let _ = text.push_str(
                    "the simulator serves Status, ResetFault, Push, SetMode and Shutdown",
                );
                ReplyCode::Unsupported
            }
        };
        let reply = Reply {
            counter: control.counter,
            code,
            text,
        };
        let result = reply
            .encode(buf)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
            .and_then(|len| self.socket.send_to(&buf[..len], src));
        if let Err(e) = result
            && let Some(suppressed) = self.logs.send.allow(wake)
        {
            warn!(%src, suppressed, "cannot send Reply: {e}");
        }
    }

    /// The statistics now.
    pub fn report(&self) -> Report {
        let s = self.sim.stats();
        let period = self.sim.params().target_period;
        let us = |ns: u64| Rounded(ns as f64 / 1000.0);
        let h = &self.lateness;
        let mut loop_timing = self.counts.loop_timing;
        loop_timing.late_p50_us = us(h.quantile(0.50));
        loop_timing.late_p90_us = us(h.quantile(0.90));
        loop_timing.late_p99_us = us(h.quantile(0.99));
        loop_timing.late_max_us = us(h.max());
        Report {
            time_s: Rounded(self.sim.time().as_secs_f64()),
            phase: self.sim.phase(),
            faults: FaultNames(self.sim.faults()),
            scheduling: self.scheduling,
            targets: s.targets,
            success_rate: s.success_rate(period).map(Rounded),
            link_up_s: Rounded(s.link_up_steps as f64 * 1e-3),
            rejected: self.counts.rejected,
            tracking_rms: s.tracking.map(|t| Rounded(t.rms())),
            tracking_max: s.tracking.map(|t| Rounded(t.max())),
            hard_stop_hits: s.hard_stop_hits_total(),
            torque_saturated_steps: s.torque_saturated_steps,
            fault_counts: s.faults,
            pushes: s.pushes,
            loop_timing,
            states_sent: self.counts.states_sent,
            send_errors: self.counts.send_errors,
            commands: self.counts.commands,
            injected: (self.targets_in.profile().is_active()
                || self.states_out.profile().is_active())
            .then(|| Injected {
                targets: *self.targets_in.stats(),
                states: *self.states_out.stats(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn the_pacer_starts_on_a_whole_millisecond_plus_the_offset() {
        let p = Pacer::new(
            Duration::from_micros(10_400),
            Duration::from_micros(250),
            200 * MS,
        );
        assert_eq!(p.deadline(SimTime::ZERO), Duration::from_micros(12_250));
        assert_eq!(
            p.deadline(SimTime::from_millis(5)),
            Duration::from_micros(17_250)
        );
    }

    #[test]
    fn the_pacer_integrates_missed_steps_up_to_the_cap_then_loses_time() {
        let mut p = Pacer::new(Duration::ZERO, Duration::ZERO, 200 * MS);
        let mut now = SimTime::ZERO;
        // On time: one step per deadline.
        for _ in 0..10 {
            let d = p.deadline(now);
            assert_eq!(p.plan(d + Duration::from_micros(30), now).steps, 1);
            now += STEP;
        }
        // Woken early: nothing to do.
        assert_eq!(
            p.plan(p.deadline(now) - Duration::from_micros(1), now)
                .steps,
            0
        );
        // A 110 ms pause: the 110 missed steps plus the one due.
        let d = p.deadline(now);
        let Plan { steps, lost } = p.plan(d + 110 * MS, now);
        assert_eq!((steps, lost), (111, Duration::ZERO));
        now += 111 * MS;
        assert_eq!(p.deadline(now), d + 111 * MS);
        // A 500 ms pause: the cap, and 301 ms lost; the schedule moves on from the wake-up.
        let d = p.deadline(now);
        let Plan { steps, lost } = p.plan(d + 500 * MS, now);
        assert_eq!((steps, lost), (200, 301 * MS));
        now += 200 * MS;
        assert_eq!(p.lost(), 301 * MS);
        assert_eq!(p.deadline(now), d + 501 * MS);
        assert_eq!(p.plan(p.deadline(now), now).steps, 1);
    }
}
