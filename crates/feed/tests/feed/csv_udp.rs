//! The csv source end to end: a recording in a temporary file, played back on a virtual clock,
//! datagrams on a loopback socket.

use crate::support::Receiver;
use rhythm_feed::clock::{Clock, ManualClock};
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::SenderThread;
use rhythm_feed::source::csv::{Playback, run_playback};
use rhythm_io::Demo;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

#[test]
fn every_row_is_sent_in_order_with_its_values_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demo.csv");
    let rows = 400;
    let mut text = String::from("t,x,y,z\n");
    let mut want = Vec::new();
    for k in 0..rows {
        // Irregular sampling, an offset start and awkward values.
        let t = 3.5 + k as f64 * 0.01 + if k % 3 == 0 { 0.002 } else { 0.0 };
        let row = [
            (k as f64 * 0.1).sin() * 250.0,
            -(k as f64) / 7.0,
            1e-9 * k as f64,
        ];
        text.push_str(&format!("{t},{},{},{}\n", row[0], row[1], row[2]));
        want.push((t, row));
    }
    std::fs::write(&path, text).unwrap();
    let playback = Playback::new(Demo::read(&path).unwrap(), 1.0, false).unwrap();

    let rx = Receiver::new();
    let clock = ManualClock::new();
    clock.advance(Duration::from_secs(100));
    let got = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(rows));
        let (queue, feeder) = SenderThread::start(&rx.config(Overflow::Block)).unwrap();
        let stop = AtomicBool::new(false);
        let mut out = Outlet::new(2, &queue, feeder.counters(), &stop);
        run_playback(&playback, &mut out, &clock).unwrap();
        drop(queue);
        let stats = feeder.finish();
        assert_eq!(
            (stats.produced, stats.sent, stats.dropped),
            (rows as u64, rows as u64, 0)
        );
        got.join().unwrap()
    });
    // The last row's deadline is start + its playback time: the playback waited on the clock.
    let span = want[rows - 1].0 - want[0].0;
    assert_eq!(
        clock.now(),
        Duration::from_secs(100) + Duration::from_nanos((span * 1e9).round() as u64)
    );
    for (k, (s, (t, row))) in got.iter().zip(&want).enumerate() {
        assert_eq!(
            (s.sequence, s.device, s.channel_count),
            (k as u64 + 1, 2, 3)
        );
        assert_eq!(s.channels(), row, "row {}", k + 1);
        assert_eq!(
            s.time_ns,
            ((t - want[0].0) * 1e9).round() as u64,
            "row {}",
            k + 1
        );
    }
    assert!(rx.is_quiet(Duration::from_millis(100)));
}

#[test]
fn speed_scales_the_deadlines_and_the_times() {
    let demo = Demo::parse("t,x\n0,1\n0.5,2\n1,3\n", std::path::Path::new("d.csv")).unwrap();
    let playback = Playback::new(demo, 4.0, false).unwrap();
    let rx = Receiver::new();
    let clock = ManualClock::new();
    let got = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(3));
        let (queue, feeder) = SenderThread::start(&rx.config(Overflow::Block)).unwrap();
        let stop = AtomicBool::new(false);
        run_playback(
            &playback,
            &mut Outlet::new(1, &queue, feeder.counters(), &stop),
            &clock,
        )
        .unwrap();
        got.join().unwrap()
    });
    assert_eq!(clock.now(), Duration::from_millis(250));
    let times: Vec<u64> = got.iter().map(|s| s.time_ns).collect();
    assert_eq!(times, vec![0, 125_000_000, 250_000_000]);
}

#[test]
fn a_bad_recording_is_named_by_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "t,x\n0,1\n0.1,oops\n").unwrap();
    let e = Demo::read(&path).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:3:2:", path.display())), "{e}");
}
