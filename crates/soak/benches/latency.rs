//! Latency of the daemon's real-time path on loopback: an `InputSample` datagram in, the
//! `JointTargets` datagram out.
//!
//! `cargo bench -p rhythm-soak --bench latency`. Two figures:
//!
//! * `latency/iteration` (criterion): the loop awake. Send a sample (and the robot's state), run
//!   one `LoopShell::iteration` — the daemon's own loop body: drain both sockets, the controller
//!   tick (learner, IK, shaper, limit check), encode, send — and receive the target on the
//!   robot's socket. The loop runs on a synthetic 100 Hz clock, as fast as it can. p50 and p99 of
//!   every sample, and of the iteration's CPU time alone, are printed after criterion's figures.
//! * `live`: a running daemon (`Daemon::spawn`, its loop on the real clock and its scheduling).
//!   A sample goes out at a random moment of the 10 ms tick; the time until the next target
//!   reaches the robot's socket is the daemon's reaction time: the wait for the next tick plus
//!   the path above. p50 and p99 over 1000 samples are printed.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group};
use rand::{Rng, SeedableRng};
use rhythm_daemon::controller::{Controller, Settings};
use rhythm_daemon::runtime::{LoopShell, ShellParts};
use rhythm_daemon::schedule::Wake;
use rhythm_daemon::{Daemon, DaemonConfig, Options, Snapshot};
use rhythm_histogram::Histogram;
use rhythm_learner::{Learner, LearnerParams};
use rhythm_robot::{JOINT_COUNT, RobotModel};
use rhythm_rt::time as rt;
use rhythm_wire::{
    FaultFlags, InputSample, JointState, JointTargets, MAX_DATAGRAM, Message, StatusFlags,
};

const PERIOD: u64 = 10_000_000;

fn socket() -> UdpSocket {
    UdpSocket::bind("127.0.0.1:0").expect("a loopback socket")
}

fn addr(s: &UdpSocket) -> SocketAddr {
    s.local_addr().expect("bound")
}

/// The figure-8 sample of tick `k` (normalised units, within the default DOF ranges).
fn sample(k: u64, time_ns: u64) -> InputSample {
    let t = k as f64 * 0.01;
    let w = std::f64::consts::TAU * 0.8;
    let xy = [0.6 * (w * t).sin(), 0.3 * (2.0 * w * t).sin()];
    InputSample::new(1, k, time_ns, &xy).expect("a valid sample")
}

/// A joint state at `positions`, answering target `last`.
fn state(seq: u64, last: u64, time_ns: u64, positions: [f64; JOINT_COUNT]) -> JointState {
    JointState {
        sequence: seq,
        last_target: last,
        time_ns,
        positions,
        velocities: [0.0; JOINT_COUNT],
        torques: [0.0; JOINT_COUNT],
        status: StatusFlags::empty(),
        faults: FaultFlags::empty(),
    }
}

fn send(socket: &UdpSocket, message: &impl Message, to: SocketAddr) {
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = message.encode(&mut buf).expect("encodes");
    socket.send_to(&buf[..n], to).expect("sent");
}

/// The daemon's loop body on real sockets, on a synthetic clock.
struct Path {
    shell: LoopShell,
    feeder: UdpSocket,
    robot: UdpSocket,
    input_addr: SocketAddr,
    state_addr: SocketAddr,
    k: u64,
    base: u64,
    last_target: u64,
    positions: [f64; JOINT_COUNT],
    buf: [u8; MAX_DATAGRAM],
    // Channels the shell talks to; kept open.
    _commands: crossbeam_channel::Sender<rhythm_daemon::runtime::LoopCommand>,
    events: crossbeam_channel::Receiver<rhythm_daemon::runtime::LoopEvent>,
}

impl Path {
    fn new() -> Self {
        let config = DaemonConfig::default();
        let params = LearnerParams::default();
        let model = RobotModel::hoap2();
        let learner = Box::new(Learner::new(&params, 2).expect("a learner"));
        let snapshots = (0..4).map(|_| Snapshot::for_learner(&learner)).collect();
        let controller =
            Controller::new(&config, Settings::new(&config, params.dt), &model, learner)
                .expect("a controller");
        let (input, robot_side, robot) = (socket(), socket(), socket());
        for s in [&input, &robot_side] {
            s.set_nonblocking(true).expect("non-blocking");
        }
        robot
            .set_read_timeout(Some(Duration::from_secs(1)))
            .expect("a timeout");
        let (commands, command_rx) = crossbeam_channel::bounded(16);
        let (event_tx, events) = crossbeam_channel::bounded(1024);
        let (input_addr, state_addr) = (addr(&input), addr(&robot_side));
        let shell = LoopShell::new(ShellParts {
            controller,
            input,
            robot: robot_side,
            robot_addr: addr(&robot),
            input_allow: config.input_allowlist(),
            max_per_tick: config.net.max_datagrams_per_tick,
            commands: command_rx,
            events: event_tx,
            record: None,
            snapshots,
            kernel_timestamps: false,
        });
        Self {
            shell,
            feeder: socket(),
            robot,
            input_addr,
            state_addr,
            k: 0,
            base: rt::monotonic_ns(),
            last_target: 0,
            positions: model.rest_configuration(),
            buf: [0; MAX_DATAGRAM],
            _commands: commands,
            events,
        }
    }

