//! Phase arithmetic, and the short history of ticks that pairs delayed derivatives with the phase
//! and kernel activations of their instant.

use std::f64::consts::{PI, TAU};

/// Wraps a phase into [0, 2π).
///
/// Phases move by a fraction of a turn per tick, so one addition or subtraction is the common
/// case; `rem_euclid` (an `fmod` call) is kept for larger excursions.
#[inline]
pub fn wrap(phi: f64) -> f64 {
    let w = if phi >= TAU {
        phi - TAU
    } else if phi < 0.0 {
        phi + TAU
    } else {
        return phi;
    };
    if (0.0..TAU).contains(&w) {
        w
    } else {
        let w = phi.rem_euclid(TAU);
        // rem_euclid can return TAU itself for tiny negative inputs.
        if w >= TAU { 0.0 } else { w }
    }
}

/// Wraps a phase difference into (−π, π].
#[inline]
pub fn wrap_pi(d: f64) -> f64 {
    let w = wrap(d + PI) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// One tick's clock state as the output systems saw it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ClockSample {
    /// Φ at the middle of the tick.
    pub phase: f64,
    /// Ω during the tick.
    pub omega: f64,
    /// Whether the canonical system was locked.
    pub locked: bool,
    /// Whether Φ followed the canonical system's phase (was not catching up with it).
    pub tracking: bool,
}

/// The records of the last `capacity` ticks in a ring, overwritten in place.
#[derive(Debug, Clone)]
pub struct History<T> {
    ring: Box<[T]>,
    head: usize,
}

impl<T: Clone> History<T> {
    /// A history of `capacity` ≥ 1 records, all `init` until written.
    pub fn new(capacity: usize, init: T) -> Self {
        Self {
            ring: vec![init; capacity.max(1)].into(),
            head: 0,
        }
    }

    /// The number of records held.
    pub fn capacity(&self) -> usize {
        self.ring.len()
    }

    /// Makes the oldest record the newest and returns it, to be overwritten in place.
    pub fn advance(&mut self) -> &mut T {
        self.head += 1;
        if self.head == self.ring.len() {
            self.head = 0;
        }
        &mut self.ring[self.head]
    }

    /// The record of `ago` ticks before the newest (0: the newest).
    pub fn get(&self, ago: usize) -> &T {
        let n = self.ring.len();
        assert!(ago < n, "history holds {n} records, asked for {ago} ago");
        let i = if self.head >= ago {
            self.head - ago
        } else {
            self.head + n - ago
        };
        &self.ring[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps() {
        assert_eq!(wrap(-1e-300), 0.0);
        assert!((wrap(-0.5) - (TAU - 0.5)).abs() < 1e-15);
        assert!((wrap(7.0) - (7.0 - TAU)).abs() < 1e-15);
        assert!((wrap_pi(3.5) - (3.5 - TAU)).abs() < 1e-15);
        assert!((wrap(-100.0) - (-100.0f64).rem_euclid(TAU)).abs() < 1e-12);
        assert!((wrap(1e6) - 1e6f64.rem_euclid(TAU)).abs() < 1e-9);
        assert_eq!(wrap(TAU), 0.0);
        assert_eq!(wrap_pi(PI), PI);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-15);
    }

    #[test]
    fn history_returns_what_was_pushed() {
        let mut h = History::new(4, ClockSample::default());
        for i in 0..10 {
            *h.advance() = ClockSample {
                phase: i as f64,
                omega: 0.0,
                locked: true,
                tracking: true,
            };
        }
        assert_eq!(h.get(0).phase, 9.0);
        assert_eq!(h.get(3).phase, 6.0);
    }
}
