//! Bad values in `InputSample`s while the daemon learns and drives the arm: NaN (quiet,
//! negative, signalling) and ±infinity in a channel are refused at the input port; finite but
//! huge values (beyond ±`MAX_NORMALISED` once normalised) are taken off the wire and refused
//! by the core before the learner sees them. Neither reaches the learner's output or a target:
//! every y and target the daemon recorded is finite, every target within the joint limits and
//! one velocity step from the last (or from the arm), and the joint server refused none and
//! clamped none.

use super::{Run, no_jump, port, recording, sim_clamps};
use rhythm_daemon::controller::MAX_NORMALISED;
use rhythm_daemon::status::Status;
use rhythm_rt::time as rt;
use rhythm_soak::rig;
use rhythm_wire::{InputSample, MAX_DATAGRAM, Message};
use serde_json::Value;
use std::net::UdpSocket;
use std::time::Duration;

/// Sampling instants (100 Hz, so 5 s).
const SAMPLES: u64 = 500;
/// Every `EVERY`-th sample is a bad one, so that each bad sample's neighbours are good.
const EVERY: u64 = 5;
/// Offset of `channels[0]` in an InputSample datagram (docs/PROTOCOL.md).
const CHANNELS_OFFSET: usize = 32;

/// What goes in place of a good reading.
#[derive(Debug, Clone, Copy)]
enum Bad {
    /// Not finite: written into the bytes of a valid datagram (no `InputSample` holds one).
    Raw(u64),
    /// Finite, valid on the wire, far beyond the DOF's range.
    Huge(f64),
}

const BAD: [Bad; 8] = [
    Bad::Raw(0x7ff8_0000_0000_0000), // NaN
    Bad::Raw(0xfff8_0000_0000_0000), // −NaN
    Bad::Raw(0x7ff0_0000_0000_0001), // signalling NaN
    Bad::Raw(0x7ff0_0000_0000_0000), // +∞
    Bad::Raw(0xfff0_0000_0000_0000), // −∞
    Bad::Huge(1e300),
    Bad::Huge(-1e12),
    Bad::Huge(f64::MAX),
];

/// The good reading at `t` s: a figure-8 of ±150 × ±60 px at 1 Hz (the DOF ranges are ±200
/// and ±100 px).
fn figure8(t: f64) -> [f64; 2] {
    let w = std::f64::consts::TAU * t;
    [150.0 * w.sin(), 60.0 * (2.0 * w).sin()]
}

/// What the sender sent.
#[derive(Debug, Default)]
struct Sent {
    good: u64,
    non_finite: u64,
    huge: u64,
    skipped: u64,
}

/// Sends `SAMPLES` samples of device 1 at 100 Hz on absolute deadlines, every `EVERY`-th one
/// bad (in channel 0 or 1 in turn); an instant already past by more than a period is skipped.
fn send(to: std::net::SocketAddr) -> Sent {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut sent = Sent::default();
    let start = rt::monotonic_ns() + 10_000_000;
    for k in 1..=SAMPLES {
        let due = start + k * 10_000_000;
        rt::sleep_until(due);
        if rt::monotonic_ns() > due + 10_000_000 {
            sent.skipped += 1;
            continue;
        }
        let mut xy = figure8(k as f64 * 0.01);
        let bad = (k % EVERY == 0).then(|| BAD[(k / EVERY) as usize % BAD.len()]);
        let channel = (k / EVERY) as usize / BAD.len() % 2;
        if let Some(Bad::Huge(v)) = bad {
            // Beyond what the core takes once normalised onto the DOF's range.
            let (min, max) = [rig::X_RANGE, rig::Y_RANGE][channel];
            let normalised = 2.0 * (v - min) / (max - min) - 1.0;
            assert!(!(normalised.is_finite() && normalised.abs() <= MAX_NORMALISED));
            xy[channel] = v;
        }
        let n = InputSample::new(1, k, due, &xy)
            .unwrap()
            .encode(&mut buf)
            .unwrap();
        match bad {
            Some(Bad::Raw(bits)) => {
                let at = CHANNELS_OFFSET + 8 * channel;
                buf[at..at + 8].copy_from_slice(&bits.to_le_bytes());
                assert!(!f64::from_bits(bits).is_finite());
                sent.non_finite += 1;
            }
            Some(Bad::Huge(_)) => sent.huge += 1,
            None => sent.good += 1,
        }
        socket.send_to(&buf[..n], to).unwrap();
    }
    sent
}

