//! The Python example feeder, docs/examples/send_input.py, against the Rust decoder.

use std::process::Command;

use rhythm_wire::{InputSample, Message};

const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../docs/examples/send_input.py"
);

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
