//! [`RateLimiter`]: the sending rate limit on an injected timeline, pure (the caller passes the
//! time). Diagnostics are limited by `rhythm_rt::LogLimit`.

use std::time::Duration;

/// Why a rate limit cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// The rate is not a finite number in (0, 10⁹] per second.
    #[error("max rate {0} is not a number of datagrams per second in (0, 1e9]")]
    Rate(f64),
    /// The burst is zero.
    #[error("burst must be at least 1")]
    Burst,
}

/// At most `rate` datagrams per second on average, and never more than `burst` back to back.
///
/// The generic cell rate algorithm (virtual scheduling): every datagram advances a theoretical
/// arrival time `tat` by the interval T = 1/rate, and one may go at `now` once
/// `now ≥ tat − (burst − 1)·T`. In any window of length W at most `burst + W/T` datagrams go,
/// and an idle spell does not bank more than `burst`.
#[derive(Debug, Clone)]
pub struct RateLimiter {
    interval: Duration,
    tolerance: Duration,
    tat: Duration,
}

impl RateLimiter {
    /// A limit of `rate` datagrams per second with bursts of up to `burst`.
    pub fn new(rate: f64, burst: u32) -> Result<Self, LimitError> {
        if !(rate.is_finite() && rate > 0.0 && rate <= 1e9) {
            return Err(LimitError::Rate(rate));
        }
        if burst == 0 {
            return Err(LimitError::Burst);
        }
        let interval = Duration::from_secs_f64(1.0 / rate);
        Ok(Self {
            interval,
            tolerance: interval * (burst - 1),
            tat: Duration::ZERO,
        })
    }

    /// The spacing of datagrams at the full rate.
    pub fn interval(&self) -> Duration {
        self.interval
    }

    /// Books the next datagram, ready at `now`, and returns the earliest time it may be sent
    /// (`now` itself if the limit allows it at once). The caller waits until then and sends.
    pub fn reserve(&mut self, now: Duration) -> Duration {
        let earliest = now.max(self.tat.saturating_sub(self.tolerance));
        self.tat = self.tat.max(earliest) + self.interval;
        earliest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn burst_then_spaced_at_the_interval() {
        let mut limit = RateLimiter::new(1000.0, 4).unwrap();
        let times: Vec<Duration> = (0..8).map(|_| limit.reserve(Duration::ZERO)).collect();
        assert_eq!(
            times,
            [0, 0, 0, 0, 1, 2, 3, 4].map(|k| k * MS).to_vec(),
            "four at once, then one per millisecond"
        );
    }

    #[test]
    fn a_steady_source_below_the_rate_is_never_delayed() {
        let mut limit = RateLimiter::new(1000.0, 1).unwrap();
        for k in 0..1000u32 {
            let now = 2 * k * MS;
            assert_eq!(limit.reserve(now), now);
        }
    }

    #[test]
    fn no_window_holds_more_than_burst_plus_rate_times_width() {
        // A flood of irregular arrivals: count the sends in every 100 ms window.
        let (rate, burst) = (200.0, 5);
        let mut limit = RateLimiter::new(rate, burst).unwrap();
        let mut sends = Vec::new();
        let mut now = Duration::ZERO;
        for k in 0..5000u64 {
            now += Duration::from_micros((k * 7919) % 900);
            let at = limit.reserve(now);
            assert!(at >= now);
            sends.push(at);
            now = now.max(at);
        }
        let width = Duration::from_millis(100);
        let most = burst as usize + (rate * width.as_secs_f64()) as usize;
        for (i, &start) in sends.iter().enumerate() {
            let inside = sends[i..]
                .iter()
                .take_while(|&&t| t < start + width)
                .count();
            assert!(inside <= most, "{inside} sends in 100 ms from {start:?}");
        }
        // And the long-run rate is the limit.
        let span = (*sends.last().unwrap() - sends[0]).as_secs_f64();
        assert!((sends.len() - burst as usize) as f64 / span <= rate * (1.0 + 1e-9));
    }

    #[test]
    fn idle_time_banks_at_most_one_burst() {
        let mut limit = RateLimiter::new(10.0, 3).unwrap();
        limit.reserve(Duration::ZERO);
        let later = Duration::from_secs(60);
        let times: Vec<Duration> = (0..5).map(|_| limit.reserve(later)).collect();
        let step = Duration::from_millis(100);
        assert_eq!(
            times,
            vec![later, later, later, later + step, later + 2 * step]
        );
    }

    #[test]
    fn bad_limits_are_refused() {
        for rate in [0.0, -1.0, f64::NAN, f64::INFINITY, 2e9] {
            assert!(RateLimiter::new(rate, 1).is_err(), "{rate}");
        }
        assert_eq!(RateLimiter::new(1.0, 0).unwrap_err(), LimitError::Burst);
    }
}
