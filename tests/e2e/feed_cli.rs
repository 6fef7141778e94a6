//! `rhythm feed`: the binary's sources end to end into a test socket on loopback.

use crate::support::{command, deaf_port, learn, ok, rhythm};
use rhythm_wire::{InputSample, MAX_DATAGRAM, Message};
use std::io::Write;
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::Duration;

fn receiver() -> UdpSocket {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    socket
}

fn take(socket: &UdpSocket, n: usize) -> Vec<InputSample> {
    let mut buf = [0u8; MAX_DATAGRAM];
    (0..n)
        .map(|i| {
            let len = loop {
                match socket.recv(&mut buf) {
                    Ok(len) => break len,
                    // A signal to the test process (a child exiting) is not the end of the wait.
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => panic!("datagram {} of {n}: {e}", i + 1),
                }
            };
            InputSample::decode(&buf[..len]).unwrap()
        })
        .collect()
}

/// Runs `rhythm feed ARGS` with `input` on its standard input.
fn feed_with_stdin(args: &[&str], input: &str) -> Output {
    let mut child = command(Path::new("."), &["feed"])
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the rhythm binary runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// Runs `rhythm feed synth circle` at 200 Hz for `seconds` to `to`.
fn synth_circle_at_200_hz(seconds: f64, to: &str) -> Output {
    rhythm(
        Path::new("."),
        &[
            "feed",
            "synth",
            "circle",
            "--rate",
            "200",
            "--seconds",
            &seconds.to_string(),
            "--to",
            to,
        ],
    )
}

#[test]
fn feed_stdin_sends_each_line_as_a_datagram() {
    let socket = receiver();
    let to = socket.local_addr().unwrap().to_string();
    let mut input = String::new();
    for k in 0..50 {
        input.push_str(&format!(
            "{} {}, {}\n",
            k as f64 * 0.01,
            k,
            -(k as f64) * 1.5
        ));
        if k == 20 {
            input.push_str("0.205 not-a-number 1\n");
        }
    }
    let out = feed_with_stdin(
        &["stdin", "--timestamps", "--to", &to, "--device-id", "3"],
        &input,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let got = take(&socket, 50);
    for (k, s) in got.iter().enumerate() {
        assert_eq!((s.device, s.sequence), (3, k as u64 + 1));
        assert_eq!(s.time_ns, k as u64 * 10_000_000);
        assert_eq!(s.channels(), &[k as f64, -(k as f64) * 1.5]);
    }
    assert!(
        stderr.contains("stdin:22: field 2: `not-a-number` is not a number"),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("sent 50 datagrams to {to}")),
        "{stderr}"
    );
    assert!(
        stderr.contains("1 malformed lines skipped (first at line 22"),
        "{stderr}"
    );
}

#[test]
fn feed_synth_csv_writes_a_demonstration_that_rhythm_learn_reads() {
    let dir = tempfile::tempdir().unwrap();
    let out = rhythm(
        dir.path(),
        &[
            "feed",
            "synth",
            "figure8",
            "--seconds",
            "12",
            "--seed",
            "3",
            "--csv",
            "f8.csv",
        ],
    );
    assert!(ok(&out).contains("wrote 1200 rows of figure8"));
    let text = std::fs::read_to_string(dir.path().join("f8.csv")).unwrap();
    assert!(text.starts_with("t,x,y\n0,"), "{}", &text[..40]);
    ok(&learn(
        dir.path(),
        &["f8.csv", "--primitive", "p.json", "--trace", "trace.csv"],
    ));
    assert!(dir.path().join("p.json").exists());
}

#[test]
fn feed_synth_sends_at_its_rate_for_its_duration() {
    let socket = receiver();
    let to = socket.local_addr().unwrap().to_string();
    let out = synth_circle_at_200_hz(0.5, &to);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // A sampling tick the source reached more than a period late is skipped and counted (the
    // machine may be busy): every tick of the 0.5 s is either sent or counted as skipped.
    let count = |what: &str| -> u64 {
        stderr
            .split(';')
            .find_map(|part| {
                part.trim()
                    .strip_suffix(what)?
                    .rsplit(' ')
                    .next()?
                    .parse()
                    .ok()
            })
            .unwrap_or(0)
    };
    let sent = stderr
        .split("sent ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next()?.parse::<u64>().ok())
        .unwrap_or_else(|| panic!("no count in {stderr}"));
    assert_eq!(sent + count(" late ticks skipped"), 100, "{stderr}");
    let got = take(&socket, sent as usize);
    assert!(got.iter().map(|s| s.sequence).eq(1..=sent), "{stderr}");
    // At 200 Hz on the tick grid, within the 0.5 s.
    assert!(
        got.windows(2).all(|w| w[1].time_ns > w[0].time_ns)
            && got
                .iter()
                .all(|s| s.time_ns % 5_000_000 == 0 && s.time_ns <= 495_000_000),
        "{stderr}"
    );
    assert!(
        got.iter()
            .all(|s| s.channel_count == 2 && s.valid_mask == 0b11)
    );
}

#[test]
fn feed_csv_names_the_bad_cell_and_sends_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.csv"), "t,x\n0,1\n0.01,2\n0.02,zz\n").unwrap();
    let socket = receiver();
    let to = socket.local_addr().unwrap().to_string();
    let out = rhythm(dir.path(), &["feed", "csv", "bad.csv", "--to", &to]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.csv:4:2: `zz` is not a number"),
        "{stderr}"
    );
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    assert!(socket.recv(&mut [0u8; 64]).is_err(), "nothing was sent");
}

#[test]
fn feed_list_says_clearly_when_there_are_no_input_devices() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-input");
    let out = rhythm(
        dir.path(),
        &["feed", "list", "--input-dir", missing.to_str().unwrap()],
    );
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("no such directory: this machine has no input devices"),
        "{stdout}"
    );
    let out = rhythm(dir.path(), &["feed", "list", "--input-dir", "."]);
    assert!(String::from_utf8_lossy(&out.stdout).contains(": no event devices"));
}

