//! Each DOF's range, by which its raw channel values (pixels, metres, counts: any units) are
//! normalised for the learner: fixed by the configuration's `min`/`max`, or learned from the
//! demonstration itself.
//!
//! **Learned range.** The demonstration's extent is taken over the last `WINDOW_BLOCKS` blocks of
//! `BLOCK_TICKS` learner ticks: the *second* largest block maximum and the *second* smallest
//! block minimum, so that one glitch (a block with a wild value) moves nothing, while a real
//! change of the movement's size is adopted within the window. Before the first `WARMUP_BLOCKS`
//! blocks there is no range and the learner gets no demonstration (the ticks count as
//! settling). The normalisation `u = (raw − c) / h` puts the demonstration's extent at
//! `±fill`; its centre `c` and half-width `h` start at the first estimate and then follow later
//! ones smoothly (a first-order lag of time constant `settle_s`), so the learner's input, and
//! with it the learned y and the desired trajectory at the robot, never steps while the range
//! settles. The range is updated only by learner ticks with a demonstration, so it is frozen in
//! replay and hold: a replay maps as learning did, and a stored primitive (learned in these
//! normalised units) replays on the same workspace wherever it is loaded.

/// Learner ticks per block of the running extent.
pub const BLOCK_TICKS: u32 = 25;
/// Blocks in the window (16 × 25 ticks: 4 s at 100 Hz).
pub const WINDOW_BLOCKS: usize = 16;
/// Blocks before a first range is estimated (1 s at 100 Hz).
pub const WARMUP_BLOCKS: usize = 4;

/// A learned range's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoSettings {
    /// The fraction of the normalised range [−1, 1] the demonstration's extent spans.
    pub fill: f64,
    /// Time constant of the range's changes, s.
    pub settle_s: f64,
    /// The learner's tick, s.
    pub dt: f64,
}

/// A DOF's range learned from the demonstration.
#[derive(Debug, Clone)]
pub struct AutoRange {
    settings: AutoSettings,
    /// Per-tick weight of a new estimate, `1 − exp(−dt/settle_s)`.
    alpha: f64,
    lo: [f64; WINDOW_BLOCKS],
    hi: [f64; WINDOW_BLOCKS],
    /// Completed blocks kept (at most `WINDOW_BLOCKS`) and where the next one goes.
    blocks: usize,
    next: usize,
    /// The block being filled.
    block_lo: f64,
    block_hi: f64,
    in_block: u32,
    /// The normalisation in use, once there is one: (centre, half-width).
    current: Option<(f64, f64)>,
}

/// What a range did with one raw value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normalised {
    /// The normalised value.
    Value(f64),
    /// A learned range has no estimate yet: no demonstration at this tick.
    Settling,
    /// The raw value is not a finite number.
    NotFinite,
}

impl AutoRange {
    /// A range with no estimate.
    pub fn new(settings: AutoSettings) -> Self {
        Self {
            settings,
            alpha: 1.0 - (-settings.dt / settings.settle_s).exp(),
            lo: [0.0; WINDOW_BLOCKS],
            hi: [0.0; WINDOW_BLOCKS],
            blocks: 0,
            next: 0,
            block_lo: f64::INFINITY,
            block_hi: f64::NEG_INFINITY,
            in_block: 0,
            current: None,
        }
    }

    /// The normalisation in use, (centre, half-width) in the channel's units, once estimated.
    pub fn current(&self) -> Option<(f64, f64)> {
        self.current
    }

    /// Forgets everything (the device restarted: its units may have changed).
    pub fn reset(&mut self) {
        *self = Self::new(self.settings);
    }

    /// The extent over the window, robust to one wild block: (second smallest minimum, second
    /// largest maximum), or the extremes while fewer than three blocks are kept.
    fn extent(&self) -> (f64, f64) {
        let n = self.blocks;
        let second = |values: &[f64], better: fn(f64, f64) -> bool| {
            let (mut first, mut second) = (values[0], f64::NAN);
            for &v in &values[1..] {
                if better(v, first) {
                    second = first;
                    first = v;
                } else if second.is_nan() || better(v, second) {
                    second = v;
                }
            }
            if n >= 3 { second } else { first }
        };
        (
            second(&self.lo[..n], |a, b| a < b),
            second(&self.hi[..n], |a, b| a > b),
        )
    }

    /// The target normalisation of the window's extent.
    fn target(&self) -> (f64, f64) {
        let (lo, hi) = self.extent();
        let centre = 0.5 * (lo + hi);
        // A DOF that does not move maps to the centre: a floor relative to its magnitude keeps
        // the division finite without inventing a unit.
        let floor = 1e-9 * centre.abs().max(f64::MIN_POSITIVE.sqrt());
        let half = (0.5 * (hi - lo) / self.settings.fill).max(floor);
        (centre, half)
    }

    /// Takes one raw value of a learner tick with a demonstration and normalises it. Never
    /// allocates.
    pub fn push(&mut self, raw: f64) -> Normalised {
        if !raw.is_finite() {
            return Normalised::NotFinite;
        }
        self.block_lo = self.block_lo.min(raw);
        self.block_hi = self.block_hi.max(raw);
        self.in_block += 1;
        if self.in_block == BLOCK_TICKS {
            self.lo[self.next] = self.block_lo;
            self.hi[self.next] = self.block_hi;
            self.next = (self.next + 1) % WINDOW_BLOCKS;
            self.blocks = (self.blocks + 1).min(WINDOW_BLOCKS);
            self.block_lo = f64::INFINITY;
            self.block_hi = f64::NEG_INFINITY;
            self.in_block = 0;
        }
        if self.blocks < WARMUP_BLOCKS {
            return Normalised::Settling;
        }
        let (c, h) = self.target();
        let (centre, half) = match self.current {
            None => (c, h),
            Some((c0, h0)) => (c0 + self.alpha * (c - c0), h0 + self.alpha * (h - h0)),
        };
        self.current = Some((centre, half));
        Normalised::Value((raw - centre) / half)
    }
}

