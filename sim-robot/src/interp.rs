//! Turning 100 Hz targets into a 1 kHz reference: one segment per target, from where the
//! reference is to the new target, over one target period.
//!
//! When target `k` (position `p_k`, velocity `v_k`) is accepted at time `s₀`, a new segment
//! starts from the reference's current position and velocity `(r₀, ṙ₀)` and ends at `p_k` one
//! target period `T` later (10 ms at 100 Hz):
//!
//! * **Linear**: `r(s) = r₀ + (p_k − r₀)·σ`, `ṙ = (p_k − r₀)/T`, with `σ = (s − s₀)/T`. The
//!   velocity jumps at each segment; `v_k` is not used.
//! * **Cubic Hermite** (the default): the cubic with `r(s₀) = r₀`, `ṙ(s₀) = ṙ₀`, `r(s₀+T) = p_k`,
//!   `ṙ(s₀+T) = v_k`. Position and velocity are continuous (C¹) whatever the targets' timing.
//!   `v_k` is the target's velocity when it carries one, else the backward difference of the
//!   last two targets.
//!
//! **Delay.** Either way the reference reaches `p_k` one period after `p_k` arrives, so in
//! steady state it is the target stream delayed by exactly `T` (10 ms), plus the network's
//! latency. Between samples, Hermite with the daemon's velocities reproduces a smooth movement
//! almost exactly (for a sine of frequency f the error is of order `(2πfT)⁴/384` of the
//! amplitude: 4·10⁻⁸ at 1 Hz); linear cuts the corners (`(2πfT)²/8`: 4.9·10⁻⁴ at 1 Hz).
//!
//! Starting every segment from the current reference, rather than from the previous target,
//! keeps the reference continuous when a target comes early, late or twice.
//!
//! **Extrapolation.** Past the segment's end with no new target, the reference continues in a
//! straight line at the end velocity (`v_k`, or the last segment's slope for linear).

use serde::{Deserialize, Serialize};

use crate::servo::SetPoint;

/// How targets are interpolated; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Straight lines from the reference to each target.
    Linear,
    /// Cubic Hermite segments matching position and velocity at both ends.
    #[default]
    Hermite,
}

/// One joint's current segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    kind: Interpolation,
    /// Duration T (s), > 0.
    duration: f64,
    p0: f64,
    v0: f64,
    p1: f64,
    v1: f64,
}

impl Segment {
    /// A segment from `from` to position `to` with velocity `to_velocity` (ignored by
    /// [`Interpolation::Linear`]), `duration` seconds (> 0) later.
    pub fn new(
        kind: Interpolation,
        duration: f64,
        from: SetPoint,
        to: f64,
        to_velocity: f64,
    ) -> Self {
        let v1 = match kind {
            Interpolation::Linear => (to - from.position) / duration,
            Interpolation::Hermite => to_velocity,
        };
        Self {
            kind,
            duration,
            p0: from.position,
            v0: from.velocity,
            p1: to,
            v1,
        }
    }

    /// A segment that stays at `position` forever.
    pub fn hold(position: f64) -> Self {
        Self {
            kind: Interpolation::Linear,
            duration: 1.0,
            p0: position,
            v0: 0.0,
            p1: position,
            v1: 0.0,
        }
    }

    /// The largest speed on the segment itself (rad/s), not counting extrapolation beyond it.
    /// A Hermite segment can be faster inside than at either end.
    pub fn max_speed(&self) -> f64 {
        let ends = self.v0.abs().max(self.v1.abs());
        match self.kind {
            Interpolation::Linear => ((self.p1 - self.p0) / self.duration).abs(),
            Interpolation::Hermite => {
                // ṙ(s) = a·s² + b·s + c on s ∈ [0, 1]: the vertex is the only interior extremum.
                let m = (self.p1 - self.p0) / self.duration;
                let a = -6.0 * m + 3.0 * self.v0 + 3.0 * self.v1;
                let b = 6.0 * m - 4.0 * self.v0 - 2.0 * self.v1;
                let vertex = if a != 0.0 { -b / (2.0 * a) } else { -1.0 };
                if (0.0..=1.0).contains(&vertex) {
                    let v = a * vertex * vertex + b * vertex + self.v0;
                    ends.max(v.abs())
                } else {
                    ends
                }
            }
        }
    }

    /// How long the segment takes to reach its target (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The target position.
    pub fn target(&self) -> f64 {
        self.p1
    }

    /// The velocity at the end, which extrapolation continues with.
    pub fn end_velocity(&self) -> f64 {
        self.v1
    }

