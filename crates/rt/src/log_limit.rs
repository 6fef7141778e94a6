//! [`LogLimit`]: at most one log line per interval, after an optional first burst, counting the
//! lines it held back; on any time that can say how long since an earlier one (an [`Instant`], or
//! a [`Duration`] on an injected clock).

use std::time::{Duration, Instant};

/// A point in time that can tell how long after an earlier one it is (zero if it is not after).
pub trait Since: Copy {
    /// How long after `earlier` this is, or zero.
    fn since(self, earlier: Self) -> Duration;
}

impl Since for Instant {
    fn since(self, earlier: Self) -> Duration {
        self.saturating_duration_since(earlier)
    }
}

impl Since for Duration {
    fn since(self, earlier: Self) -> Duration {
        self.saturating_sub(earlier)
    }
}

/// The first `burst` lines are shown, then at most one per `interval` after the last one shown;
/// the one shown after a quiet spell says how many were held back.
#[derive(Debug, Clone)]
pub struct LogLimit<T = Instant> {
    interval: Duration,
    burst: u32,
    shown: u32,
    last: Option<T>,
    suppressed: u64,
}

impl<T: Since> LogLimit<T> {
    /// One line per `interval`.
    pub fn new(interval: Duration) -> Self {
        Self {
            interval,
            burst: 0,
            shown: 0,
            last: None,
            suppressed: 0,
        }
    }

    /// The first `burst` lines are shown whatever their spacing.
    pub fn with_burst(mut self, burst: u32) -> Self {
        self.burst = burst;
        self
    }

    /// `Some(n)` if a line may be logged at `now`, `n` being how many were held back since the
    /// last one shown; `None` if it is held back (and counted).
    pub fn allow(&mut self, now: T) -> Option<u64> {
        let due = self.shown < self.burst
            || self
                .last
                .is_none_or(|last| now.since(last) >= self.interval);
        if due {
            self.shown = self.shown.saturating_add(1);
            self.last = Some(now);
            Some(std::mem::take(&mut self.suppressed))
        } else {
            self.suppressed += 1;
            None
        }
    }

    /// Lines held back since the last one shown.
    pub fn pending(&self) -> u64 {
        self.suppressed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn one_per_interval_counting_the_held_back() {
        let mut r = LogLimit::new(1000 * MS);
        assert_eq!(r.allow(Duration::ZERO), Some(0));
        assert_eq!(r.allow(10 * MS), None);
        assert_eq!(r.allow(999 * MS), None);
        assert_eq!(r.pending(), 2);
        assert_eq!(r.allow(1000 * MS), Some(2));
        assert_eq!(r.allow(1500 * MS), None);
        assert_eq!(r.allow(2000 * MS), Some(1));
    }

    #[test]
    fn a_burst_then_spaced_from_the_last_shown() {
        let mut r = LogLimit::new(100 * MS).with_burst(3);
        let shown: Vec<_> = (0..6).map(|k| r.allow(k * MS)).collect();
        assert_eq!(shown, [Some(0), Some(0), Some(0), None, None, None]);
        assert_eq!(
            r.allow(101 * MS),
            None,
            "100 ms after the last shown (2 ms), not the first"
        );
        assert_eq!(r.allow(102 * MS), Some(4));
    }

    #[test]
    fn reports_10_ms_apart_show_the_burst_then_one_a_second_after_the_last() {
        let mut limit = LogLimit::new(Duration::from_secs(1)).with_burst(3);
        let shown: Vec<_> = (0..=102u32)
            .filter_map(|k| limit.allow(k * 10 * MS).map(|held| (k, held)))
            .collect();
        assert_eq!(shown, vec![(0, 0), (1, 0), (2, 0), (102, 99)]);
        assert_eq!(limit.pending(), 0);
        assert_eq!(limit.allow(Duration::from_millis(1500)), None);
        assert_eq!(limit.pending(), 1);
    }

    #[test]
    fn on_instants_as_on_durations() {
        let t0 = Instant::now();
        let mut r = LogLimit::new(Duration::from_secs(1));
        assert_eq!(r.allow(t0), Some(0));
        assert_eq!(r.allow(t0 + 500 * MS), None);
        // A time before the last shown is not after it: held back.
        assert_eq!(r.allow(t0), None);
        assert_eq!(r.allow(t0 + Duration::from_secs(1)), Some(2));
    }
}
