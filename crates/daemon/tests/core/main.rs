//! The pure core on an injected clock: host pauses, stale input, hot switches, the output
//! invariant. No sockets and no sleeps: every time is a number the test chooses.

mod feedback;
mod harness;
mod hostile;
mod pauses;
mod stale;
mod switches;
mod teach;
mod units;
