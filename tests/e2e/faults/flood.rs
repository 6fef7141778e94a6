//! An input flood: 100 000 valid samples a second for 2 s on the daemon's input port, while it
//! learns and drives the arm. The loop keeps its deadlines — judged against a bare timer probe
//! on the same deadlines over the same window — reads a bounded number of datagrams per tick,
//! and its memory stays where it was.

use super::{Run, port};
use rhythm_daemon::status::Status;
use rhythm_rt::time as rt;
use rhythm_soak::child::Memory;
use rhythm_soak::probe::{Probe, daemon_timing};
use rhythm_wire::{InputSample, MAX_DATAGRAM, Message};
use std::net::UdpSocket;
use std::time::Duration;

const RATE: u64 = 100_000;
const SECONDS: u64 = 2;

/// Sends `RATE` samples a second for `SECONDS`, in bursts every millisecond on absolute
/// deadlines (catching up after a late wake-up); returns how long it took (ns).
fn flood(to: std::net::SocketAddr) -> u64 {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let start = rt::monotonic_ns();
    let total = RATE * SECONDS;
    let mut sent = 0u64;
    let mut ms = 0u64;
    while sent < total {
        ms += 1;
        rt::sleep_until(start + ms * 1_000_000);
        let elapsed = rt::monotonic_ns() - start;
        let due = (elapsed as u128 * RATE as u128 / 1_000_000_000) as u64;
        while sent < due.min(total) {
            sent += 1;
            // Device 1, as the demonstration: a 100 kHz "mouse" on a small circle.
            let t = sent as f64 * 1e-5;
            let xy = [50.0 * t.cos(), 50.0 * t.sin()];
            let sample = InputSample::new(1, sent, start + sent * 10_000, &xy).unwrap();
            let n = sample.encode(&mut buf).unwrap();
            let _ = socket.send_to(&buf[..n], to);
        }
    }
    rt::monotonic_ns() - start
}

#[test]
fn an_input_flood_keeps_the_loop_on_its_deadlines_in_bounded_memory() {
    let mut run = Run::new(|_| {});
    run.start_sim();
    run.start_daemon(&[]);
    let feeder = run.feed();
    run.wait(Duration::from_secs(10), "the robot link", Status::link_up);
    std::thread::sleep(Duration::from_secs(2));
    let pid = run.daemon.as_ref().unwrap().pid();
    let mut timing = daemon_timing(&run.config, 0.01);
    // The probe sleeps like the loop (SCHED_FIFO where permitted) but does not lock the test
    // process's memory. It runs from before the first status to after the last, so that every
    // host pause the loop's figures can hold is in the probe's too.
    timing.realtime.mlock = false;
    let probe = Probe::start(timing).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    let before = run.control.status().unwrap();
    let memory_before = Memory::of(pid).unwrap();
    let took = flood(run.config.net.input);
    let after = run.control.status().unwrap();
    let memory_after = Memory::of(pid).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    let seen = probe.stop();
    drop(feeder);

    let (d_ticks, d_missed) = (
        after.timing.ticks - before.timing.ticks,
        after.timing.missed - before.timing.missed,
    );
    let all = d_ticks + d_missed;
    let growth = memory_after.rss_kib as i64 - memory_before.rss_kib as i64;
    let read = port(&after, "input").rx - port(&before, "input").rx;
    eprintln!(
        "flood: {} samples in {:.2} s; the loop: {d_ticks} ticks, {d_missed} missed, {read} \
         datagrams read, RSS {} → {} KiB; the probe: {} ticks, {} missed; exec µs since start \
         {:?}",
        RATE * SECONDS,
        took as f64 * 1e-9,
        memory_before.rss_kib,
        memory_after.rss_kib,
        seen.timing.ticks,
        seen.timing.missed,
        after.timing.exec_us
    );
    // The bound: missed ticks no more than the probe's plus 0.5 % of all ticks.
    let allowed = seen.timing.missed + (all as f64 * 0.005).ceil() as u64;
    assert!(
        d_missed <= allowed,
        "the loop missed {d_missed} of {all} ticks during the flood, the probe {} of {}",
        seen.timing.missed,
        seen.timing.ticks + seen.timing.missed
    );
    // A bounded number of datagrams per tick: the rest waited in, or overflowed, the socket.
    let cap = run.config.net.max_datagrams_per_tick as u64;
    assert!(
        read > 0 && read <= cap * d_ticks,
        "read {read} in {d_ticks} ticks"
    );
    // The loop kept driving the arm, and the daemon still answers.
    let targets = port(&after, "joint_state").tx - port(&before, "joint_state").tx;
    assert!(
        targets + 5 >= d_ticks,
        "{targets} targets in {d_ticks} ticks"
    );
    assert!(growth < 1024, "resident memory grew by {growth} KiB");
    run.shutdown();
}