    /// One sample in, one iteration, one target out: (wall ns from the send to the target's
    /// arrival, CPU ns of the iteration).
    fn once(&mut self) -> (u64, u64) {
        self.k += 1;
        let tick = self.base + self.k * PERIOD;
        let start = Instant::now();
        send(&self.feeder, &sample(self.k, tick), self.input_addr);
        let robot_state = state(self.k, self.last_target, tick, self.positions);
        send(&self.robot, &robot_state, self.state_addr);
        let wake = Wake {
            tick_time: tick,
            missed: 0,
            lateness: 0,
            period: PERIOD,
        };
        let cpu = rt::thread_cpu_ns();
        self.shell.iteration(tick, wake, || tick);
        let cpu = rt::thread_cpu_ns() - cpu;
        // The first iteration only sees the robot's state: no target yet.
        if self.k > 1 {
            let (n, _) = self.robot.recv_from(&mut self.buf).expect("a target");
            let target = JointTargets::decode(&self.buf[..n]).expect("a valid target");
            self.last_target = target.sequence;
            self.positions = target.positions;
        }
        let wall = start.elapsed().as_nanos() as u64;
        while self.events.try_recv().is_ok() {}
        (wall, cpu)
    }
}

fn percentiles(name: &str, h: &Histogram) {
    let p = h.percentiles();
    println!(
        "{name}: n = {}, p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        p.count,
        p.p50 as f64 / 1e3,
        p.p99 as f64 / 1e3,
        p.max as f64 / 1e3
    );
}

fn iteration(c: &mut Criterion) {
    let mut path = Path::new();
    // Ten seconds of learning first, so that the ticks measured are steady-state ones.
    for _ in 0..1000 {
        path.once();
    }
    let (mut wall, mut cpu) = (Histogram::new(), Histogram::new());
    c.bench_function("latency/iteration", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let (w, c) = path.once();
                wall.record(w);
                cpu.record(c);
                total += Duration::from_nanos(w);
            }
            total
        })
    });
    percentiles("latency/iteration input → target (wall)", &wall);
    percentiles("latency/iteration the iteration alone (CPU)", &cpu);
    // The same path at the loop's own pace: 10 ms asleep between iterations, as the daemon's
    // loop is, so that each iteration starts with whatever the machine left in the caches.
    let (mut wall, mut cpu) = (Histogram::new(), Histogram::new());
    for _ in 0..1000 {
        std::thread::sleep(Duration::from_millis(10));
        let (w, c) = path.once();
        wall.record(w);
        cpu.record(c);
    }
    percentiles("latency/paced input → target (wall)", &wall);
    percentiles("latency/paced the iteration alone (CPU)", &cpu);
}

/// The reaction time of a running daemon: a sample at a random moment, the next target.
fn live() {
    let mut config = DaemonConfig::default();
    let any: SocketAddr = "127.0.0.1:0".parse().expect("an address");
    (config.net.input, config.net.control, config.net.joint_state) = (any, any, any);
    let store = std::env::temp_dir().join(format!("rhythm-latency-{}", std::process::id()));
    config.store.dir = store.clone();
    config.log.level = "warn".into();
    let params = LearnerParams::default();
    let mut daemon = Daemon::bind(&config, &params, Options::default()).expect("the daemon binds");
    let addrs = daemon.addrs();
    let (robot, feeder) = (socket(), socket());
    robot
        .set_read_timeout(Some(Duration::from_secs(1)))
        .expect("a timeout");
    daemon.set_robot(addr(&robot));
    let handle = daemon.spawn().expect("the daemon runs");
    let model = RobotModel::hoap2();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut buf = [0u8; MAX_DATAGRAM];
    let (mut last, mut positions) = (0, model.rest_configuration());
    let mut reaction = Histogram::new();
    send(
        &robot,
        &state(1, 0, rt::monotonic_ns(), positions),
        addrs.joint_state,
    );
    for k in 1..=1100u64 {
        std::thread::sleep(Duration::from_micros(rng.random_range(0..10_000)));
        // Forget the targets that left before this sample.
        robot.set_nonblocking(true).expect("non-blocking");
        while robot.recv_from(&mut buf).is_ok() {}
        robot.set_nonblocking(false).expect("blocking");
        let start = Instant::now();
        send(&feeder, &sample(k, rt::monotonic_ns()), addrs.input);
        let Ok((n, _)) = robot.recv_from(&mut buf) else {
            // The link is not up yet (no state seen): answer, and go on.
            send(
                &robot,
                &state(k + 1, last, rt::monotonic_ns(), positions),
                addrs.joint_state,
            );
            continue;
        };
        let took = start.elapsed().as_nanos() as u64;
        if let Ok(target) = JointTargets::decode(&buf[..n]) {
            (last, positions) = (target.sequence, target.positions);
            // The first 100 samples warm the learner up.
            if k > 100 {
                reaction.record(took);
            }
        }
        send(
            &robot,
            &state(k + 1, last, rt::monotonic_ns(), positions),
            addrs.joint_state,
        );
    }
    handle.shutdown();
    let _ = handle.join();
    let _ = std::fs::remove_dir_all(store);
    percentiles(
        "latency/live input → next target (100 Hz loop, real clock)",
        &reaction,
    );
}

criterion_group!(benches, iteration);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
    // `cargo test --benches` runs each bench once: skip the 11-second live probe there.
    if !std::env::args().any(|a| a == "--test") {
        live();
    }
}
