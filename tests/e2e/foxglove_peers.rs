//! The demo's recording and live view read by independent Foxglove-side readers in Python: the
//! official `mcap` reader (`foxglove/check_mcap.py`) and a WebSocket client written from the
//! Foxglove WebSocket protocol's specification (`foxglove/live_client.py`). Both need
//! `RHYTHM_PYTHON`, a python with `.ci/requirements.txt` installed; `.ci/run` provides it.

use std::io::BufRead as _;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::repo;

fn python() -> PathBuf {
    match std::env::var_os("RHYTHM_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => panic!(
            "RHYTHM_PYTHON is not set: point it at a python with .ci/requirements.txt installed \
             (python3 -m venv /tmp/venv && /tmp/venv/bin/pip install -r .ci/requirements.txt; \
             RHYTHM_PYTHON=/tmp/venv/bin/python), or run .ci/run"
        ),
    }
}

fn script(name: &str) -> PathBuf {
    repo().join("tests/e2e/foxglove").join(name)
}

/// A child process, killed and reaped when dropped.
struct Child(std::process::Child);

impl Drop for Child {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
#[ignore = "needs RHYTHM_PYTHON; .ci/run provides it"]
fn the_python_mcap_reader_finds_names_joint_states_transforms_and_the_urdf() {
    let python = python();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let demo = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(["demo", "--out"])
        .arg(&out)
        .args(["--phase", "3"])
        .current_dir(repo())
        .output()
        .unwrap();
    let recording = out.join("demo.mcap");
    assert!(
        recording.exists(),
        "the demo wrote no recording: {}",
        String::from_utf8_lossy(&demo.stderr)
    );
    let check = Command::new(&python)
        .arg(script("check_mcap.py"))
        .arg(&recording)
        .args(["x", "y"])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
    println!("{}", String::from_utf8_lossy(&check.stdout));
}

#[test]
#[ignore = "needs RHYTHM_PYTHON; .ci/run provides it"]
fn a_client_written_from_the_protocol_spec_receives_the_live_demo() {
    let python = python();
    let dir = tempfile::tempdir().unwrap();
    let mut demo = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(["demo", "--foxglove", "127.0.0.1:0", "--out"])
        .arg(dir.path().join("demo"))
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = demo.stderr.take().unwrap();
    let demo = Child(demo);
    let (tx, rx) = crossbeam_channel::unbounded();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr).lines() {
            let Ok(line) = line else { return };
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(30);
    let url = loop {
        let line = rx
            .recv_deadline(deadline)
            .expect("the demo printed no Foxglove address within 30 s");
        if let Some(at) = line.find("ws://") {
            break line[at..].trim().to_owned();
        }
    };
    let client = Command::new(&python)
        .arg(script("live_client.py"))
        .arg(&url)
        .arg("60")
        .output()
        .unwrap();
    drop(demo);
    assert!(
        client.status.success(),
        "{}{}",
        String::from_utf8_lossy(&client.stdout),
        String::from_utf8_lossy(&client.stderr)
    );
    println!("{}", String::from_utf8_lossy(&client.stdout));
}
