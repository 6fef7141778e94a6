//! Shared helpers: running the built `rhythm` binary and inspecting what it left behind.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `rhythm` with `args` in `dir`.
pub fn rhythm(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the rhythm binary runs")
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

/// The repository root (for shipped configuration and examples).
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}
