//! The runtime over real loopback UDP with real sockets, and on a scripted clock. Timeouts
//! exist only for liveness; assertions are on counts and values.

use std::cell::{Cell, RefCell};
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use rhythm_robot::RobotModel;
use rhythm_sim::{Clock, Report, Runtime, RuntimeError, SimConfig};
use rhythm_wire::{
    Command, Control, ControlKey, FaultFlags, JointState, JointTargets, MAX_DATAGRAM, Message,
    Push, Reply, ReplyCode,
};

use crate::target;

/// Generous, for liveness only.
const LIVENESS: Duration = Duration::from_secs(20);

fn config(sets: &[&str]) -> SimConfig {
    let mut all = vec![
        "network.listen=127.0.0.1:0".to_owned(),
        "timing.realtime=false".to_owned(),
        // States to the peer or the latest sender (the tests' sockets), not the daemon's port.
        "network.state_to=\"\"".to_owned(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    SimConfig::from_toml_with_sets(None, &all).unwrap()
}

struct Server {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Result<Report, RuntimeError>>,
}

fn start(config: &SimConfig) -> Server {
    let runtime = Runtime::bind(&RobotModel::hoap2(), config).unwrap();
    let addr = runtime.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let thread = runtime.spawn(stop.clone()).unwrap();
    Server { addr, stop, thread }
}

impl Server {
    fn stop(self) -> Report {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.join().unwrap().unwrap()
    }
}

fn client() -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    s
}

fn send_targets(socket: &UdpSocket, to: SocketAddr, targets: &JointTargets) {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = targets.encode(&mut buf).unwrap();
    socket.send_to(&buf[..len], to).unwrap();
}

/// Receives JointStates until `done` says so; panics after the liveness timeout.
fn states_until(socket: &UdpSocket, mut done: impl FnMut(&JointState) -> bool) -> JointState {
    let start = Instant::now();
    let mut buf = [0u8; MAX_DATAGRAM];
    loop {
        assert!(
            start.elapsed() < LIVENESS,
            "no such state within {LIVENESS:?}"
        );
        if let Ok((len, _)) = socket.recv_from(&mut buf)
            && let Ok(state) = JointState::decode(&buf[..len])
            && done(&state)
        {
            return state;
        }
    }
}

/// Sends a command and waits for its reply.
fn command(
    socket: &UdpSocket,
    to: SocketAddr,
    command: Command,
    counter: u64,
    key: Option<&ControlKey>,
) -> Option<Reply> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = Control { counter, command }.encode(&mut buf, key).unwrap();
    socket.send_to(&buf[..len], to).unwrap();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) {
        if let Ok((len, _)) = socket.recv_from(&mut buf)
            && let Ok(reply) = Reply::decode(&buf[..len])
            && reply.counter == counter
        {
            return Some(reply);
        }
    }
    None
}

fn status(socket: &UdpSocket, to: SocketAddr, counter: u64) -> serde_json::Value {
    let reply = command(socket, to, Command::Status, counter, None).expect("a Status reply");
    assert_eq!(reply.code, ReplyCode::Ok);
    serde_json::from_str(reply.text.as_str()).unwrap()
}

#[test]
fn follows_targets_from_the_peer_and_reports_states_to_it() {
    let server = start(&config(&[]));
    let daemon = client();
    let model = RobotModel::hoap2();
    let mut goal = model.rest_configuration();
    goal[0] = 0.5;
    goal[4] = 0.5;
    for k in 1..=60u64 {
        send_targets(&daemon, server.addr, &target(k, goal, None));
        std::thread::sleep(Duration::from_millis(10));
    }
    // The arm gets there (liveness: simulated time follows the wall clock), reporting the
    // last target it applied.
    let state = states_until(&daemon, |s| s.last_target == 60);
    assert!(state.faults.is_empty() || state.faults == FaultFlags::CLOCK_SLIP);
    // Keep the link up while the arm settles.
    let mut k = 60;
    let settled = loop {
        k += 1;
        send_targets(&daemon, server.addr, &target(k, goal, None));
        std::thread::sleep(Duration::from_millis(10));
        let s = states_until(&daemon, |_| true);
        if (s.positions[0] - 0.5).abs() < 1e-3 && (s.positions[4] - 0.5).abs() < 1e-3 {
            break s;
        }
        assert!(k < 2000, "never settled: {:?}", s.positions);
    };
    assert!(settled.sequence > 0);

    let v = status(&daemon, server.addr, 1);
    assert_eq!(v["targets"]["received"], k);
    assert_eq!(v["targets"]["applied"], k);
    assert_eq!(v["targets"]["duplicated"], 0);
    assert_eq!(v["targets"]["out_of_order"], 0);
    assert_eq!(v["rejected"]["wrong_peer"], 0);
    assert!(v["states_sent"].as_u64().unwrap() > 0);
    assert_eq!(v["scheduling"], "normal");
    let report = server.stop();
    assert_eq!(report.targets.received, k);
    assert_eq!(report.commands, 1);
}

