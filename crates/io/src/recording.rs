//! The daemon's MCAP recordings read back, one typed record per tick: the learner's, the
//! input's, the joints' and the loop's messages (JSON, their schema in the daemon's
//! `channels.rs`) of one sequence number. The daemon writes them; `rhythm demo`, the scenarios,
//! `rhythm plot` and the tests read them here.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::nullable;

/// Why a recording could not be written (by the daemon's recorder) or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be created, written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The MCAP layer failed (writing, or a file that is not readable MCAP).
    #[error("{path}: MCAP: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: mcap::McapError,
    },
    /// A message of the daemon's channels did not parse.
    #[error("{path}: message {sequence} on {topic}: {source}")]
    Message {
        /// The file.
        path: PathBuf,
        /// Its sequence number (the tick).
        sequence: u32,
        /// Its channel's topic.
        topic: String,
        /// What did not parse.
        source: serde_json::Error,
    },
}

/// One tick read back from a recording: the learner's, the input's, the joints' and the loop's
/// messages of one sequence number.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recorded {
    /// Wall-clock time of the tick (ns since the UNIX epoch).
    pub time_ns: u64,
    /// Whether the tick has its learner message (every tick the daemon wrote does).
    pub learner: bool,
    /// Mode word.
    pub mode: String,
    /// The DOF's names.
    pub dof: Vec<String>,
    /// Ω per clock.
    pub omega: Vec<f64>,
    /// Phase per clock.
    pub phase: Vec<f64>,
    /// Whether each clock is locked.
    pub locked: Vec<bool>,
    /// y per DOF.
    pub y: Vec<f64>,
    /// ỹ per DOF (NaN without a joint state).
    pub measured: Vec<f64>,
    /// The demonstration per DOF as the input message gave it (the last one learned from
    /// outside learning).
    pub demo: Vec<f64>,
    /// The demonstration's presence word (`interpolated`, `held`, `stale`, `none`).
    pub presence: String,
    /// The targets sent, if any.
    pub targets: Option<Vec<f64>>,
    /// Their velocities.
    pub target_velocities: Vec<f64>,
    /// Measured joint positions, if any.
    pub joint_positions: Option<Vec<f64>>,
    /// Deadlines skipped before the tick.
    pub missed: u64,
}

/// `/rhythm/learner`, as far as it is read back.
#[derive(Deserialize)]
struct LearnerMessage {
    #[serde(default)]
    mode: String,
    #[serde(default)]
    dof: Vec<String>,
    #[serde(default, with = "nullable::seq")]
    omega: Vec<f64>,
    #[serde(default, with = "nullable::seq")]
    phase: Vec<f64>,
    #[serde(default)]
    locked: Vec<bool>,
    #[serde(default, with = "nullable::seq")]
    y: Vec<f64>,
    #[serde(default, with = "nullable::seq")]
    measured: Vec<f64>,
}

/// `/rhythm/input`, as far as it is read back.
#[derive(Deserialize)]
struct InputMessage {
    #[serde(default, with = "nullable::seq")]
    demo: Vec<f64>,
    #[serde(default)]
    presence: String,
}

/// `/rhythm/joint_states` and `/rhythm/joint_commands`, as far as they are read back.
#[derive(Deserialize)]
struct JointMessage {
    #[serde(default, with = "nullable::seq")]
    position: Vec<f64>,
    #[serde(default, with = "nullable::seq")]
    velocity: Vec<f64>,
}

/// `/rhythm/loop`, as far as it is read back.
#[derive(Deserialize)]
struct LoopMessage {
    #[serde(default)]
    missed: u64,
}

/// Reads a recording back, one [`Recorded`] per tick, in order.
pub fn read(path: &Path) -> Result<Vec<Recorded>, RecordingError> {
    let bytes = std::fs::read(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&bytes, path)
}

/// The ticks of the recording `bytes`; `path` names it in errors. A message of the daemon's
/// channels that does not parse is an error; other channels are left alone.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Vec<Recorded>, RecordingError> {
    let mc = |source| RecordingError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let mut ticks: Vec<Recorded> = Vec::new();
    for message in mcap::MessageStream::new(bytes).map_err(mc)? {
        let message = message.map_err(mc)?;
        let index = message.sequence as usize;
        if ticks.len() <= index {
            ticks.resize(index + 1, Recorded::default());
        }
        let tick = &mut ticks[index];
        let data = &message.data;
        let bad = |e: serde_json::Error| RecordingError::Message {
            path: path.to_path_buf(),
            sequence: message.sequence,
            topic: message.channel.topic.clone(),
            source: e,
        };
        match message.channel.topic.as_str() {
            "/rhythm/learner" => {
                let m: LearnerMessage = serde_json::from_slice(data).map_err(bad)?;
                tick.time_ns = message.log_time;
                tick.learner = true;
                tick.mode = m.mode;
                tick.dof = m.dof;
                tick.omega = m.omega;
                tick.phase = m.phase;
                tick.locked = m.locked;
                tick.y = m.y;
                tick.measured = m.measured;
            }
            "/rhythm/input" => {
                let m: InputMessage = serde_json::from_slice(data).map_err(bad)?;
                tick.demo = m.demo;
                tick.presence = m.presence;
            }
            "/rhythm/joint_commands" => {
                let m: JointMessage = serde_json::from_slice(data).map_err(bad)?;
                tick.targets = (!m.position.is_empty()).then_some(m.position);
                tick.target_velocities = m.velocity;
            }
            "/rhythm/joint_states" => {
                let m: JointMessage = serde_json::from_slice(data).map_err(bad)?;
                tick.joint_positions = (!m.position.is_empty()).then_some(m.position);
            }
            "/rhythm/loop" => {
                let m: LoopMessage = serde_json::from_slice(data).map_err(bad)?;
                tick.missed = m.missed;
            }
            _ => {}
        }
        if tick.time_ns == 0 {
            tick.time_ns = message.log_time;
        }
    }
    Ok(ticks)
}
