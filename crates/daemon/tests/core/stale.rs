//! Input older than `stale_ms` is no demonstration: learning pauses (the weights stay as they
//! are), status says so, and learning resumes when samples come back.

use crate::harness::{Bench, DEVICE_BEHIND, MS, START, config};
use rhythm_daemon::input::Presence;

#[test]
fn stale_input_pauses_learning_until_samples_return() {
    let mut bench = Bench::new(&config());
    // The feeder is silent for device times 12 s to 15 s after the start.
    let device_start = START - DEVICE_BEHIND;
    bench.silent = vec![(device_start + 12_000 * MS, device_start + 15_000 * MS)];
    bench.run(12.0);
    assert!(
        bench.controller.counters().learned_ticks > 100,
        "learning locked"
    );
    assert_eq!(bench.controller.status(0).presence, Presence::Interpolated);
    // Within 200 ms of the last sample the newest one is held.
    bench.run(0.1);
    assert_eq!(bench.controller.status(0).presence, Presence::Held);
    bench.run(0.2);
    let status = bench.controller.status(bench.schedule.deadline());
    assert_eq!(status.presence, Presence::Stale);
    assert!(status.input_age_ns.unwrap() > 200 * MS);
    let learned = bench.controller.counters().learned_ticks;
    let weights: Vec<Vec<f64>> = bench.primitive().dofs.iter().map(|d| d.w.clone()).collect();
    bench.run(2.0);
    // Nothing was learned while there was no demonstration.
    assert_eq!(bench.controller.counters().learned_ticks, learned);
    let now: Vec<Vec<f64>> = bench.primitive().dofs.iter().map(|d| d.w.clone()).collect();
    assert_eq!(now, weights);
    // The samples come back: learning resumes (once the clocks have locked again).
    bench.run(8.0);
    assert!(bench.controller.status(0).presence.present());
    let c = bench.controller.counters();
    assert!(
        c.learned_ticks > learned + 50,
        "{learned} {c:?} {:?}",
        bench.controller.status(0).locked
    );
}
