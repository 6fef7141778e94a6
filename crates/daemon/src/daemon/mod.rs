//! The daemon assembled: sockets bound, the loop thread, the recorder thread, and the tokio side
//! that serves control, writes checkpoints, saves, loads and recognises primitives, and shuts
//! everything down cleanly on SIGINT, SIGTERM or a `Shutdown` command.
//!
//! [`Daemon::bind`] binds every socket first, so a port in use is an error naming the port and
//! the key that sets it before any thread starts; [`Daemon::spawn`] starts the threads and
//! returns a [`DaemonHandle`]. The jobs: `build` (construction and the threads), `supervisor`
//! (the tokio side), `store` (the primitive store) and `error` ([`DaemonError`]).

mod build;
mod error;
mod store;
mod supervisor;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::thread::JoinHandle;

use tokio::sync::Notify;

pub use build::Daemon;
pub use error::DaemonError;
pub use store::{CHECKPOINT, LoadError, SaveError};

/// How `rhythm daemon` was started.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Continue replay from the store's checkpoint.
    pub resume: bool,
    /// Record every tick to this MCAP file.
    pub record: Option<PathBuf>,
    /// Stop cleanly on SIGINT and SIGTERM.
    pub handle_signals: bool,
}

/// The addresses the daemon listens on (with the ports the OS chose for port 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Addrs {
    /// Input samples.
    pub input: SocketAddr,
    /// Control.
    pub control: SocketAddr,
    /// Joint states (targets are sent from here).
    pub joint_state: SocketAddr,
    /// The live Foxglove WebSocket server, if one runs.
    pub foxglove: Option<SocketAddr>,
}

/// What a daemon did, when it has stopped.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    /// Checkpoints written.
    pub checkpoints: u64,
    /// The recording and its tick count, if recording.
    pub recorded: Option<(PathBuf, u64)>,
    /// The last status JSON, taken while stopping.
    pub final_status: Option<String>,
}

/// A running daemon.
#[derive(Debug)]
pub struct DaemonHandle {
    addrs: Addrs,
    stop: Arc<Notify>,
    thread: JoinHandle<Result<Summary, DaemonError>>,
}

impl DaemonHandle {
    /// The bound addresses.
    pub fn addrs(&self) -> Addrs {
        self.addrs
    }

    /// Asks the daemon to stop cleanly (final checkpoint, recording closed).
    pub fn shutdown(&self) {
        self.stop.notify_one();
    }

    /// Waits until the daemon has stopped.
    pub fn join(self) -> Result<Summary, DaemonError> {
        self.thread.join().map_err(|_| DaemonError::Panicked {
            what: "the I/O thread",
        })?
    }

    /// Whether the daemon has stopped.
    pub fn is_finished(&self) -> bool {
        self.thread.is_finished()
    }
}
