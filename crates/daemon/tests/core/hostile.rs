//! A stateful fuzz of what the controller receives: between the honest robot's and feeder's
//! datagrams, arbitrary valid JointStates and InputSamples (any sequence, time stamp, flags and
//! finite values) arriving at arbitrary times, with mode switches and fault resets. Nothing may
//! panic (the release profile checks overflow), and no target may leave beyond a joint limit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rhythm_robot::JOINT_COUNT;
use rhythm_wire::{FaultFlags, InputSample, JointState, Mode, StatusFlags};

use crate::harness::{Bench, config};

/// A number a hostile peer might pick: an edge, something small, or anything.
fn number(rng: &mut ChaCha8Rng) -> u64 {
    match rng.random_range(0..4) {
        0 => [0, 1, u64::MAX, u64::MAX - 1, 1 << 63][rng.random_range(0..5)],
        1 => rng.random_range(0..2000),
        _ => rng.random(),
    }
}

/// A finite float: mostly in the joints' range, sometimes anything finite.
fn finite(rng: &mut ChaCha8Rng) -> f64 {
    if rng.random_bool(0.8) {
        rng.random_range(-4.0..4.0)
    } else {
        loop {
            let x = f64::from_bits(rng.random());
            if x.is_finite() {
                return x;
            }
        }
    }
}

/// An arrival time near the daemon's clock `now`, or anywhere.
fn arrival(rng: &mut ChaCha8Rng, now: u64) -> u64 {
    match rng.random_range(0..3) {
        0 => now.saturating_sub(rng.random_range(0..5_000_000_000)),
        1 => now.saturating_add(rng.random_range(0..5_000_000_000)),
        _ => number(rng),
    }
}

fn joint_state(rng: &mut ChaCha8Rng) -> JointState {
    JointState {
        sequence: number(rng),
        last_target: number(rng),
        time_ns: number(rng),
        positions: std::array::from_fn(|_| finite(rng)),
        velocities: std::array::from_fn(|_| finite(rng)),
        torques: std::array::from_fn(|_| finite(rng)),
        status: StatusFlags::from_bits(rng.random::<u32>() & StatusFlags::ALL.bits())
            .unwrap_or_default(),
        faults: FaultFlags::from_bits(rng.random::<u32>() & FaultFlags::ALL.bits())
            .unwrap_or_default(),
    }
}

fn input_sample(rng: &mut ChaCha8Rng) -> InputSample {
    let n = rng.random_range(0..=rhythm_wire::MAX_CHANNELS);
    let channels: Vec<f64> = (0..n).map(|_| finite(rng)).collect();
    let device = if rng.random_bool(0.5) {
        1
    } else {
        rng.random()
    };
    InputSample::new(device, number(rng), number(rng), &channels).unwrap()
}

#[test]
fn arbitrary_valid_datagrams_at_arbitrary_times_crash_nothing_and_pass_no_limit() {
    let mut sent = 0;
    for seed in 0..12u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut bench = Bench::new(&config());
        for tick in 0..400 {
            let now = bench.schedule.deadline();
            for _ in 0..rng.random_range(0..3) {
                let state = joint_state(&mut rng);
                let at = arrival(&mut rng, now);
                bench.controller.on_joint_state(at, &state);
            }
            for _ in 0..rng.random_range(0..3) {
                let sample = input_sample(&mut rng);
                let at = arrival(&mut rng, now);
                bench.controller.on_input(at, &sample);
            }
            match rng.random_range(0..100) {
                0 => drop(bench.controller.set_mode(Mode::Replay)),
                1 => drop(bench.controller.set_mode(Mode::Hold)),
                2 => drop(bench.controller.set_mode(Mode::Learn)),
                3 => drop(bench.controller.reset_fault()),
                _ => {}
            }
            let late = if rng.random_bool(0.05) {
                rng.random_range(0..300_000_000)
            } else {
                30_000
            };
            bench.wake(late);
            if let Some((_, t)) = bench.trace.targets.last() {
                assert!(
                    bench.model.within_limits(&t.positions),
                    "seed {seed}, tick {tick}: {:?}",
                    t.positions
                );
                for i in 0..JOINT_COUNT {
                    let v = t.velocities.map_or(0.0, |v| v[i]);
                    assert!(
                        v.abs() <= bench.model.joint(i).limits.velocity_max,
                        "seed {seed}, tick {tick}: joint {i} at {v} rad/s"
                    );
                }
            }
        }
        assert_eq!(bench.trace.wakes, 400);
        // The fuzz reached the shaper: the link came up and targets went out.
        sent += bench.trace.targets.len();
    }
    assert!(sent > 12 * 100, "only {sent} targets in 12 runs");
}
