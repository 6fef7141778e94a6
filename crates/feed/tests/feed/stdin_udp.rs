//! The stdin source end to end: lines through an OS pipe, datagrams on a loopback socket.

use crate::support::Receiver;
use rhythm_feed::clock::{Clock, ManualClock, MonotonicClock};
use rhythm_feed::parse::line::LineFormat;
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::SenderThread;
use rhythm_feed::source::stdin::{LinesOptions, REPORT_BURST, feed_lines};
use std::io::{BufReader, Write};
use std::sync::atomic::AtomicBool;

/// Feeds `text` through a pipe; returns the stats and what was reported.
fn feed(
    text: impl Into<Vec<u8>>,
    format: LineFormat,
    rx: &Receiver,
) -> (rhythm_feed::send::stats::Stats, String) {
    feed_on(text, format, rx, &MonotonicClock::new())
}

/// [`feed`] with the source on `clock`.
fn feed_on(
    text: impl Into<Vec<u8>>,
    format: LineFormat,
    rx: &Receiver,
    clock: &impl Clock,
) -> (rhythm_feed::send::stats::Stats, String) {
    let text = text.into();
    let (reader, mut writer) = std::io::pipe().unwrap();
    let writer_thread = std::thread::spawn(move || writer.write_all(&text).unwrap());
    let (queue, feeder) = SenderThread::start(&rx.config(Overflow::Block)).unwrap();
    let stop = AtomicBool::new(false);
    let mut diag = Vec::new();
    {
        let mut out = Outlet::new(4, &queue, feeder.counters(), &stop);
        let options = LinesOptions {
            input: "stdin".into(),
            format,
        };
        feed_lines(BufReader::new(reader), &options, &mut out, clock, &mut diag).unwrap();
    }
    writer_thread.join().unwrap();
    drop(queue);
    (feeder.finish(), String::from_utf8(diag).unwrap())
}

#[test]
fn every_line_is_one_datagram_in_order_with_equal_values() {
    let rx = Receiver::new();
    let n = 300;
    let mut text = String::new();
    let mut want = Vec::new();
    for k in 0..n {
        let (a, b, c) = (
            k as f64 * 0.25 - 7.0,
            (k as f64).sin() * 1e3,
            -(k as f64) / 3.0,
        );
        // Every separator the format allows, and the shortest text that round-trips each value.
        let line = match k % 4 {
            0 => format!("{a} {b} {c}\n"),
            1 => format!("{a}\t{b}\t{c}\r\n"),
            2 => format!("{a},{b},{c}\n"),
            _ => format!("  {a} ,  {b},{c}  \n"),
        };
        text.push_str(&line);
        want.push([a, b, c]);
    }
    let receiving = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(n));
        let (stats, diag) = feed(text, LineFormat::default(), &rx);
        assert_eq!(diag, "");
        assert_eq!(
            (stats.produced, stats.sent, stats.dropped, stats.malformed),
            (n as u64, n as u64, 0, 0)
        );
        got.join().unwrap()
    });
    let mut last_time = 0;
    for (k, (s, w)) in receiving.iter().zip(&want).enumerate() {
        assert_eq!(s.sequence, k as u64 + 1);
        assert_eq!((s.device, s.channel_count, s.valid_mask), (4, 3, 0b111));
        assert_eq!(s.channels(), w, "line {}", k + 1);
        assert!(
            s.time_ns >= last_time,
            "times from the feed's clock never go back"
        );
        last_time = s.time_ns;
    }
    assert!(rx.is_quiet(std::time::Duration::from_millis(100)));
}

#[test]
fn malformed_lines_are_reported_by_number_and_skipped() {
    let rx = Receiver::new();
    let text = "\
# a comment, not a sample
0.00 1 2
0.01 abc 2
0.02 3 4

0.03 5 6 7
0.04 nan 8
0.05 inf 9
0.005 10 11
x
0.06 12 13
";
    let format = LineFormat {
        timestamps: true,
        channels: None,
    };
    let got = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(4));
        let (stats, diag) = feed(text, format, &rx);
        assert_eq!(
            diag,
            "\
stdin:3: field 2: `abc` is not a number
stdin:6: 3 values, but the stream has 2 channels (set by line 2)
stdin:8: field 2: `inf` is not finite
stdin:9: field 1: timestamp 0.005 s is before the previous one, 0.04 s
stdin:10: field 1: timestamp `x` is not a number of seconds in [0, 1e10]
"
        );
        assert_eq!(
            (stats.malformed, stats.first_malformed, stats.last_malformed),
            (5, 3, 10)
        );
        assert_eq!((stats.produced, stats.sent), (4, 4));
        got.join().unwrap()
    });
    let rows: Vec<(u64, u64, Vec<Option<f64>>)> = got
        .iter()
        .map(|s| (s.sequence, s.time_ns, (0..2).map(|i| s.value(i)).collect()))
        .collect();
    let ms = 1_000_000;
    assert_eq!(
        rows,
        vec![
            (1, 0, vec![Some(1.0), Some(2.0)]),
            (2, 20 * ms, vec![Some(3.0), Some(4.0)]),
            (3, 40 * ms, vec![None, Some(8.0)]),
            (4, 60 * ms, vec![Some(12.0), Some(13.0)]),
        ]
    );
    // The missing channel travels as 0.0 with its bit cleared.
    assert_eq!((got[2].valid_mask, got[2].channels[0]), (0b10, 0.0));
}

#[test]
fn a_flood_of_bad_lines_is_reported_at_a_limited_rate_and_counted() {
    let rx = Receiver::new();
    let mut text = String::new();
    for k in 0..10_000 {
        text.push_str(if k % 1000 == 0 { "1 2\n" } else { "garbage\n" });
    }
    let got = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(10));
        // The source's clock stands still: the whole flood is inside one report interval.
        let (stats, diag) = feed_on(text, LineFormat::default(), &rx, &ManualClock::new());
        assert_eq!(stats.malformed, 9990);
        let lines: Vec<&str> = diag.lines().collect();
        // The burst, then one summary of the rest.
        assert_eq!(lines.len(), REPORT_BURST as usize + 1, "{diag}");
        assert_eq!(lines[0], "stdin:2: field 1: `garbage` is not a number");
        assert_eq!(
            *lines.last().unwrap(),
            format!(
                "stdin: {} more malformed lines not shown",
                9990 - REPORT_BURST as u64
            )
        );
        got.join().unwrap()
    });
    assert_eq!(
        got.iter().map(|s| s.sequence).collect::<Vec<_>>(),
        (1..=10).collect::<Vec<u64>>()
    );
}

#[test]
fn an_overlong_or_binary_line_is_malformed_and_the_stream_goes_on() {
    let rx = Receiver::new();
    let mut text = b"1\n".to_vec();
    text.extend(std::iter::repeat_n(b'9', 100_000));
    text.extend_from_slice(b"\n2\n\xff\xfe 4\n3\n");
    let got = std::thread::scope(|s| {
        let got = s.spawn(|| rx.take(3));
        let (stats, diag) = feed(text, LineFormat::default(), &rx);
        assert_eq!(
            diag,
            "stdin:2: line longer than 4096 bytes\nstdin:4: not UTF-8 text\n"
        );
        assert_eq!(stats.malformed, 2);
        got.join().unwrap()
    });
    assert_eq!(
        got.iter().map(|s| s.channels[0]).collect::<Vec<_>>(),
        vec![1.0, 2.0, 3.0]
    );
}
