//! rhythm's files: demonstration CSVs in, traces and primitives out, every output written
//! atomically (a temporary file, fsync, rename), so that a crash or a refused input never leaves
//! a broken or half-written file behind.
//!
//! Errors name the file and, for text formats, the line and column.

pub mod atomic;
pub mod clip;
pub mod demo;
pub mod distinct;
pub mod nullable;
pub mod primitive_file;
pub mod recording;
pub mod trace;

pub use atomic::{AtomicFile, commit_all};
pub use clip::clip;
pub use demo::{Demo, DemoError};
pub use distinct::{DistinctError, distinct};
pub use primitive_file::PrimitiveFileError;
pub use trace::TraceWriter;