#[test]
fn targets_from_another_sender_are_counted_and_dropped() {
    let daemon = client();
    let peer = daemon.local_addr().unwrap();
    let server = start(&config(&[&format!("network.peer={peer}")]));
    let intruder = client();
    let q = RobotModel::hoap2().rest_configuration();
    for k in 1..=5 {
        send_targets(&intruder, server.addr, &target(k, q, None));
    }
    send_targets(&daemon, server.addr, &target(1, q, None));
    // States go to the configured peer even before a target.
    let state = states_until(&daemon, |s| s.last_target == 1);
    assert_eq!(state.last_target, 1);
    // Garbage and a datagram of the wrong kind are counted by class.
    daemon
        .send_to(b"not a rhythm datagram", server.addr)
        .unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = state.encode(&mut buf).unwrap();
    daemon.send_to(&buf[..len], server.addr).unwrap();
    let v = loop {
        let v = status(&daemon, server.addr, 7);
        if v["rejected"]["wrong_kind"] == 1 {
            break v;
        }
    };
    assert_eq!(v["rejected"]["wrong_peer"], 5);
    assert_eq!(v["rejected"]["framing"], 1);
    assert_eq!(v["targets"]["received"], 1);
    server.stop();
}

#[test]
fn commands_reset_faults_push_a_joint_and_shut_the_server_down() {
    let server = start(&config(&[
        "watchdog.hold_after_ms=20",
        "watchdog.fault_after_ms=50",
    ]));
    let ctl = client();
    let q = RobotModel::hoap2().rest_configuration();
    send_targets(&ctl, server.addr, &target(1, q, None));
    // No more targets: WATCHDOG after 50 ms of simulated time.
    let state = states_until(&ctl, |s| s.faults.contains(FaultFlags::WATCHDOG));
    assert!(state.status.contains(rhythm_wire::StatusFlags::HOLDING));
    let reply = command(&ctl, server.addr, Command::ResetFault, 1, None).unwrap();
    assert_eq!(reply.code, ReplyCode::Ok);
    assert!(
        reply.text.as_str().contains("WATCHDOG"),
        "{}",
        reply.text.as_str()
    );
    let state = states_until(&ctl, |s| !s.faults.contains(FaultFlags::WATCHDOG));
    assert!(
        state
            .status
            .contains(rhythm_wire::StatusFlags::AWAITING_TARGET)
    );

    let push = Push {
        joint: 2,
        torque: 1.0,
        duration_ms: 2000,
    };
    assert_eq!(
        command(&ctl, server.addr, Command::Push(push), 2, None)
            .unwrap()
            .code,
        ReplyCode::Ok
    );
    let pushed = states_until(&ctl, |s| {
        s.status.contains(rhythm_wire::StatusFlags::PUSH_ACTIVE)
    });
    assert!(pushed.sequence > state.sequence);
    let unsupported = command(&ctl, server.addr, Command::Recognize, 3, None).unwrap();
    assert_eq!(unsupported.code, ReplyCode::Unsupported);

    let reply = command(&ctl, server.addr, Command::Shutdown, 4, None).unwrap();
    assert_eq!(reply.code, ReplyCode::Ok);
    let report = server.thread.join().unwrap().unwrap();
    assert_eq!(report.fault_counts.watchdog, 1);
    assert_eq!(report.fault_counts.resets, 1);
    assert_eq!(report.pushes, 1);
    assert_eq!(report.commands, 4);
}

