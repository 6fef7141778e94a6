//! The one place that touches the operating system for real time, each call wrapped safely.
//!
//! * [`time`]: CLOCK_MONOTONIC, the thread's CPU time and the wall clock in nanoseconds, and the
//!   absolute-deadline sleep (`clock_nanosleep(TIMER_ABSTIME)`), with a final spin.
//! * [`clock`]: the [`Clock`] trait every pacing loop sleeps on, the real [`MonotonicClock`] and
//!   [`ManualClock`], whose time moves only when told to, for tests.
//! * [`sched`]: SCHED_FIFO, `mlockall` with the heap kept, timer slack and CPU affinity for the
//!   calling thread, asked for once with a [`Request`]; with `require` a refusal is an error.
//! * [`signal`]: SIGINT and SIGTERM as a flag (signal-hook); a second one ends the process.
//! * [`net`]: kernel receive timestamps on UDP sockets and an allocation-free `recvmsg`.
//! * [`log_limit`]: the [`LogLimit`] every loop's diagnostics go through, so a flood of bad input
//!   cannot flood the log.
//! * `alloc` (feature `count-allocations`, for `rhythm-testkit`): the counting global
//!   allocator of the allocation tests.
//!
//! Only this crate has `unsafe` code, each block with its SAFETY argument; every other crate
//! of the workspace denies it.

#[cfg(feature = "count-allocations")]
pub mod alloc;
pub mod clock;
pub mod log_limit;
pub mod net;
pub mod sched;
pub mod signal;
pub mod time;

pub use clock::{Clock, ManualClock, MonotonicClock};
pub use log_limit::LogLimit;
pub use sched::{Granted, RealtimeRefused, Request};
