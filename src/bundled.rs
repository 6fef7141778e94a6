//! The files shipped in `config/`, built into the binary, so that a command run outside the
//! repository still finds them: a path of `config/` that is not there relative to the working
//! directory (given, or read by default) falls back on the built-in copy, and a line on stderr
//! says so.

use std::io;
use std::path::{Component, Path};

/// The shipped files by their path in the repository.
const FILES: [(&str, &str); 4] = [
    ("config/rhythm.toml", include_str!("../config/rhythm.toml")),
    ("config/hoap2.toml", include_str!("../config/hoap2.toml")),
    ("config/sim.toml", include_str!("../config/sim.toml")),
    (
        "config/examples/figure8.csv",
        include_str!("../config/examples/figure8.csv"),
    ),
];

/// The built-in copy of `path`, if it names a shipped file (relative, as in the repository).
fn builtin(path: &Path) -> Option<&'static str> {
    let parts: Vec<&std::ffi::OsStr> = path
        .components()
        .filter(|c| *c != Component::CurDir)
        .map(|c| c.as_os_str())
        .collect();
    let parts = parts
        .iter()
        .map(|p| p.to_str())
        .collect::<Option<Vec<&str>>>()?;
    let key = parts.join("/");
    FILES
        .iter()
        .find(|(name, _)| *name == key)
        .map(|(_, text)| *text)
}

/// The text of `path`; when it does not exist and names a shipped file, the built-in copy, said
/// on stderr.
pub fn read(path: &Path) -> io::Result<String> {
    match std::fs::read_to_string(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => match builtin(path) {
            Some(text) => {
                let here = std::env::current_dir()
                    .map(|d| d.display().to_string())
                    .unwrap_or_else(|_| "the working directory".to_owned());
                eprintln!(
                    "rhythm: {} is not in {here}: using the copy built into the binary",
                    path.display()
                );
                Ok(text.to_owned())
            }
            None => Err(e),
        },
        other => other,
    }
}

/// Reads a demonstration CSV (a shipped example from the copy built in, outside the repository).
pub fn read_demo(path: &Path) -> anyhow::Result<rhythm_io::Demo> {
    use anyhow::Context as _;
    if path.exists() {
        return Ok(rhythm_io::Demo::read(path)?);
    }
    let text = read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    Ok(rhythm_io::Demo::parse(&text, path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_file_is_built_in_as_it_is_in_the_repository() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for (name, text) in FILES {
            assert_eq!(
                std::fs::read_to_string(root.join(name)).unwrap(),
                text,
                "{name}"
            );
            assert_eq!(builtin(Path::new(name)), Some(text));
            assert_eq!(builtin(&Path::new(".").join(name)), Some(text));
        }
        assert_eq!(builtin(Path::new("config/other.toml")), None);
        assert_eq!(builtin(Path::new("/config/hoap2.toml")), None);
    }
}