#[test]
fn with_a_key_only_signed_fresh_commands_are_served() {
    let hex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
    let key = ControlKey::from_hex(hex).unwrap();
    let server = start(&config(&[&format!("network.control_key=\"{hex}\"")]));
    let ctl = client();
    assert!(
        command(&ctl, server.addr, Command::Status, now_us(), None).is_none(),
        "unsigned"
    );
    assert!(
        command(&ctl, server.addr, Command::Status, 5, Some(&key)).is_none(),
        "counter before the start"
    );
    let counter = now_us();
    let reply = command(&ctl, server.addr, Command::Status, counter, Some(&key)).unwrap();
    assert_eq!(reply.code, ReplyCode::Ok);
    assert!(
        command(&ctl, server.addr, Command::Status, counter, Some(&key)).is_none(),
        "replayed"
    );
    let report = server.stop();
    assert_eq!(report.rejected.auth, 1);
    assert_eq!(report.rejected.control, 2);
    assert_eq!(report.commands, 1);
}

/// A clock that advances only when the loop sleeps, by exactly what it asked plus a fixed
/// lateness, with scripted pauses; it stops the loop at a set time.
struct ScriptedClock {
    now: Cell<Duration>,
    lateness: Duration,
    pauses: RefCell<Vec<(Duration, Duration)>>,
    stop_at: Duration,
    stop: Arc<AtomicBool>,
}

impl ScriptedClock {
    fn new(
        now: Duration,
        lateness: Duration,
        pauses: Vec<(Duration, Duration)>,
        stop_at: Duration,
        stop: Arc<AtomicBool>,
    ) -> Self {
        Self {
            now: Cell::new(now),
            lateness,
            pauses: RefCell::new(pauses),
            stop_at,
            stop,
        }
    }
}

impl Clock for ScriptedClock {
    fn now(&self) -> Duration {
        self.now.get()
    }

    fn sleep_until(&self, deadline: Duration) {
        let mut now = self.now.get().max(deadline) + self.lateness;
        let mut pauses = self.pauses.borrow_mut();
        if let Some(i) = pauses.iter().position(|&(at, _)| at <= now) {
            now += pauses.remove(i).1;
        }
        self.now.set(now);
        if now >= self.stop_at {
            self.stop.store(true, Ordering::SeqCst);
        }
    }
}

#[test]
fn after_a_pause_the_missed_milliseconds_are_integrated_up_to_the_cap() {
    let stop = Arc::new(AtomicBool::new(false));
    let s = Duration::from_secs(1);
    let ms = Duration::from_millis(1);
    let clock = ScriptedClock::new(
        10 * s,
        Duration::from_micros(20),
        // Two VM pauses: 110 ms (within the 200 ms cap) and 350 ms (beyond it).
        vec![(11 * s, 110 * ms), (12 * s, 350 * ms)],
        14 * s,
        stop.clone(),
    );
    let runtime = Runtime::with_clock(&RobotModel::hoap2(), &config(&[]), clock).unwrap();
    let report = runtime.run(&stop).unwrap();
    let l = report.loop_timing;
    assert_eq!(l.pauses_integrated, 2);
    // Each wake-up runs the step due plus the missed ones: 110, then 199 of 350 (the cap
    // of 200 steps in all), and 151 ms are lost.
    assert_eq!(l.steps_caught_up, 110 + 199);
    assert_eq!(l.pauses_beyond_cap, 1);
    assert_eq!(l.lost_ms, 151);
    assert!(report.faults.0.contains(FaultFlags::CLOCK_SLIP));
    assert_eq!(report.fault_counts.clock_slip, 1);
    // Simulated time followed the wall clock (4 s from the first whole millisecond after
    // 10 s plus the 250 µs offset) less the 151 ms lost.
    let sim_ms = (report.time_s.0 * 1000.0).round() as i64;
    assert!((sim_ms - (4000 - 151 - 1)).abs() <= 1, "{sim_ms}");
    // Lateness: 20 µs at every ordinary wake-up, the pause at its two.
    assert!(
        (20.0..=21.3).contains(&l.late_p50_us.0),
        "{:?}",
        l.late_p50_us
    );
    assert!(
        (20.0..=21.3).contains(&l.late_p99_us.0),
        "{:?}",
        l.late_p99_us
    );
    assert!(
        (l.late_max_us.0 - 350_020.0).abs() < 1.0,
        "{:?}",
        l.late_max_us
    );
}

