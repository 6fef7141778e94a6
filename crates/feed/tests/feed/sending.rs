//! The sender: rate limit and bounded queue on a virtual clock, into a real loopback socket.

use crate::support::Receiver;
use rhythm_feed::clock::{Clock, ManualClock};
use rhythm_feed::send::limit::RateLimiter;
use rhythm_feed::send::queue::{self, Overflow};
use rhythm_feed::send::record::CsvRecorder;
use rhythm_feed::send::sender::{SenderThread, run_sender};
use rhythm_feed::send::sink::UdpSink;
use rhythm_feed::send::stats::Counters;
use rhythm_wire::InputSample;
use std::sync::Arc;
use std::time::Duration;

fn sample(seq: u64) -> InputSample {
    InputSample::new(1, seq, seq * 1000, &[seq as f64, -(seq as f64)]).unwrap()
}

#[test]
fn the_sender_keeps_the_rate_on_the_injected_clock() {
    let rx = Receiver::new();
    let counters = Arc::new(Counters::new());
    let (producer, consumer) = queue::bounded(100, Overflow::Block, counters.clone());
    for seq in 1..=50 {
        producer.push(sample(seq)).unwrap();
    }
    drop(producer);
    // 10 datagrams/s, bursts of 5: the first 5 at once, then one every 100 ms.
    let mut limiter = RateLimiter::new(10.0, 5).unwrap();
    let clock = ManualClock::new();
    let mut sink = UdpSink::new(rx.addr()).unwrap();
    run_sender(&consumer, &mut limiter, &clock, &mut sink, &counters);
    assert_eq!(clock.now(), Duration::from_millis(100 * 45));
    let got = rx.take(50);
    assert!(got.iter().map(|s| s.sequence).eq(1..=50));
    assert_eq!(got[49], sample(50));
    let stats = counters.snapshot();
    assert_eq!((stats.sent, stats.send_errors, stats.dropped), (50, 0, 0));
}

#[test]
fn a_flood_into_a_full_queue_drops_the_oldest_and_memory_stays_bounded() {
    let rx = Receiver::new();
    let counters = Arc::new(Counters::new());
    let (producer, consumer) = queue::bounded(64, Overflow::DropOldest, counters.clone());
    for seq in 1..=100_000 {
        producer.push(sample(seq)).unwrap();
        assert!(consumer.len() <= 64);
    }
    drop(producer);
    let stats = counters.snapshot();
    assert_eq!((stats.produced, stats.dropped), (100_000, 100_000 - 64));
    let mut limiter = RateLimiter::new(1000.0, 1).unwrap();
    let clock = ManualClock::new();
    run_sender(
        &consumer,
        &mut limiter,
        &clock,
        &mut UdpSink::new(rx.addr()).unwrap(),
        &counters,
    );
    // The newest 64 went, and the gap in the sequence tells the receiver what was lost.
    let got = rx.take(64);
    assert!(got.iter().map(|s| s.sequence).eq(100_000 - 63..=100_000));
    assert_eq!(clock.now(), Duration::from_millis(63));
    assert!(rx.is_quiet(Duration::from_millis(100)));
}

#[test]
fn a_send_error_is_counted_and_the_stream_goes_on() {
    // A sample that breaks the protocol (made by hand, bypassing the constructors) cannot be
    // encoded: the sender counts it and sends the rest.
    let rx = Receiver::new();
    let counters = Arc::new(Counters::new());
    let (producer, consumer) = queue::bounded(8, Overflow::Block, counters.clone());
    let mut broken = sample(2);
    broken.channels[0] = f64::NAN;
    for s in [sample(1), broken, sample(3)] {
        producer.push(s).unwrap();
    }
    drop(producer);
    let mut limiter = RateLimiter::new(1000.0, 8).unwrap();
    run_sender(
        &consumer,
        &mut limiter,
        &ManualClock::new(),
        &mut UdpSink::new(rx.addr()).unwrap(),
        &counters,
    );
    let got = rx.take(2);
    assert_eq!((got[0].sequence, got[1].sequence), (1, 3));
    let stats = counters.snapshot();
    assert_eq!((stats.sent, stats.send_errors), (2, 1));
    assert!(
        stats
            .last_send_error
            .unwrap()
            .starts_with("sample 2 cannot be encoded")
    );
}

#[test]
fn what_is_sent_is_recorded_as_a_demonstration() {
    let rx = Receiver::new();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let recorder = CsvRecorder::create(&path, &["x", "y"]).unwrap();
    let (producer, feeder) =
        SenderThread::start_recording(&rx.config(Overflow::Block), Some(recorder)).unwrap();
    for seq in 1..=20 {
        producer.push(sample(seq)).unwrap();
    }
    drop(producer);
    let (stats, recorder) = feeder.finish_recording();
    assert_eq!(stats.sent, 20);
    let sent = rx.take(20);
    assert_eq!(recorder.unwrap().commit().unwrap().rows, 20);
    let demo = rhythm_io::Demo::read(&path).unwrap();
    for (k, s) in sent.iter().enumerate() {
        let t = (s.time_ns - sent[0].time_ns) as f64 / 1e9;
        assert!((demo.t[k] - t).abs() < 1e-12);
        assert_eq!(demo.rows[k], s.channels());
    }
}

#[test]
fn sends_to_a_port_where_nothing_listens_are_counted_as_refused() {
    let (_holder, dead) = rhythm_testkit::net::deaf_port();
    let counters = Arc::new(Counters::new());
    let (producer, consumer) = queue::bounded(16, Overflow::Block, counters.clone());
    for seq in 1..=10 {
        producer.push(sample(seq)).unwrap();
    }
    drop(producer);
    let mut limiter = RateLimiter::new(1000.0, 16).unwrap();
    let mut sink = UdpSink::new(dead).unwrap();
    run_sender(
        &consumer,
        &mut limiter,
        &ManualClock::new(),
        &mut sink,
        &counters,
    );
    let stats = counters.snapshot();
    // Every sample was either sent (and then refused) or not sent because the send reported an
    // earlier refusal; the last refusal may arrive after the last send.
    assert!(stats.refused >= 1, "{stats:?}");
    assert!(
        (10..=11).contains(&(stats.sent + stats.refused)),
        "{stats:?}"
    );
    assert_eq!(stats.send_errors, 0, "{stats:?}");
}
