//! Simulated time: [`SimTime`], nanoseconds since the simulator started, advanced 1 ms per step.
//!
//! The simulator never reads a clock. Its time is the number of 1 ms steps it has taken; the
//! runtime keeps that time in step with the wall clock (see [`crate::runtime`]), and tests
//! simply step it. Every time the core takes as an argument (a target's arrival, a push's start)
//! is on this scale.

use core::fmt;
use core::ops::{Add, AddAssign, Sub};
use std::time::Duration;

/// The simulator's step: 1 ms.
pub const STEP: Duration = Duration::from_millis(1);

/// The step in nanoseconds.
pub const STEP_NS: u64 = 1_000_000;

/// The step in seconds, the `dt` of the integrator.
pub const DT: f64 = 1.0e-3;

/// A point in simulated time, in nanoseconds since the simulator's start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct SimTime(u64);

impl SimTime {
    /// The simulator's start.
    pub const ZERO: SimTime = SimTime(0);

    /// The time `ns` nanoseconds after the start.
    pub const fn from_nanos(ns: u64) -> Self {
        Self(ns)
    }

    /// The time `ms` milliseconds after the start.
    pub const fn from_millis(ms: u64) -> Self {
        Self(ms * STEP_NS)
    }

    /// Nanoseconds since the start.
    pub const fn as_nanos(self) -> u64 {
        self.0
    }

    /// Seconds since the start.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// How long after `earlier` this is; zero if `earlier` is later.
    pub const fn saturating_since(self, earlier: SimTime) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(earlier.0))
    }
}

impl Add<Duration> for SimTime {
    type Output = SimTime;
    fn add(self, d: Duration) -> SimTime {
        // u64 nanoseconds last 584 years; a longer duration saturates.
        SimTime(
            self.0
                .saturating_add(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)),
        )
    }
}

impl AddAssign<Duration> for SimTime {
    fn add_assign(&mut self, d: Duration) {
        *self = *self + d;
    }
}

impl Sub for SimTime {
    type Output = Duration;
    /// Saturates at zero, like [`SimTime::saturating_since`].
    fn sub(self, earlier: SimTime) -> Duration {
        self.saturating_since(earlier)
    }
}

impl fmt::Display for SimTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.3} s", self.as_secs_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic() {
        let t = SimTime::from_millis(10);
        assert_eq!(t.as_nanos(), 10_000_000);
        assert_eq!(t + STEP, SimTime::from_millis(11));
        assert_eq!(SimTime::from_millis(11) - t, STEP);
        assert_eq!(t - SimTime::from_millis(11), Duration::ZERO);
        let mut u = t;
        u += Duration::from_micros(500);
        assert_eq!(u.as_nanos(), 10_500_000);
        assert_eq!(SimTime::ZERO + Duration::MAX, SimTime::from_nanos(u64::MAX));
        assert_eq!(format!("{}", SimTime::from_millis(1500)), "1.500 s");
    }
}
