//! Primitive files: load with validation and errors naming the file, save atomically; a
//! primitive is saved only if loading it back would accept it.

use crate::atomic::AtomicFile;
use rhythm_learner::{Primitive, PrimitiveError};
use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A primitive file that could not be read or used.
#[derive(Debug, thiserror::Error)]
pub struct PrimitiveFileError {
    /// The file.
    pub path: PathBuf,
    /// What was wrong.
    pub kind: PrimitiveFileErrorKind,
}

/// What was wrong with a primitive file.
#[derive(Debug, thiserror::Error)]
pub enum PrimitiveFileErrorKind {
    /// It could not be read.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// It could not be written (the error names the path).
    #[error("{0}")]
    Write(std::io::Error),
    /// What was to be saved is not a primitive the loader accepts; nothing was written.
    #[error("not saved: the primitive would not load back ({0})")]
    Unsaved(PrimitiveError),
    /// It is not a primitive this build can use.
    #[error(transparent)]
    Primitive(#[from] PrimitiveError),
}

impl fmt::Display for PrimitiveFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            PrimitiveFileErrorKind::Primitive(PrimitiveError::Parse {
                line,
                column,
                message,
            }) => {
                write!(f, "{}:{line}:{column}: {message}", self.path.display())
            }
            PrimitiveFileErrorKind::Write(e) => write!(f, "{e}"),
            other => write!(f, "{}: {other}", self.path.display()),
        }
    }
}

/// Reads, parses and validates a primitive.
pub fn load(path: impl AsRef<Path>) -> Result<Primitive, PrimitiveFileError> {
    let path = path.as_ref();
    let wrap = |kind: PrimitiveFileErrorKind| PrimitiveFileError {
        path: path.to_path_buf(),
        kind,
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| wrap(std::io::Error::new(e.kind(), format!("cannot read: {e}")).into()))?;
    Primitive::from_json(&text).map_err(|e| wrap(e.into()))
}

/// The JSON of `p` if [`load`] would accept it (the same parsing and validation), else why not.
fn checked_json(path: &Path, p: &Primitive) -> Result<String, PrimitiveFileError> {
    let json = p.to_json();
    // The loader's checks: its validation by name first (the clearest message), then the parse
    // of exactly the text that would be written.
    p.validate()
        .and_then(|()| Primitive::from_json(&json).map(drop))
        .map_err(|e| PrimitiveFileError {
            path: path.to_path_buf(),
            kind: PrimitiveFileErrorKind::Unsaved(e),
        })?;
    Ok(json)
}

/// Writes a primitive atomically (temporary file, fsync, rename), if it is one [`load`] accepts.
pub fn save(path: impl AsRef<Path>, p: &Primitive) -> Result<(), PrimitiveFileError> {
    let path = path.as_ref();
    let json = checked_json(path, p)?;
    AtomicFile::write(path, json.as_bytes()).map_err(|e| PrimitiveFileError {
        path: path.to_path_buf(),
        kind: PrimitiveFileErrorKind::Write(e),
    })
}

/// Writes a primitive into `file`, to be committed by the caller, if it is one [`load`] accepts.
pub fn write(file: &mut AtomicFile, p: &Primitive) -> Result<(), PrimitiveFileError> {
    let path = file.target().to_path_buf();
    let json = checked_json(&path, p)?;
    file.write_all(json.as_bytes())
        .map_err(|e| PrimitiveFileError {
            path,
            kind: PrimitiveFileErrorKind::Write(e),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhythm_learner::{Learner, LearnerParams};

    fn primitive() -> Primitive {
        let mut l = Learner::new(&LearnerParams::default(), 2).unwrap();
        for k in 0..300 {
            let t = k as f64 * 0.01;
            l.step(Some(&[(6.0 * t).sin(), (6.0 * t).cos()])).unwrap();
        }
        l.primitive(&["x".into(), "y".into()])
    }

    #[test]
    fn save_then_load_is_the_same_primitive() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        let p = primitive();
        save(&path, &p).unwrap();
        assert_eq!(load(&path).unwrap(), p);
    }

    #[test]
    fn a_primitive_the_loader_refuses_is_never_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        let mut p = primitive();
        p.dofs[0].scale = f64::INFINITY;
        let e = save(&path, &p).unwrap_err().to_string();
        assert!(
            e.contains("p.json") && e.contains("would not load back"),
            "{e}"
        );
        assert!(!path.exists());
        let mut file = AtomicFile::create(&path).unwrap();
        assert!(write(&mut file, &p).is_err());
        drop(file);
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
    }

    #[test]
    fn broken_files_are_refused_with_their_location() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        let good = primitive().to_json();
        let cases = [
            (good[..good.len() / 2].to_string(), "p.json:"),
            (
                "{\"format\": \"something-else\"}".to_string(),
                "not a primitive",
            ),
            (
                good.replacen("\"version\": 1", "\"version\": 7", 1),
                "version 7 is not supported",
            ),
            (
                good.replacen("\"clock\": 0", "\"clock\": 5", 1),
                "dofs[0].clock",
            ),
            ("not json".to_string(), "p.json:1:"),
        ];
        for (text, want) in cases {
            std::fs::write(&path, &text).unwrap();
            let e = load(&path).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains("p.json"), "{e}");
        }
        let e = load(dir.path().join("missing.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.json: cannot read"), "{e}");
    }
}
