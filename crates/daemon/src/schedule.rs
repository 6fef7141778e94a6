//! The loop's schedule: absolute deadlines on a fixed grid, and the overrun policy. Pure: the
//! caller passes the clock's readings, so tests drive it with any sequence of wake-up times.
//!
//! Deadlines are `k · period + offset` on the monotonic clock (the offset keeps them away from
//! round milliseconds, where other processes' timers cluster). **Overrun policy, the only one:**
//! when a wake-up comes after one or more later deadlines have already passed (a host pause, a
//! slow tick), those deadlines are skipped — never run in a burst. The wake-up runs as the tick of
//! the latest grid point that has passed, counts one overrun and the number of deadlines skipped
//! (missed ticks), and the next deadline is the next grid point, so the grid's phase never drifts.
//! The learner, which must not lose time, catches the skipped ticks up from buffered input (see
//! [`crate::controller`]); the robot still gets exactly one target per wake-up.

/// One wake-up of the loop, as the schedule judged it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wake {
    /// The grid time this wake-up runs as (ns): the latest deadline at or before `now`.
    pub tick_time: u64,
    /// Deadlines skipped since the previous wake-up (0 when on time).
    pub missed: u64,
    /// How late the wake-up is after the deadline it slept for (ns).
    pub lateness: u64,
    /// Time since the previous wake-up (ns); 0 for the first.
    pub period: u64,
}

/// Absolute deadlines every `period` ns at `offset` past each multiple of the period.
#[derive(Debug, Clone)]
pub struct Schedule {
    period: u64,
    offset: u64,
    next: u64,
    last_wake: Option<u64>,
}

impl Schedule {
    /// A schedule whose first deadline is the first grid point at least one period after `now`.
    pub fn new(period_ns: u64, offset_ns: u64, now: u64) -> Self {
        assert!(
            period_ns > 0 && offset_ns < period_ns,
            "offset within the period"
        );
        let base = now + period_ns;
        let k = base.saturating_sub(offset_ns).div_ceil(period_ns);
        Self {
            period: period_ns,
            offset: offset_ns,
            next: k * period_ns + offset_ns,
            last_wake: None,
        }
    }

    /// The period (ns).
    pub fn period(&self) -> u64 {
        self.period
    }

    /// The next deadline (ns).
    pub fn deadline(&self) -> u64 {
        self.next
    }

    /// Judges a wake-up at `now` (normally at or just after [`deadline`](Self::deadline); an
    /// early one counts as on time) and moves the deadline on.
    pub fn wake(&mut self, now: u64) -> Wake {
        let deadline = self.next;
        let late = now.saturating_sub(deadline);
        let missed = late / self.period;
        let tick_time = deadline + missed * self.period;
        self.next = tick_time + self.period;
        let period = self.last_wake.map_or(0, |t| now.saturating_sub(t));
        self.last_wake = Some(now);
        Wake {
            tick_time,
            missed,
            lateness: late,
            period,
        }
    }

    /// The grid offset (ns).
    pub fn offset(&self) -> u64 {
        self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn deadlines_are_on_the_grid_with_the_offset() {
        let mut s = Schedule::new(10 * MS, 370_000, 123 * MS + 5);
        assert_eq!(s.deadline(), 140 * MS + 370_000);
        let w = s.wake(140 * MS + 370_000 + 20_000);
        assert_eq!((w.missed, w.lateness, w.period), (0, 20_000, 0));
        assert_eq!(w.tick_time, 140 * MS + 370_000);
        assert_eq!(s.deadline(), 150 * MS + 370_000);
    }

    #[test]
    fn a_late_wake_up_skips_whole_periods_and_keeps_the_phase() {
        let mut s = Schedule::new(10 * MS, 0, 0);
        assert_eq!(s.deadline(), 10 * MS);
        s.wake(10 * MS);
        // A 53 ms host pause: the deadlines 20 to 60 ms are skipped; the wake-up runs as 70 ms.
        let w = s.wake(20 * MS + 53 * MS);
        assert_eq!((w.missed, w.tick_time), (5, 70 * MS));
        assert_eq!(w.period, 63 * MS);
        assert_eq!(s.deadline(), 80 * MS);
        // An early wake-up (spurious) is on time and does not move the grid.
        let w = s.wake(79 * MS);
        assert_eq!((w.missed, w.lateness, w.tick_time), (0, 0, 80 * MS));
        assert_eq!(s.deadline(), 90 * MS);
    }
}
