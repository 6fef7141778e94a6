//! What the workspace's tests share (a dev-dependency only, never published).
//!
//! * [`alloc`]: the counting global allocator of the allocation tests, and the measure of what
//!   a closure allocates, with the counter's self-check.

pub mod alloc;
