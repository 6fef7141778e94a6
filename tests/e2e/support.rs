//! Shared helpers: running the built `rhythm` binary and inspecting what it left behind.

use std::net::UdpSocket;
use std::path::Path;
use std::process::{Command, Output};

/// The built `rhythm` binary with `args`, to run in `dir`.
pub fn command(dir: &Path, args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_rhythm"));
    command.args(args).current_dir(dir);
    command
}

/// Runs `rhythm` with `args` in `dir`.
pub fn rhythm(dir: &Path, args: &[&str]) -> Output {
    command(dir, args).output().expect("the rhythm binary runs")
}

/// Runs `rhythm learn` with `args` in `dir`.
pub fn learn(dir: &Path, args: &[&str]) -> Output {
    let mut all = vec!["learn"];
    all.extend_from_slice(args);
    rhythm(dir, &all)
}

/// Learns the bundled `config/examples/figure8.csv` in `dir` into `p.json`, its trace into
/// `trace`.
pub fn learn_bundled_example(dir: &Path, trace: &str) {
    let demo = repo().join("config/examples/figure8.csv");
    ok(&learn(
        dir,
        &[
            demo.to_str().unwrap(),
            "--primitive",
            "p.json",
            "--trace",
            trace,
        ],
    ));
}

/// The standard output of a run that must succeed (its standard error is the panic message if
/// it did not).
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).expect("UTF-8 on standard output")
}

/// The file names in `dir`, sorted.
pub fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The value of `key=VALUE` in a log line.
pub fn field(line: &str, key: &str) -> String {
    let at = line
        .find(&format!(" {key}="))
        .unwrap_or_else(|| panic!("no `{key}=` in {line}"));
    let value = &line[at + key.len() + 2..];
    value.split_whitespace().next().unwrap().to_owned()
}

/// The repository root (for shipped configuration and examples).
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A loopback address where nothing takes a datagram from anyone else: a socket holds the port
/// (so no other test can bind it) but is connected elsewhere, so the kernel answers every
/// datagram from another sender with an ICMP "port unreachable". Keep the socket while the
/// address is used.
pub fn deaf_port() -> (UdpSocket, String) {
    let (holder, addr) = rhythm_testkit::net::deaf_port();
    (holder, addr.to_string())
}
