//! Why a trace could not be read or a picture not drawn or written.

use std::path::PathBuf;

/// What went wrong, with the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV that is not a demonstration-shaped table (wrong header, a bad number ...).
    #[error("{0}")]
    Csv(#[from] rhythm_io::DemoError),
    /// A readable table or recording that does not hold a rhythm trace.
    #[error("{path}: not a rhythm trace: {message}")]
    NotATrace {
        /// The file.
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// The MCAP container is broken.
    #[error("{path}: MCAP: {message}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The reader's complaint.
        message: String,
    },
    /// The output's file name asks for a format this crate does not write.
    #[error("{path}: unknown picture format: the name must end in .svg or .png")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The figure cannot be drawn (an empty figure, a panel without data ...).
    #[error("cannot draw the figure: {0}")]
    Figure(String),
    /// The drawing library failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The picture could not be written.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