    /// The reference `elapsed` seconds after the segment's start: on the segment within its
    /// duration, extrapolated in a straight line at the end velocity after it, and the start
    /// before it.
    pub fn sample(&self, elapsed: f64) -> SetPoint {
        if elapsed <= 0.0 {
            return SetPoint {
                position: self.p0,
                velocity: self.v0,
            };
        }
        if elapsed >= self.duration {
            return SetPoint {
                position: self.p1 + self.v1 * (elapsed - self.duration),
                velocity: self.v1,
            };
        }
        let h = self.duration;
        let s = elapsed / h;
        match self.kind {
            Interpolation::Linear => SetPoint {
                position: self.p0 + (self.p1 - self.p0) * s,
                velocity: (self.p1 - self.p0) / h,
            },
            Interpolation::Hermite => {
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                let d00 = 6.0 * s2 - 6.0 * s;
                let d10 = 3.0 * s2 - 4.0 * s + 1.0;
                let d01 = -6.0 * s2 + 6.0 * s;
                let d11 = 3.0 * s2 - 2.0 * s;
                SetPoint {
                    position: h00 * self.p0 + h10 * h * self.v0 + h01 * self.p1 + h11 * h * self.v1,
                    velocity: (d00 * self.p0 + d01 * self.p1) / h + d10 * self.v0 + d11 * self.v1,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sp(position: f64, velocity: f64) -> SetPoint {
        SetPoint { position, velocity }
    }

    #[test]
    fn hermite_matches_both_ends_and_extrapolates_linearly() {
        let seg = Segment::new(Interpolation::Hermite, 0.01, sp(0.2, -1.0), 0.3, 2.0);
        let a = seg.sample(0.0);
        assert!((a.position - 0.2).abs() < 1e-15 && (a.velocity + 1.0).abs() < 1e-12);
        let b = seg.sample(0.01);
        assert!((b.position - 0.3).abs() < 1e-12 && (b.velocity - 2.0).abs() < 1e-9);
        let c = seg.sample(0.02);
        assert!((c.position - 0.32).abs() < 1e-12 && (c.velocity - 2.0).abs() < 1e-12);
        // The velocity is the derivative of the position.
        for k in 1..100 {
            let t = 0.0001 * k as f64;
            let d = (seg.sample(t + 1e-7).position - seg.sample(t - 1e-7).position) / 2e-7;
            assert!((d - seg.sample(t).velocity).abs() < 1e-5, "{t}");
        }
    }

    #[test]
    fn hermite_reproduces_a_cubic_exactly() {
        // x(t) = t³ − t on [0.3, 0.31].
        let x = |t: f64| t * t * t - t;
        let v = |t: f64| 3.0 * t * t - 1.0;
        let seg = Segment::new(
            Interpolation::Hermite,
            0.01,
            sp(x(0.3), v(0.3)),
            x(0.31),
            v(0.31),
        );
        for k in 0..=10 {
            let t = 0.3 + 0.001 * k as f64;
            assert!((seg.sample(t - 0.3).position - x(t)).abs() < 1e-14);
        }
    }

    #[test]
    fn linear_is_a_straight_line_at_the_chord_velocity() {
        let seg = Segment::new(Interpolation::Linear, 0.01, sp(0.0, 5.0), 0.01, 123.0);
        assert!((seg.sample(0.005).position - 0.005).abs() < 1e-15);
        assert!((seg.sample(0.005).velocity - 1.0).abs() < 1e-12);
        assert!((seg.end_velocity() - 1.0).abs() < 1e-12);
        assert!((seg.sample(0.02).position - 0.02).abs() < 1e-15);
    }

    #[test]
    fn max_speed_finds_the_interior_peak_of_a_hermite_segment() {
        // From rest to 5 rad/s over a chord of 5 rad/s: the cubic peaks at 20/3 rad/s inside.
        let seg = Segment::new(Interpolation::Hermite, 0.01, sp(0.0, 0.0), 0.05, 5.0);
        let sampled = (0..=1000)
            .map(|k| seg.sample(0.01 * k as f64 / 1000.0).velocity.abs())
            .fold(0.0, f64::max);
        assert!(
            (seg.max_speed() - sampled).abs() < 1e-5,
            "{} vs {sampled}",
            seg.max_speed()
        );
        assert!((seg.max_speed() - 20.0 / 3.0).abs() < 1e-9);
        let line = Segment::new(Interpolation::Linear, 0.01, sp(0.0, 9.0), -0.03, 0.0);
        assert!((line.max_speed() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn hold_stays_put() {
        let seg = Segment::hold(0.7);
        for t in [-1.0, 0.0, 0.5, 100.0] {
            assert_eq!(seg.sample(t), sp(0.7, 0.0));
        }
    }
}