#[test]
fn non_finite_and_huge_input_values_never_reach_the_learner_or_a_target() {
    let mut run = Run::new(|_| {});
    run.start_sim();
    run.start_daemon(&["--record", "run.mcap"]);
    run.wait(Duration::from_secs(10), "the robot link", Status::link_up);
    let before = run.control.status().unwrap();
    let sent = send(run.config.net.input);
    std::thread::sleep(Duration::from_millis(300));
    let after = run.control.status().unwrap();
    eprintln!("values: sent {sent:?}; status {after:?}");
    assert!(sent.non_finite >= 50 && sent.huge >= 30, "{sent:?}");

    // The non-finite ones are refused at the port, the rest taken.
    let (b, a) = (port(&before, "input"), port(&after, "input"));
    assert_eq!(
        a.refused - b.refused,
        sent.non_finite,
        "refused at the input port"
    );
    assert_eq!(
        a.ok - b.ok,
        sent.good + sent.huge,
        "taken at the input port"
    );
    // The core refuses every learner tick whose demonstration a huge sample reached: at least
    // one per huge sample (their spans do not overlap) unless a pause dropped the ticks, at most
    // the two it lies between, or more while it was held as the newest.
    let learner = |s: &Status| s.learner.expect("the status has the learner's counters");
    let held = |s: &Status| s.input.expect("the status has the input's counters").held;
    let (l0, l1) = (learner(&before), learner(&after));
    let rejected = l1.rejected - l0.rejected;
    let dropped = l1.dropped - l0.dropped;
    let held = held(&after) - held(&before);
    assert!(
        rejected + dropped >= sent.huge && rejected <= 2 * sent.huge + held,
        "{rejected} ticks refused ({dropped} dropped, {held} held) for {} huge samples",
        sent.huge
    );
    assert!(l1.ticks - l0.ticks >= 400, "{after:?}");
    let omega = after.omega[0];
    assert!(omega.is_finite() && omega > 0.0, "Ω = {omega}");
    assert_eq!(after.targets.map(|t| t.limit_clamps), Some(0), "{after:?}");

    // The joint server took every target: none malformed or non-finite, none clamped.
    let sim = run.sim_status();
    assert!(sim["targets"]["received"].as_u64().unwrap() >= 400, "{sim}");
    assert_eq!(sim_clamps(&sim), 0, "{sim}");
    let refused: u64 = sim["rejected"]
        .as_object()
        .expect("the joint server's refusals")
        .values()
        .filter_map(Value::as_u64)
        .sum();
    assert_eq!(refused, 0, "{sim}");
    run.shutdown();

    // Every tick recorded: the learner's output finite and within the demonstration's range
    // (a huge value learned would pull it far out), every target finite, within its limits
    // and within one velocity step of the last.
    let ticks = recording(&run, "run.mcap");
    let ys = || ticks.iter().flat_map(|t| t.y.iter());
    assert!(ys().all(|y| y.is_finite()), "a non-finite y was recorded");
    let max_y = ys().fold(0.0f64, |m, y| m.max(y.abs()));
    eprintln!("values: {} ticks recorded, max |y| {max_y}", ticks.len());
    assert!(max_y <= 2.0, "max |y| = {max_y}");
    let targets = ticks.iter().filter(|t| t.targets.is_some()).count();
    assert!(targets >= 400, "{targets} targets");
    // The link may drop for a host pause beyond the robot timeout and restart the targets.
    assert!(no_jump(&ticks) >= 1);
}
