//! The synth source: sent on a virtual clock into a loopback socket, and written as a
//! demonstration CSV that `rhythm learn`'s parser reads back exactly.

use crate::support::Receiver;
use rhythm_feed::clock::{Clock, ManualClock};
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::SenderThread;
use rhythm_feed::source::synth::{run_synth, sample_count, write_csv};
use rhythm_io::Demo;
use rhythm_signals::{HandMotion, HandParams, Shape, Synth};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

#[test]
fn synth_samples_are_the_generator_at_k_over_rate() {
    let synth = Synth::new("drums", None, 11).unwrap();
    let Synth::Hand(hand) = &synth else {
        unreachable!()
    };
    let rx = Receiver::new();
    let clock = ManualClock::new();
    let n = sample_count(50.0, 4.0) as usize;
    assert_eq!(n, 200);
    let got = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(n));
        let (queue, feeder) = SenderThread::start(&rx.config(Overflow::DropOldest)).unwrap();
        let stop = AtomicBool::new(false);
        run_synth(
            &synth,
            50.0,
            Some(4.0),
            &mut Outlet::new(3, &queue, feeder.counters(), &stop),
            &clock,
        )
        .unwrap();
        drop(queue);
        assert_eq!(feeder.finish().sent, n as u64);
        got.join().unwrap()
    });
    assert_eq!(clock.now(), Duration::from_millis(3980));
    for (k, s) in got.iter().enumerate() {
        assert_eq!(
            (s.sequence, s.time_ns),
            (k as u64 + 1, k as u64 * 20_000_000)
        );
        assert_eq!(s.channels(), hand.sample(k as f64 / 50.0));
    }
    assert!(rx.is_quiet(Duration::from_millis(100)));
}

#[test]
fn a_synth_csv_is_a_demonstration_with_the_same_values() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["figure8", "fig4"] {
        let path = dir.path().join(format!("{name}.csv"));
        let synth = Synth::new(name, None, 5).unwrap();
        assert_eq!(write_csv(&synth, 100.0, 3.0, &path).unwrap(), 300);
        let demo = Demo::read(&path).unwrap();
        assert_eq!(demo.names, synth.channel_names());
        assert_eq!(demo.t.len(), 300);
        let mut v = [0.0; 8];
        for (k, (t, row)) in demo.t.iter().zip(&demo.rows).enumerate() {
            assert_eq!(*t, k as f64 / 100.0);
            let n = synth.sample(*t, &mut v);
            assert_eq!(row.as_slice(), &v[..n], "{name} row {k}");
        }
    }
}

#[test]
fn a_csv_too_short_to_be_a_demonstration_is_refused_and_nothing_is_left() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.csv");
    let synth = Synth::Hand(HandMotion::new(Shape::Circle, HandParams::default(), 0).unwrap());
    assert!(write_csv(&synth, 100.0, 0.01, &path).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
