//! [`Ticker`]: a fixed rate on absolute deadlines, start + k/rate, so no error accumulates; a
//! sampler that falls more than a period behind skips the missed ticks instead of bursting.

use crate::clock::Clock;
use std::time::Duration;

/// The rate is not a positive finite number of hertz up to 1 MHz.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("rate {0} Hz is not in (0, 1e6]")]
pub struct RateError(pub f64);

/// Checks a sampling rate, Hz.
pub fn check_rate(rate: f64) -> Result<f64, RateError> {
    if rate.is_finite() && rate > 0.0 && rate <= 1e6 {
        Ok(rate)
    } else {
        Err(RateError(rate))
    }
}

/// One tick: its index and its time since the start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// The tick's index, from 0.
    pub k: u64,
    /// k/rate in nanoseconds, rounded.
    pub offset_ns: u64,
    /// Ticks skipped just before this one because they were already a period late.
    pub skipped: u64,
}

/// Ticks at start + k/rate.
#[derive(Debug, Clone)]
pub struct Ticker {
    rate: f64,
    start: Duration,
    k: u64,
}

impl Ticker {
    /// Ticks at `rate` Hz from `start` (a time on the clock that will be used).
    pub fn new(rate: f64, start: Duration) -> Result<Self, RateError> {
        Ok(Self {
            rate: check_rate(rate)?,
            start,
            k: 0,
        })
    }

    /// The time of tick `k` since the start, ns.
    pub fn offset_ns(&self, k: u64) -> u64 {
        (k as f64 * 1e9 / self.rate).round() as u64
    }

    /// The index the next tick will have (unless ticks are skipped).
    pub fn next_k(&self) -> u64 {
        self.k
    }

    /// Waits for the next tick's deadline and returns it.
    pub fn wait<C: Clock>(&mut self, clock: &C) -> Tick {
        let now = clock.now().saturating_sub(self.start);
        let mut k = self.k;
        let period = 1e9 / self.rate;
        let late = now.as_nanos() as f64 - self.offset_ns(k) as f64;
        let mut skipped = 0;
        if late > period {
            // The latest tick that is due now; the ones before it are gone.
            let due = ((now.as_nanos() as f64) * self.rate / 1e9).floor() as u64;
            if due > k {
                skipped = due - k;
                k = due;
            }
        }
        let offset_ns = self.offset_ns(k);
        clock.sleep_until(self.start + Duration::from_nanos(offset_ns));
        self.k = k + 1;
        Tick {
            k,
            offset_ns,
            skipped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::ManualClock;

    #[test]
    fn deadlines_are_absolute() {
        let clock = ManualClock::new();
        clock.advance(Duration::from_millis(7));
        let mut ticker = Ticker::new(3.0, clock.now()).unwrap();
        let mut offsets = Vec::new();
        for _ in 0..4 {
            let tick = ticker.wait(&clock);
            // Work that takes a while does not shift the next deadline.
            clock.advance(Duration::from_millis(100));
            offsets.push((tick.k, tick.offset_ns, tick.skipped));
        }
        assert_eq!(
            offsets,
            vec![
                (0, 0, 0),
                (1, 333_333_333, 0),
                (2, 666_666_667, 0),
                (3, 1_000_000_000, 0)
            ]
        );
        assert_eq!(clock.now(), Duration::from_millis(7 + 1000 + 100));
    }

    #[test]
    fn a_late_sampler_skips_the_missed_ticks() {
        let clock = ManualClock::new();
        let mut ticker = Ticker::new(100.0, Duration::ZERO).unwrap();
        assert_eq!(ticker.wait(&clock).k, 0);
        // Stalled for 55 ms: ticks 1..=4 are gone, tick 5 (50 ms) goes at once.
        clock.advance(Duration::from_millis(55));
        let tick = ticker.wait(&clock);
        assert_eq!((tick.k, tick.offset_ns, tick.skipped), (5, 50_000_000, 4));
        assert_eq!(clock.now(), Duration::from_millis(55));
        let next = ticker.wait(&clock);
        assert_eq!((next.k, next.skipped), (6, 0));
        assert_eq!(clock.now(), Duration::from_millis(60));
        // Less than a period late: no skip, just a late tick.
        clock.advance(Duration::from_millis(15));
        assert_eq!(ticker.wait(&clock).skipped, 0);
    }

    #[test]
    fn bad_rates_are_refused() {
        for rate in [0.0, -5.0, f64::NAN, f64::INFINITY, 2e6] {
            assert!(Ticker::new(rate, Duration::ZERO).is_err(), "{rate}");
        }
    }
}
