//! The primitive store: one directory of `NAME.json` primitives and the checkpoint, written
//! atomically; `save`, `load` and `recognize` against it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rhythm_io::primitive_file::{self, PrimitiveFileError};
use rhythm_learner::recognize::{Compare, rank};
use rhythm_learner::{Learner, LearnerParams, Primitive, PrimitiveError, Verdict};
use rhythm_rt::LogLimit;
use rhythm_wire::ReplyCode;
use serde_json::json;

use crate::controller::{ControllerError, check_learner};

/// The checkpoint's file name in the store.
pub const CHECKPOINT: &str = "checkpoint.json";

/// Why a stored primitive could not be loaded into the loop.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// There is no such primitive.
    #[error("no primitive `{name}` in {}", dir.display())]
    NotFound {
        /// The name asked for.
        name: String,
        /// The store.
        dir: PathBuf,
    },
    /// The file could not be read or is not a primitive.
    #[error(transparent)]
    File(#[from] PrimitiveFileError),
    /// The primitive cannot make a learner.
    #[error("{}: {source}", path.display())]
    Primitive {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: PrimitiveError,
    },
    /// The learner does not fit this daemon's DOF or period.
    #[error("{}: {source}", path.display())]
    Fit {
        /// The file.
        path: PathBuf,
        /// How it does not fit.
        source: ControllerError,
    },
}

impl LoadError {
    /// The reply code a `Load` refused this way gets.
    pub fn code(&self) -> ReplyCode {
        match self {
            Self::NotFound { .. } => ReplyCode::NotFound,
            Self::File(_) | Self::Primitive { .. } => ReplyCode::Failed,
            Self::Fit { .. } => ReplyCode::Rejected,
        }
    }
}

/// Why a primitive was not saved.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    /// What was learned is not usable (the verdict `rhythm learn` refuses the same way).
    #[error("not saved: what was learned is not usable: {0}")]
    NotUsable(Verdict),
    /// The file could not be written.
    #[error(transparent)]
    File(#[from] PrimitiveFileError),
}

impl SaveError {
    /// The reply code a `Save` refused this way gets.
    pub fn code(&self) -> ReplyCode {
        match self {
            Self::NotUsable(_) => ReplyCode::Rejected,
            Self::File(_) => ReplyCode::Failed,
        }
    }
}

/// Reads the primitive at `path` and makes its learner, checked against `n_dof` and the loop's
/// period (`None`: the primitive's own `dt` sets the period).
pub(super) fn open(
    path: &Path,
    n_dof: usize,
    period_ns: Option<u64>,
) -> Result<(Learner, LearnerParams), LoadError> {
    let p = primitive_file::load(path)?;
    let learner = Learner::from_primitive(&p).map_err(|source| LoadError::Primitive {
        path: path.to_path_buf(),
        source,
    })?;
    let period_ns = period_ns.unwrap_or((p.params.dt * 1e9).round() as u64);
    check_learner(&learner, n_dof, period_ns).map_err(|source| LoadError::Fit {
        path: path.to_path_buf(),
        source,
    })?;
    Ok((learner, p.params))
}

/// The store directory, with the count of checkpoints written.
pub(super) struct Store {
    dir: PathBuf,
    checkpoints: u64,
    write_errors: LogLimit,
}

impl Store {
    pub(super) fn new(dir: PathBuf) -> Self {
        Self {
            dir,
            checkpoints: 0,
            write_errors: LogLimit::new(Duration::from_secs(10)),
        }
    }

    /// Checkpoints written.
    pub(super) fn checkpoints(&self) -> u64 {
        self.checkpoints
    }

    /// Writes the checkpoint; a failure is logged (at most once per 10 s), never fatal.
    pub(super) fn checkpoint(&mut self, primitive: &Primitive) {
        let path = self.dir.join(CHECKPOINT);
        match primitive_file::save(&path, primitive) {
            Ok(()) => self.checkpoints += 1,
            Err(e) => {
                if let Some(held_back) = self.write_errors.allow(Instant::now()) {
                    tracing::error!(held_back, "checkpoint {}: {e}", path.display());
                }
            }
        }
    }

    /// Saves `primitive` as `name`, unless what it learned is not usable (its quality's
    /// verdict), which `rhythm learn` would refuse the same way: the file written.
    pub(super) fn save(&self, name: &str, primitive: &Primitive) -> Result<PathBuf, SaveError> {
        if let Some(q) = primitive.quality.as_ref().filter(|q| !q.verdict.usable()) {
            return Err(SaveError::NotUsable(q.verdict));
        }
        let path = self.dir.join(format!("{name}.json"));
        primitive_file::save(&path, primitive)?;
        Ok(path)
    }

    /// The learner of the primitive `name`, fitted to `n_dof` and the loop's period.
    pub(super) fn load(
        &self,
        name: &str,
        n_dof: usize,
        period_ns: u64,
    ) -> Result<(Box<Learner>, LearnerParams), LoadError> {
        let path = self.dir.join(format!("{name}.json"));
        if !path.exists() {
            return Err(LoadError::NotFound {
                name: name.to_owned(),
                dir: self.dir.clone(),
            });
        }
        let (learner, params) = open(&path, n_dof, Some(period_ns))?;
        Ok((Box::new(learner), params))
    }

    /// The stored primitives ranked by similarity to `current`, as the JSON reply
    /// (`best`, `ranking`, `refused`), as many ranks as fit one reply.
    pub(super) fn recognize(&self, current: &Primitive) -> String {
        let (library, unreadable) = stored_primitives(&self.dir);
        let ranking = rank(current, &library, Compare::INVARIANT);
        let refused = unreadable.len() + ranking.refused.len();
        let mut ranked: Vec<serde_json::Value> = Vec::new();
        let mut text = String::new();
        for (name, similarity) in &ranking.ranked {
            ranked.push(json!([name, (similarity * 1e4).round() / 1e4]));
            let candidate = json!({
                "best": ranking.ranked.first().map(|(n, _)| *n),
                "ranking": ranked,
                "refused": refused,
            })
            .to_string();
            if candidate.len() > rhythm_wire::TEXT_CAPACITY {
                break;
            }
            text = candidate;
        }
        if text.is_empty() {
            text = json!({ "best": null, "ranking": [], "refused": refused }).to_string();
        }
        text
    }
}

/// The stored primitives (`NAME.json` except the checkpoint), and the files that could not be
/// read.
fn stored_primitives(dir: &Path) -> (Vec<(String, Primitive)>, Vec<String>) {
    let mut ok = Vec::new();
    let mut bad = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (ok, bad);
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        let (Some(stem), Some("json")) = (
            path.file_stem().and_then(|s| s.to_str()),
            path.extension().and_then(|s| s.to_str()),
        ) else {
            continue;
        };
        if path.file_name().and_then(|n| n.to_str()) == Some(CHECKPOINT) || stem.starts_with('.') {
            continue;
        }
        match primitive_file::load(&path) {
            Ok(p) => ok.push((stem.to_owned(), p)),
            Err(e) => bad.push(e.to_string()),
        }
    }
    (ok, bad)
}