#[test]
fn injected_pauses_stop_the_loop_and_are_caught_up() {
    let stop = Arc::new(AtomicBool::new(false));
    let clock = ScriptedClock::new(
        Duration::from_secs(1),
        Duration::ZERO,
        Vec::new(),
        Duration::from_secs(4),
        stop.clone(),
    );
    let cfg = config(&["faults.pause_ms=40", "faults.pause_every_ms=1000"]);
    let report = Runtime::with_clock(&RobotModel::hoap2(), &cfg, clock)
        .unwrap()
        .run(&stop)
        .unwrap();
    let l = report.loop_timing;
    assert!((2..=3).contains(&l.pauses_injected), "{l:?}");
    assert_eq!(l.pauses_integrated, l.pauses_injected);
    // A 40 ms stop right after a step: 40 steps due at the next wake-up, 39 of them missed.
    assert_eq!(l.steps_caught_up, 39 * l.pauses_injected);
    assert_eq!(l.pauses_beyond_cap, 0);
}

fn now_us() -> u64 {
    u64::try_from(
        SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap()
            .as_micros(),
    )
    .unwrap()
}

#[test]
fn one_sender_is_followed_and_another_takes_over_only_after_its_silence() {
    // A hold timeout far beyond any pause of the host, so that the followed sender is never
    // silent by accident while it streams.
    let server = start(&config(&[
        "watchdog.hold_after_ms=400",
        "watchdog.fault_after_ms=5000",
    ]));
    let daemon = client();
    let intruder = client();
    let q = RobotModel::hoap2().rest_configuration();
    for k in 1..=30u64 {
        send_targets(&daemon, server.addr, &target(k, q, None));
        // A foreign target with the highest sequence: refused, and it blocks nothing.
        send_targets(&intruder, server.addr, &target(u64::MAX, q, None));
        std::thread::sleep(Duration::from_millis(5));
    }
    let state = states_until(&daemon, |s| s.last_target == 30);
    assert!(state.faults.is_empty() || state.faults == FaultFlags::CLOCK_SLIP);
    let v = status(&daemon, server.addr, 1);
    assert_eq!(v["rejected"]["other_sender"], 30, "{v}");
    assert_eq!(v["targets"]["applied"], 30, "{v}");
    assert_eq!(v["targets"]["sessions"], 1, "{v}");
    // The daemon falls silent; once the arm holds, the other sender is followed, from its own
    // sequence, and the states go to it.
    states_until(&daemon, |s| {
        s.status.contains(rhythm_wire::StatusFlags::HOLDING)
    });
    for k in 7..=9u64 {
        send_targets(&intruder, server.addr, &target(k, q, None));
    }
    states_until(&intruder, |s| s.last_target == 9);
    let report = server.stop();
    assert_eq!(report.targets.sessions, 2);
    assert_eq!(report.targets.applied, 33);
}

#[test]
fn a_counter_far_ahead_locks_no_one_out_and_each_sender_has_its_own_order() {
    let hex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
    let key = ControlKey::from_hex(hex).unwrap();
    let server = start(&config(&[&format!("network.control_key=\"{hex}\"")]));
    let (a, b) = (client(), client());
    assert!(
        command(&a, server.addr, Command::Status, u64::MAX, Some(&key)).is_none(),
        "2^64 - 1 is far ahead of the clock"
    );
    let early = now_us();
    let late = now_us() + 1000;
    for (ctl, counter) in [(&a, late), (&b, early)] {
        let reply = command(ctl, server.addr, Command::Status, counter, Some(&key)).unwrap();
        assert_eq!(reply.code, ReplyCode::Ok);
    }
    assert!(
        command(&b, server.addr, Command::Status, early, Some(&key)).is_none(),
        "replayed by the same sender"
    );
    let reply = command(
        &a,
        server.addr,
        Command::Shutdown,
        now_us() + 2000,
        Some(&key),
    )
    .unwrap();
    assert_eq!(reply.code, ReplyCode::Ok);
    let report = server.thread.join().unwrap().unwrap();
    assert_eq!(report.rejected.control, 2);
    assert_eq!(report.commands, 3);
}

#[test]
fn commands_from_a_source_not_on_the_allowlist_are_refused_and_counted() {
    let server = start(&config(&["network.control_allow=[\"127.0.0.2\"]"]));
    let ctl = client();
    assert!(command(&ctl, server.addr, Command::ResetFault, 1, None).is_none());
    let report = server.stop();
    assert_eq!(report.rejected.control_source, 1);
    assert_eq!(report.fault_counts.resets, 0);
    assert_eq!(report.commands, 0);
}
