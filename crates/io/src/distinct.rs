//! The files of one command must all be different files: an output is never one of the inputs
//! nor another output. Files are compared by identity (device and inode where the file exists,
//! on Unix; the canonical path otherwise), not by how their paths are spelled.
//!
//! Devices and FIFOs (`/dev/null`, `/dev/stdout`) are not compared: nothing stored in them can
//! be overwritten, and two outputs may well both go to `/dev/null`.

use std::fmt;
use std::fs;
use std::io;
use std::path::{Component, Path, PathBuf};

/// What a file is, for comparison.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    /// An existing file: its device and inode.
    #[cfg(unix)]
    Inode(u64, u64),
    /// A file by its canonical path (the parent directory resolved, then the file's name).
    Path(PathBuf),
}

/// The identity of `path`; `None` for a device or a FIFO.
fn identity(path: &Path) -> io::Result<Option<Identity>> {
    match fs::metadata(path) {
        Ok(m) if !m.is_file() && !m.is_dir() => Ok(None),
        #[cfg(unix)]
        Ok(m) => {
            use std::os::unix::fs::MetadataExt;
            Ok(Some(Identity::Inode(m.dev(), m.ino())))
        }
        #[cfg(not(unix))]
        Ok(_) => Ok(Some(Identity::Path(fs::canonicalize(path)?))),
        Err(_) => Ok(Some(Identity::Path(canonical_new(path)?))),
    }
}

/// The canonical path a file that does not exist yet would have: the path made absolute and
/// normalised lexically, then its nearest existing ancestor resolved.
fn canonical_new(path: &Path) -> io::Result<PathBuf> {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()?.join(path)
    };
    let mut lexical = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::ParentDir => {
                lexical.pop();
            }
            Component::CurDir => {}
            other => lexical.push(other),
        }
    }
    let mut rest = Vec::new();
    let mut base = lexical.as_path();
    loop {
        if let Ok(resolved) = fs::canonicalize(base) {
            return Ok(rest.iter().rev().fold(resolved, |p, name| p.join(name)));
        }
        match (base.parent(), base.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                base = parent;
            }
            _ => return Ok(lexical),
        }
    }
}

/// Two files of one command that are the same file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SameFile {
    /// The output, as its role and path (`--trace c.csv`).
    pub output: (String, PathBuf),
    /// The input or earlier output it is the same file as.
    pub other: (String, PathBuf),
    /// Whether `other` is an input.
    pub other_is_input: bool,
}

impl fmt::Display for SameFile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (role, path) = &self.output;
        let (other_role, other_path) = &self.other;
        write!(
            f,
            "{role} {} is the same file as {other_role} {}: {}",
            path.display(),
            other_path.display(),
            if self.other_is_input {
                "refusing to overwrite an input"
            } else {
                "two outputs cannot share a file"
            }
        )
    }
}

/// Why the files of a command could not be checked or are not distinct.
#[derive(Debug, thiserror::Error)]
pub enum DistinctError {
    /// Two of them are one file.
    #[error(transparent)]
    Same(#[from] SameFile),
    /// A path could not be resolved (no working directory).
    #[error("{}: {source}", path.display())]
    Resolve {
        /// The path.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
}

/// Checks that every output is a different file from every input and every other output.
/// Each file is given as its role in messages (`the demonstration`, `--trace`) and its path.
pub fn distinct(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<(), DistinctError> {
    let mut seen: Vec<(Identity, &str, &Path, bool)> = Vec::new();
    let resolve = |path: &Path| {
        identity(path).map_err(|source| DistinctError::Resolve {
            path: path.to_path_buf(),
            source,
        })
    };
    for &(role, path) in inputs {
        if let Some(id) = resolve(path)? {
            seen.push((id, role, path, true));
        }
    }
    for &(role, path) in outputs {
        let Some(id) = resolve(path)? else { continue };
        if let Some((_, other_role, other_path, is_input)) = seen.iter().find(|s| s.0 == id) {
            return Err(SameFile {
                output: (role.to_string(), path.to_path_buf()),
                other: (other_role.to_string(), other_path.to_path_buf()),
                other_is_input: *is_input,
            }
            .into());
        }
        seen.push((id, role, path, false));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_file_by_any_spelling_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("c.csv");
        fs::write(&input, "t,x\n0,1\n1,2\n").unwrap();
        fs::create_dir(dir.path().join("sub")).unwrap();
        let spellings = [
            input.clone(),
            dir.path().join("sub/../c.csv"),
            dir.path().join("./c.csv"),
        ];
        for s in &spellings {
            let e = distinct(&[("the demonstration", &input)], &[("--trace", s)]).unwrap_err();
            assert!(
                e.to_string().contains("refusing to overwrite an input"),
                "{e}"
            );
        }
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(&input, &link).unwrap();
            assert!(distinct(&[("in", &input)], &[("out", &link)]).is_err());
            let hard = dir.path().join("hard.csv");
            fs::hard_link(&input, &hard).unwrap();
            assert!(distinct(&[("in", &input)], &[("out", &hard)]).is_err());
        }
    }

    #[test]
    fn two_outputs_that_do_not_exist_yet_are_compared_by_canonical_path() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("p.json");
        let b = dir.path().join("new/../p.json");
        let e = distinct(&[], &[("--primitive", &a), ("--trace", &b)]).unwrap_err();
        assert!(e.to_string().contains("two outputs cannot share"), "{e}");
        let c = dir.path().join("t.csv");
        distinct(&[], &[("--primitive", &a), ("--trace", &c)]).unwrap();
    }

    #[test]
    fn devices_may_be_shared() {
        let null = Path::new("/dev/null");
        if null.exists() {
            distinct(&[("in", null)], &[("a", null), ("b", null)]).unwrap();
        }
    }
}
