//! The bare timer probe: a thread that only sleeps to the daemon loop's absolute deadlines, with
//! the daemon's scheduling, so that a run can tell what the host did to any sleeper (this
//! machine's host stops both vCPUs for up to 110 ms) from what the daemon's loop did itself.
//!
//! It uses the daemon's own pieces — [`Schedule`] (the grid `k · period + offset` on
//! CLOCK_MONOTONIC, which every process shares, and the overrun policy), [`rt::wait_until`]
//! (sleep, then spin the last `spin`), [`rhythm_rt::sched::make_realtime`] (SCHED_FIFO, mlockall, 1 ns timer
//! slack) and [`LoopStats`] — so the two are measured by the same arithmetic. It allocates
//! nothing in its loop.
//!
//! After each wake-up it also runs a fixed workload shaped like the daemon's tick, and measures
//! its CPU time with the clock the daemon's loop uses for its own work: the tick's system calls
//! (a 160-byte datagram sent to its own loopback socket, read back, and one more read that finds
//! the socket empty) and a pure computation (a chain of square roots) making up the rest of
//! [`WORK_NS`], calibrated at its start. The kernel of this machine charges interrupt time, the
//! deferred work run on the way out of a system call and the host's short stops of a vCPU to
//! whichever thread was running (no IRQ time accounting; the nested host's steal time is not
//! reported), so a fixed workload's CPU time has a tail that is the host's, not the code's: its
//! p99.9 minus its p50 is the inflation a tick of that shape sees in the same run. (A pure
//! computation alone under-reads it: over 60-s soaks its p99.9 rose 30–200 µs above its p50
//! while the daemon's rose 200–350 µs, in stalls of 100–400 µs that fell in any part of a tick.)

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use rhythm_daemon::DaemonConfig;
use rhythm_daemon::controller::Settings;
use rhythm_daemon::runtime::Timing;
use rhythm_daemon::schedule::Schedule;
use rhythm_daemon::status::{LoopStats, LoopSummary};
use rhythm_rt::time as rt;

/// The loop timing of a daemon with `config` whose learner ticks every `dt` seconds: exactly
/// what `Daemon::spawn` gives its loop thread.
pub fn daemon_timing(config: &DaemonConfig, dt: f64) -> Timing {
    let settings = Settings::new(config, dt);
    Timing {
        period_ns: settings.period_ns,
        offset_ns: config.timing.offset_us * 1000,
        spin_ns: config.timing.spin_us * 1000,
        realtime: config.timing.realtime(),
    }
}

/// CPU time of the probe's fixed workload per wake-up (ns): about the daemon's tick's median
/// CPU time on this machine (`rhythm soak` reports both), so that the two are exposed alike.
pub const WORK_NS: u64 = 60_000;

/// The system-call half of the workload: the daemon's tick sends one datagram and drains its
/// sockets until they are empty.
#[derive(Debug)]
struct Io {
    socket: UdpSocket,
    to: SocketAddr,
    out: [u8; 160],
    buf: [u8; 256],
}

impl Io {
    fn new() -> std::io::Result<Io> {
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        socket.set_nonblocking(true)?;
        let to = socket.local_addr()?;
        Ok(Io {
            socket,
            to,
            out: [0x5a; 160],
            buf: [0; 256],
        })
    }

    /// Sends one datagram to itself and reads until the socket is empty.
    fn round(&mut self) {
        let _ = self.socket.send_to(&self.out, self.to);
        while self.socket.recv(&mut self.buf).is_ok() {}
    }
}

/// A dependent chain of `n` square roots: pure CPU work the optimiser cannot drop or shorten.
fn workload(n: u64) -> f64 {
    let mut x = 1.5_f64;
    for i in 0..n {
        x = std::hint::black_box(x * 1.000_000_1 + i as f64 * 1e-12).sqrt() + 0.5;
    }
    x
}

/// CPU time of `f` (ns), the median of `trials` runs.
fn median_cpu_ns(trials: usize, mut f: impl FnMut()) -> u64 {
    let mut times: Vec<u64> = (0..trials)
        .map(|_| {
            let start = rt::thread_cpu_ns();
            f();
            rt::thread_cpu_ns().saturating_sub(start)
        })
        .collect();
    times.sort_unstable();
    times[times.len() / 2]
}

/// CPU time of `workload(n)` (ns), the median of `trials` runs.
fn workload_cpu_ns(n: u64, trials: usize) -> u64 {
    median_cpu_ns(trials, || {
        std::hint::black_box(workload(n));
    })
}

/// The number of steps of [`workload`] that takes `target_ns` of CPU time here, at least 1.
fn calibrate(target_ns: u64) -> u64 {
    let n = 10_000;
    let per_step = workload_cpu_ns(n, 21).max(1) as f64 / n as f64;
    ((target_ns as f64 / per_step) as u64).max(1)
}

