//! Time for the pacing loops: the [`Clock`] trait, the monotonic [`SystemClock`], and
//! [`ManualClock`], whose time moves only when told to, for tests that must not sleep.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A monotonic timeline, measured from the clock's own epoch.
pub trait Clock {
    /// Time since the clock's epoch; never decreases.
    fn now(&self) -> Duration;

    /// Returns once `now() >= deadline`, at once if it already is.
    fn sleep_until(&self, deadline: Duration);
}

/// The operating system's monotonic clock; its epoch is the moment it was made.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    epoch: Instant,
}

impl SystemClock {
    /// A clock whose epoch is now.
    pub fn new() -> Self {
        Self {
            epoch: Instant::now(),
        }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }

    fn sleep_until(&self, deadline: Duration) {
        // `sleep` may wake early on some platforms; an absolute deadline makes that harmless.
        loop {
            let now = self.now();
            if now >= deadline {
                return;
            }
            std::thread::sleep(deadline - now);
        }
    }
}

/// A clock that stands still until [`ManualClock::advance`] or a `sleep_until` moves it: sleeping
/// until a deadline sets the time to the deadline at once. Clones share one time.
#[derive(Debug, Clone, Default)]
pub struct ManualClock {
    nanos: Arc<AtomicU64>,
}

impl ManualClock {
    /// A clock at time zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves the time forward by `by`.
    pub fn advance(&self, by: Duration) {
        self.nanos.fetch_add(as_nanos(by), Ordering::SeqCst);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }

    fn sleep_until(&self, deadline: Duration) {
        self.nanos.fetch_max(as_nanos(deadline), Ordering::SeqCst);
    }
}

/// `d` in whole nanoseconds, saturating at `u64::MAX` (about 584 years).
pub(crate) fn as_nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manual_time_moves_only_when_told() {
        let clock = ManualClock::new();
        let shared = clock.clone();
        assert_eq!(clock.now(), Duration::ZERO);
        clock.advance(Duration::from_millis(5));
        shared.sleep_until(Duration::from_millis(3));
        assert_eq!(
            clock.now(),
            Duration::from_millis(5),
            "sleeping into the past is a no-op"
        );
        shared.sleep_until(Duration::from_millis(20));
        assert_eq!(clock.now(), Duration::from_millis(20));
    }

    #[test]
    fn system_clock_sleeps_to_the_deadline() {
        let clock = SystemClock::new();
        let deadline = clock.now() + Duration::from_millis(2);
        clock.sleep_until(deadline);
        assert!(clock.now() >= deadline);
    }
}
