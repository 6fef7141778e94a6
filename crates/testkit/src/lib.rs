//! What the workspace's tests share (a dev-dependency only, never published).
//!
//! * [`alloc`]: the counting global allocator of the allocation tests, and the measure of what
//!   a closure allocates, with the counter's self-check.
//! * [`net`]: loopback ports for tests, bound on port 0 and read back: free now, or deaf.
//! * [`svg`]: the text of the SVG pictures the tests draw.

pub mod alloc;
pub mod net;
pub mod svg;