#[test]
fn feed_mouse_with_a_missing_device_names_it_and_the_way_to_look() {
    let dir = tempfile::tempdir().unwrap();
    let out = rhythm(
        dir.path(),
        &["feed", "mouse", "--device", "/nonexistent/event3"],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(
            "/nonexistent/event3: no such device; `rhythm feed list` shows the input devices"
        ),
        "{stderr}"
    );
    let out = rhythm(
        dir.path(),
        &[
            "feed",
            "wiimote",
            "--input-dir",
            dir.path().to_str().unwrap(),
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("there are no event devices"));
}

#[test]
fn feed_with_nothing_listening_says_the_destination_refused() {
    let (_holder, to) = deaf_port();
    let out = synth_circle_at_200_hz(0.2, &to);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("{to} refused datagrams")) && stderr.contains("ICMP"),
        "{stderr}"
    );
}

#[test]
fn ctl_takes_its_options_after_the_subcommand_and_refuses_modulations_out_of_range() {
    let (_daemon, to) = deaf_port();
    let out = rhythm(
        Path::new("."),
        &[
            "ctl",
            "status",
            "--to",
            &to,
            "--set",
            "daemon.control.timeout_ms=200",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Parsed and sent: the failure is the missing daemon, not the command line (clap's code 2).
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("unexpected argument"), "{stderr}");
    let out = rhythm(
        Path::new("."),
        &["ctl", "set", "r=100", "g=5", "omega=200", "--to", &to],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    for want in [
        "r = 100 is outside 0 to 3",
        "g = 5 is outside -1 to 1",
        "omega = 200 is outside 0 to 37.6991 rad/s",
        "nothing sent",
    ] {
        assert!(stderr.contains(want), "{want}: {stderr}");
    }
}
