//! The Python examples, docs/examples/send_input.py and docs/examples/control.py, against the
//! Rust encoder and decoder.

use std::io::Write as _;
use std::process::{Command, Stdio};

use rhythm_wire::{Control, InputSample, MAX_DATAGRAM, Message};

use crate::fixtures;

const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../docs/examples/send_input.py"
);

const CONTROL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../docs/examples/control.py"
);

/// Runs python3 on `args` with `input`; `None` (the test is skipped) without python3.
fn python(args: &[&str], input: &[u8]) -> Option<Vec<u8>> {
    let mut child = match Command::new("python3")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(child) => child,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            println!("SKIPPED: python3 is not installed");
            return None;
        }
        Err(e) => panic!("cannot run python3: {e}"),
    };
    child.stdin.take().unwrap().write_all(input).unwrap();
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    Some(output.stdout)
}

#[test]
fn python_signs_control_exactly_as_the_rust_encoder() {
    let control = fixtures::control_modulate();
    let counter = control.counter.to_string();
    let args = [
        CONTROL,
        "--stdout",
        "modulate",
        "--omega",
        "6.283185307179586",
        "--g",
        "0.25",
        "--counter",
        &counter,
        "--key",
        fixtures::KEY_HEX,
    ];
    let Some(bytes) = python(&args, b"") else {
        return;
    };
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = control.encode(&mut buf, Some(&fixtures::key())).unwrap();
    assert_eq!(bytes, &buf[..n]);
    assert_eq!(
        Control::decode(&bytes, Some(&fixtures::key())).unwrap(),
        control
    );
    // Unsigned, every command the script knows decodes.
    for words in [
        &["status"][..],
        &["reset-fault"],
        &["shutdown"],
        &["recognize"],
        &["mode", "hold"],
        &["save", "circle"],
        &["load", "circle"],
        &["push", "3", "0.5", "200"],
    ] {
        let mut args = vec![CONTROL, "--stdout", "--counter", "7"];
        args.extend_from_slice(words);
        let bytes = python(&args, b"").unwrap();
        let c = Control::decode(&bytes, None).unwrap_or_else(|e| panic!("{words:?}: {e}"));
        assert_eq!(c.counter, 7, "{words:?}");
    }
}

#[test]
fn python_reads_the_rust_reply() {
    let reply = fixtures::reply();
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = reply.encode(&mut buf).unwrap();
    let Some(out) = python(&[CONTROL, "--read-reply"], &buf[..n]) else {
        return;
    };
    let expected = format!("Ok {} {}\n", reply.counter, reply.text.as_str());
    assert_eq!(String::from_utf8(out).unwrap(), expected);
}

#[test]
fn python_datagrams_decode() {
    let output = match Command::new("python3")
        .args([SCRIPT, "--stdout", "5"])
        .output()
    {
        Ok(output) => output,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            println!("SKIPPED python_datagrams_decode: python3 is not installed");
            return;
        }
        Err(e) => panic!("cannot run python3: {e}"),
    };
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let bytes = output.stdout;
    assert_eq!(bytes.len(), 5 * InputSample::LEN);
    for (i, datagram) in bytes.chunks_exact(InputSample::LEN).enumerate() {
        let sample = InputSample::decode(datagram).unwrap_or_else(|e| panic!("datagram {i}: {e}"));
        let seq = i as u64 + 1;
        assert_eq!((sample.device, sample.sequence), (1, seq));
        assert_eq!(sample.time_ns, i as u64 * 10_000_000, "100 Hz");
        let [x, y] = sample.channels() else {
            panic!("expected two channels, got {:?}", sample.channels());
        };
        let phase = std::f64::consts::TAU * i as f64 / 100.0;
        assert!((x - 0.5 * phase.cos()).abs() < 1e-12 && (y - 0.5 * phase.sin()).abs() < 1e-12);
        assert_eq!((sample.value(0), sample.value(1)), (Some(*x), Some(*y)));
    }
}
