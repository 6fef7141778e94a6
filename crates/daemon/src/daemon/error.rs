//! [`DaemonError`]: why the daemon could not start or stopped with an error, each case with the
//! error underneath it as its source.

use std::net::SocketAddr;
use std::path::PathBuf;

use rhythm_learner::ParamError;
use rhythm_robot::ModelError;

use super::store::LoadError;
use crate::config::ConfigError;
use crate::control::KeyFileError;
use crate::controller::ControllerError;
use crate::live::LiveError;
use crate::record::RecordError;

/// Why the daemon could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// A socket could not be bound.
    #[error("cannot listen for {what} on {addr} (`daemon.{key}`): {source}{hint}")]
    Bind {
        /// What the socket is for.
        what: &'static str,
        /// The configuration key of its address.
        key: &'static str,
        /// The address.
        addr: SocketAddr,
        /// The OS error.
        source: std::io::Error,
        /// Advice.
        hint: &'static str,
    },
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Real-time scheduling was required and refused.
    #[error(transparent)]
    Realtime(#[from] rhythm_rt::RealtimeRefused),
    /// The robot model file could not be read.
    #[error("robot model: {}: {source}", path.display())]
    ModelRead {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The robot model file is not a valid model.
    #[error("robot model: {}: {source}", path.display())]
    Model {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: ModelError,
    },
    /// A control key could not be read; `key` is the configuration key naming its file.
    #[error("control key: {key}: {source}")]
    Key {
        /// `daemon.control.key_file` or `daemon.robot.key_file`.
        key: &'static str,
        /// What went wrong.
        source: KeyFileError,
    },
    /// The store could not be used.
    #[error("store {}: {source}", path.display())]
    Store {
        /// The directory.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// `--resume` found nothing usable.
    #[error("cannot resume: {0}")]
    Resume(#[source] LoadError),
    /// The learner does not fit the configuration.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The learner's parameters are invalid.
    #[error(transparent)]
    Learner(#[from] ParamError),
    /// The live Foxglove server could not start.
    #[error(transparent)]
    Live(#[from] LiveError),
    /// The recording failed.
    #[error("recording: {0}")]
    Record(#[from] RecordError),
    /// A thread (or the tokio runtime) could not be started.
    #[error("cannot start {what}: {source}")]
    Spawn {
        /// What was to run.
        what: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// A thread panicked.
    #[error("{what} panicked")]
    Panicked {
        /// The thread.
        what: &'static str,
    },
    /// The loop thread ended before it reported itself ready.
    #[error("the loop thread ended before starting")]
    LoopEnded,
    /// The control socket could not be handed to tokio.
    #[error("control socket: {0}")]
    ControlSocket(#[source] std::io::Error),
    /// SIGINT and SIGTERM could not be caught.
    #[error("cannot install the signal handlers: {0}")]
    Signals(#[source] std::io::Error),
}