/// What the probe saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProbeReport {
    /// Wake-ups, overruns, missed deadlines, and the percentiles of lateness and period error
    /// (ns); `exec` and `exec_cpu`: wall and CPU time of the fixed workload (see the module).
    pub timing: LoopSummary,
    /// Steps of the workload's computation per wake-up, calibrated so that with its system calls
    /// it takes about [`WORK_NS`].
    pub work_steps: u64,
    /// Whether SCHED_FIFO was granted.
    pub fifo: bool,
    /// Whether mlockall was granted (false when not asked for).
    pub mlock: bool,
}

impl ProbeReport {
    /// Missed deadlines as a fraction of all deadlines (wake-ups + missed).
    pub fn missed_fraction(&self) -> f64 {
        let all = self.timing.ticks + self.timing.missed;
        if all == 0 {
            0.0
        } else {
            self.timing.missed as f64 / all as f64
        }
    }
}

/// A running probe; [`stop`](Probe::stop) ends it and returns what it saw.
#[derive(Debug)]
pub struct Probe {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<ProbeReport>,
}

impl Probe {
    /// Starts the probe on its own thread (`rhythm-probe`) with `timing`.
    pub fn start(timing: Timing) -> std::io::Result<Probe> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let io = Io::new()?;
        let thread = std::thread::Builder::new()
            .name("rhythm-probe".into())
            .spawn(move || run(timing, io, &flag))?;
        Ok(Probe { stop, thread })
    }

    /// Stops the probe at its next wake-up and returns its figures.
    pub fn stop(self) -> ProbeReport {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or(ProbeReport {
            timing: LoopSummary::default(),
            work_steps: 0,
            fifo: false,
            mlock: false,
        })
    }
}

fn run(timing: Timing, mut io: Io, stop: &AtomicBool) -> ProbeReport {
    // The probe measures what the host does to a sleeper; it never refuses to run.
    let granted = rhythm_rt::sched::make_realtime(&rhythm_rt::Request {
        require: false,
        ..timing.realtime
    })
    .ok();
    let io_ns = median_cpu_ns(21, || io.round());
    let work_steps = calibrate(WORK_NS.saturating_sub(io_ns));
    let mut stats = LoopStats::new(timing.period_ns);
    let mut schedule = Schedule::new(timing.period_ns, timing.offset_ns, rt::monotonic_ns());
    while !stop.load(Ordering::Relaxed) {
        let now = rt::wait_until(schedule.deadline(), timing.spin_ns);
        let wake = schedule.wake(now);
        stats.wake(&wake);
        let cpu = rt::thread_cpu_ns();
        io.round();
        std::hint::black_box(workload(work_steps));
        stats.work(
            rt::monotonic_ns().saturating_sub(now),
            rt::thread_cpu_ns().saturating_sub(cpu),
        );
    }
    ProbeReport {
        timing: stats.summary(),
        work_steps,
        fifo: granted.as_ref().is_some_and(|g| g.fifo()),
        mlock: granted.as_ref().is_some_and(|g| g.locked()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_probe_takes_the_daemon_s_grid_and_counts_its_wake_ups() {
        let config = DaemonConfig::default();
        let timing = daemon_timing(&config, 0.01);
        assert_eq!(timing.period_ns, 10_000_000);
        assert_eq!(timing.offset_ns, config.timing.offset_us * 1000);
        // A short, unprivileged probe (no FIFO, no mlock) on a 1 ms grid: it wakes, and every
        // deadline is either a wake-up or a missed tick.
        let probe = Probe::start(Timing {
            period_ns: 1_000_000,
            offset_ns: 0,
            realtime: rhythm_rt::Request::default(),
            ..timing
        })
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(30));
        let report = probe.stop();
        assert!(report.timing.ticks >= 1, "{report:?}");
        assert_eq!(report.timing.lateness.count, report.timing.ticks);
        assert!(!report.fifo && !report.mlock);
        assert!((0.0..1.0).contains(&report.missed_fraction()));
        assert_eq!(report.timing.exec_cpu.count, report.timing.ticks);
    }

    #[test]
    fn the_workload_s_system_calls_send_and_drain_one_datagram() {
        let mut io = Io::new().unwrap();
        io.round();
        // The datagram was read back: the socket is empty.
        assert!(io.socket.recv(&mut io.buf).is_err());
        assert!(median_cpu_ns(5, || io.round()) < WORK_NS * 10);
    }

    #[test]
    fn the_workload_is_calibrated_to_its_cpu_time() {
        let n = calibrate(WORK_NS);
        let measured = workload_cpu_ns(n, 11) as f64;
        // Generous: this machine's host may stop a vCPU in any of the trials.
        assert!(
            (0.5..2.0).contains(&(measured / WORK_NS as f64)),
            "{n} steps took {measured} ns"
        );
        // Twice the steps, about twice the time: the chain is not optimised away.
        let double = workload_cpu_ns(2 * n, 11) as f64;
        assert!(
            (1.5..2.6).contains(&(double / measured)),
            "{double} vs {measured}"
        );
    }
}
