//! Time for the pacing loops: the [`Clock`] trait, the real [`MonotonicClock`], and
//! [`ManualClock`], whose time moves only when told to, for tests that must not sleep.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use crate::time;

/// A monotonic timeline, measured from the clock's own epoch.
pub trait Clock {
    /// Time since the clock's epoch; never decreases.
    fn now(&self) -> Duration;

    /// Returns once `now() >= deadline`, at once if it already is.
    fn sleep_until(&self, deadline: Duration);
}

/// CLOCK_MONOTONIC, slept on with `clock_nanosleep(TIMER_ABSTIME)` until `spin` before each
/// deadline and spun the rest.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    epoch_ns: u64,
    spin: Duration,
}

impl MonotonicClock {
    /// A clock whose epoch is now, without a spin.
    pub fn new() -> Self {
        Self {
            epoch_ns: time::monotonic_ns(),
            spin: Duration::ZERO,
        }
    }

    /// A clock whose epoch is CLOCK_MONOTONIC's own (boot), which every process shares.
    pub fn since_boot() -> Self {
        Self {
            epoch_ns: 0,
            spin: Duration::ZERO,
        }
    }

    /// The same clock, spinning the last `spin` before each deadline instead of sleeping it.
    pub fn spinning(self, spin: Duration) -> Self {
        Self { spin, ..self }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(time::monotonic_ns().saturating_sub(self.epoch_ns))
    }

    fn sleep_until(&self, deadline: Duration) {
        let deadline_ns = self.epoch_ns.saturating_add(as_nanos(deadline));
        time::wait_until(deadline_ns, as_nanos(self.spin));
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
pub fn as_nanos(d: Duration) -> u64 {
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
    fn monotonic_clocks_sleep_to_the_deadline_on_their_own_epoch() {
        let clock = MonotonicClock::new().spinning(Duration::from_micros(100));
        let deadline = clock.now() + Duration::from_millis(2);
        clock.sleep_until(deadline);
        assert!(clock.now() >= deadline);
        let boot = MonotonicClock::since_boot();
        let before = Duration::from_nanos(time::monotonic_ns());
        assert!(boot.now() >= before, "the boot epoch is CLOCK_MONOTONIC's");
        assert!(boot.now() > clock.now(), "a clock made now reads less");
    }
}
