//! The tempo a replay continues at: the rate at which a clock's phase advanced while it was
//! locked, averaged over its last [`TEMPO_PERIODS`] periods.
//!
//! A person's tempo, a heart's rate, wanders from cycle to cycle by several per cent, and the
//! canonical system follows it closely (it must, to learn the shape). What a replay should
//! continue at is the demonstration's tempo over its last few cycles: the number of cycles the
//! phase made, divided by the time it took. Φ is unwrapped over the locked ticks only, so the
//! ticks before a lock, and those while it was lost, count for neither cycles nor time.

use crate::phase::{History, wrap_pi};
use std::f64::consts::TAU;

/// The periods a replay's tempo is averaged over.
pub const TEMPO_PERIODS: f64 = 8.0;

/// Φ of a clock's locked ticks, unwrapped, over its last [`TEMPO_PERIODS`] periods.
#[derive(Debug, Clone)]
pub struct Tempo {
    /// Unwrapped Φ after each locked tick.
    unwrapped: History<f64>,
    /// Locked ticks recorded (the history's valid length, up to its capacity).
    count: usize,
    /// Φ at the previous locked tick, while the lock lasts.
    last: Option<f64>,
    dt: f64,
}

impl Tempo {
    /// Room for [`TEMPO_PERIODS`] periods of `longest_period` s, at ticks of `dt` s.
    pub fn new(longest_period: f64, dt: f64) -> Self {
        let capacity = (TEMPO_PERIODS * longest_period / dt).ceil() as usize + 1;
        Self {
            unwrapped: History::new(capacity, 0.0),
            count: 0,
            last: None,
            dt,
        }
    }

    /// Records a tick: Φ after it, in [0, 2π), and whether the clock was locked. An unlocked tick
    /// interrupts the record without ending it (the next locked tick continues from its own Φ).
    pub fn push(&mut self, phase: f64, locked: bool) {
        if !locked {
            self.last = None;
            return;
        }
        let Some(last) = self.last.replace(phase) else {
            // The first locked tick after an interruption only marks where Φ resumes.
            return;
        };
        let previous = *self.unwrapped.get(0);
        *self.unwrapped.advance() = previous + wrap_pi(phase - last);
        self.count += 1;
    }

    /// Forgets the record (the fundamental changed: the cycles recorded were of another one).
    pub fn clear(&mut self) {
        self.count = 0;
        self.last = None;
    }

    /// The mean rate of Φ over the last [`TEMPO_PERIODS`] periods at `omega` (or over all locked
    /// ticks recorded, if fewer), rad/s; None before a whole period was recorded.
    pub fn mean(&self, omega: f64) -> Option<f64> {
        if omega.is_nan() || omega <= 0.0 {
            return None;
        }
        let period = TAU / omega / self.dt;
        let capacity = self.count.min(self.unwrapped.capacity());
        let ticks = ((TEMPO_PERIODS * period).round() as usize).min(capacity.saturating_sub(1));
        if (ticks as f64) < period {
            return None;
        }
        let cycles = *self.unwrapped.get(0) - *self.unwrapped.get(ticks);
        Some(cycles / (ticks as f64 * self.dt))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase::wrap;

    /// A phase that wanders around a mean rate: the mean is the cycles over the time.
    #[test]
    fn the_mean_is_the_cycles_over_the_time_of_the_last_periods() {
        let dt = 0.01;
        let mut tempo = Tempo::new(4.0, dt);
        let omega = TAU * 0.8;
        let mut phi = 0.0;
        // 20 s at a rate wandering ±10 % over 3 s, then 12 s at exactly ω: the last 8 periods
        // (10 s) are the steady part.
        let steps = 3200;
        for k in 0..steps {
            let t = k as f64 * dt;
            let rate = if t < 20.0 {
                omega * (1.0 + 0.1 * (TAU * t / 3.0).sin())
            } else {
                omega
            };
            phi = wrap(phi + rate * dt);
            tempo.push(phi, true);
        }
        let mean = tempo.mean(omega).unwrap();
        assert!((mean / omega - 1.0).abs() < 1e-9, "{mean} vs {omega}");
    }

    #[test]
    fn unlocked_ticks_count_for_nothing_and_a_short_record_gives_none() {
        let dt = 0.01;
        let mut tempo = Tempo::new(4.0, dt);
        let omega = TAU;
        let mut phi = 0.0;
        assert_eq!(tempo.mean(omega), None);
        for k in 0..2000 {
            // Unlocked half of the time, at another rate.
            let locked = (k / 100) % 2 == 0;
            phi = wrap(phi + if locked { omega } else { 3.0 * omega } * dt);
            tempo.push(phi, locked);
        }
        let mean = tempo.mean(omega).unwrap();
        assert!((mean / omega - 1.0).abs() < 1e-9, "{mean}");
        tempo.clear();
        for _ in 0..50 {
            phi = wrap(phi + omega * dt);
            tempo.push(phi, true);
        }
        assert_eq!(tempo.mean(omega), None, "half a period is not a tempo");
    }
}
