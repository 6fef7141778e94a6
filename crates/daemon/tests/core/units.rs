//! The default configuration learns a demonstration in any units: each DOF's range is learned
//! from the demonstration, the learned y never steps while it settles, replay maps onto the
//! workspace as learning did, and a stored primitive replays the same way.

use crate::harness::{Bench, OMEGA, assert_smooth, config};
use rhythm_daemon::DaemonConfig;
use rhythm_learner::Learner;
use rhythm_wire::Mode;

/// The largest change of y between ticks, per DOF, over `seconds` of wake-ups.
fn run_watching_y(bench: &mut Bench, seconds: f64) -> [f64; 2] {
    let mut last = [
        bench.controller.learner().y(0),
        bench.controller.learner().y(1),
    ];
    let mut step = [0.0f64; 2];
    for _ in 0..(seconds * 100.0).round() as usize {
        bench.wake(30_000);
        for (d, s) in step.iter_mut().enumerate() {
            let y = bench.controller.learner().y(d);
            *s = s.max((y - last[d]).abs());
            last[d] = y;
        }
    }
    step
}

#[test]
fn pixels_are_learned_without_a_configured_range_and_nothing_steps() {
    // The default daemon (no min/max) fed a figure-8 of ±300 px by ±180 px about (960, 540).
    let mut bench = Bench::new(&DaemonConfig::default());
    let step = run_watching_y(&mut bench, 20.0);
    let c = *bench.controller.counters();
    assert_eq!(c.rejected_samples, 0, "{c:?}");
    assert!(c.settling_ticks > 0 && c.settling_ticks <= 100, "{c:?}");
    assert!(c.learned_ticks > 500, "nothing learned: {c:?}");
    let status = bench.controller.status(0);
    assert!(status.locked[0], "{status:?}");
    // The learned range puts the demonstration's extent at ±fill (0.5): ±600 px about 960, and
    // ±360 px about 540, to the sampling of the peaks.
    let (x, y) = (status.range[0].unwrap(), status.range[1].unwrap());
    for ((lo, hi), (centre, half)) in [(x, (960.0, 600.0)), (y, (540.0, 360.0))] {
        assert!(
            (0.5 * (lo + hi) - centre).abs() < 0.01 * half
                && (0.5 * (hi - lo) / half - 1.0).abs() < 0.01,
            "range [{lo}, {hi}] for {centre} ± {half}"
        );
    }
    // The desired trajectory never stepped while the range settled: y moved at most what the
    // figure-8 moves in a tick at its amplitude (0.5) and frequency (Ω, 2Ω), with room for the
    // learner's own transient.
    let tick = 0.01;
    assert!(
        step[0] < 3.0 * 0.5 * OMEGA * tick,
        "x stepped by {}",
        step[0]
    );
    assert!(
        step[1] < 3.0 * 0.5 * 2.0 * OMEGA * tick,
        "y stepped by {}",
        step[1]
    );
    assert_smooth(&bench.model, &bench.trace);
}

#[test]
fn replay_and_a_stored_primitive_map_as_learning_did() {
    let mut bench = Bench::new(&DaemonConfig::default());
    bench.run(20.0);
    let range = bench.controller.status(0).range;
    let primitive = bench.primitive();
    assert!(bench.controller.set_mode(Mode::Replay).code == rhythm_wire::ReplyCode::Ok);
    // In replay the range is frozen, whatever the input does.
    bench.run(5.0);
    assert_eq!(bench.controller.status(0).range, range);
    // The replay spans ±fill of the workspace, as the demonstration did while learning.
    let mut extent = [(f64::INFINITY, f64::NEG_INFINITY); 2];
    for _ in 0..300 {
        bench.wake(30_000);
        for (d, e) in extent.iter_mut().enumerate() {
            let y = bench.controller.learner().y(d);
            *e = (e.0.min(y), e.1.max(y));
        }
    }
    for (lo, hi) in extent {
        assert!(
            (0.5 * (hi - lo) - 0.5).abs() < 0.05,
            "replay spans [{lo}, {hi}]"
        );
    }
    // The stored primitive is in the normalised units: loaded into this daemon and into another
    // that never saw the demonstration (and has no range), it replays the same y, which the
    // mapping turns into the same hand points.
    let mut other = Bench::new(&DaemonConfig::default());
    let load = || Box::new(Learner::from_primitive(&primitive).unwrap());
    bench.controller.replace_learner(load());
    other.controller.replace_learner(load());
    for _ in 0..200 {
        bench.wake(30_000);
        other.wake(30_000);
        for d in 0..2 {
            assert_eq!(
                bench.controller.learner().y(d),
                other.controller.learner().y(d)
            );
        }
    }
    assert!(bench.controller.status(0).range[0].is_some());
    assert!(other.controller.status(0).range.iter().all(Option::is_none));
}

#[test]
fn a_fixed_range_that_does_not_fit_is_refused_by_reason() {
    // A range of [−1, 1] for a demonstration in pixels: every tick beyond ±10.
    let mut c = config();
    for d in &mut c.input.dofs {
        d.min = Some(-1.0);
        d.max = Some(1.0);
    }
    let mut bench = Bench::new(&c);
    bench.run(3.0);
    let counters = *bench.controller.counters();
    assert!(counters.rejected_beyond_range > 250, "{counters:?}");
    assert_eq!(counters.rejected_samples, counters.rejected_beyond_range);
    assert_eq!(counters.rejected_not_finite + counters.learned_ticks, 0);
}