/// A DOF's range: fixed by the configuration, or learned.
#[derive(Debug, Clone)]
pub enum DofRange {
    /// `min` maps to −1, `max` to +1.
    Fixed {
        /// The value that maps to −1.
        min: f64,
        /// The value that maps to +1.
        max: f64,
    },
    /// Learned from the demonstration (boxed: its window is large beside a fixed range).
    Auto(Box<AutoRange>),
}

impl DofRange {
    /// Normalises one raw value of a learner tick with a demonstration (and, for a learned
    /// range, learns from it).
    pub fn push(&mut self, raw: f64) -> Normalised {
        match self {
            DofRange::Fixed { min, max } => {
                if raw.is_finite() {
                    Normalised::Value(2.0 * (raw - *min) / (*max - *min) - 1.0)
                } else {
                    Normalised::NotFinite
                }
            }
            DofRange::Auto(a) => a.push(raw),
        }
    }

    /// The range as (value at −1, value at +1), once known.
    pub fn bounds(&self) -> Option<(f64, f64)> {
        match self {
            DofRange::Fixed { min, max } => Some((*min, *max)),
            DofRange::Auto(a) => a.current().map(|(c, h)| (c - h, c + h)),
        }
    }

    /// Forgets a learned range (its device restarted).
    pub fn reset(&mut self) {
        if let DofRange::Auto(a) = self {
            a.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn settings() -> AutoSettings {
        AutoSettings {
            fill: 0.5,
            settle_s: 2.0,
            dt: DT,
        }
    }

    #[test]
    fn a_sinusoid_in_any_units_spans_the_fill_after_settling() {
        for (offset, amplitude) in [(960.0, 300.0), (0.0, 1e-3), (-5e6, 2e5)] {
            let mut r = AutoRange::new(settings());
            let mut last: Option<f64> = None;
            let mut max_step: f64 = 0.0;
            let mut extent: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..3000 {
                let t = k as f64 * DT;
                let raw = offset + amplitude * (std::f64::consts::TAU * 0.8 * t).sin();
                match r.push(raw) {
                    Normalised::Value(u) => {
                        if let Some(p) = last {
                            max_step = max_step.max((u - p).abs());
                        }
                        last = Some(u);
                        if t > 20.0 {
                            extent = (extent.0.min(u), extent.1.max(u));
                        }
                    }
                    Normalised::Settling => assert!(k < 4 * 25, "settling at tick {k}"),
                    Normalised::NotFinite => unreachable!(),
                }
            }
            // The true extent is ±amplitude: after settling it maps onto ±fill.
            assert!(
                (extent.0 + 0.5).abs() < 0.01 && (extent.1 - 0.5).abs() < 0.01,
                "{offset}, {amplitude}: {extent:?}"
            );
            // The normalised signal never steps: at most the sinusoid's own largest step at the
            // largest gain the range ever had (a first estimate from part of a period).
            assert!(max_step < 0.1, "{offset}, {amplitude}: step {max_step}");
        }
    }

    #[test]
    fn one_glitch_moves_nothing_and_a_real_change_is_adopted_smoothly() {
        let mut r = AutoRange::new(settings());
        let wave = |k: usize| 100.0 * (std::f64::consts::TAU * 1.0 * k as f64 * DT).sin();
        for k in 0..1000 {
            r.push(wave(k));
        }
        let before = r.current().unwrap();
        assert!((before.1 - 200.0).abs() < 2.0, "{before:?}");
        // One wild sample: its block is the one left out.
        assert!(matches!(r.push(1e9), Normalised::Value(u) if u > 1e6));
        for k in 1001..1500 {
            r.push(wave(k));
        }
        let after = r.current().unwrap();
        assert!((after.1 - before.1).abs() < 1.0, "{before:?} → {after:?}");
        // The movement becomes three times larger: the half-width follows within the window and
        // the settling time, never by more than alpha of the gap per tick.
        let mut previous = after.1;
        for k in 1500..4000 {
            r.push(3.0 * wave(k));
            let h = r.current().unwrap().1;
            assert!(
                h - previous <= r.alpha * (600.0 - previous) + 1e-9,
                "tick {k}"
            );
            previous = h;
        }
        assert!((previous - 600.0).abs() < 6.0, "{previous}");
    }

    #[test]
    fn a_still_dof_maps_to_the_centre_and_non_finite_values_are_refused() {
        let mut r = DofRange::Auto(Box::new(AutoRange::new(settings())));
        for _ in 0..200 {
            r.push(42.0);
        }
        assert_eq!(r.push(42.0), Normalised::Value(0.0));
        assert_eq!(r.push(f64::NAN), Normalised::NotFinite);
        let mut fixed = DofRange::Fixed {
            min: 0.0,
            max: 100.0,
        };
        assert_eq!(fixed.push(75.0), Normalised::Value(0.5));
        assert_eq!(fixed.bounds(), Some((0.0, 100.0)));
        assert_eq!(fixed.push(f64::INFINITY), Normalised::NotFinite);
    }
}
