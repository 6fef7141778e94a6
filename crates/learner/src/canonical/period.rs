//! A supervisor of the period: an on-line, YIN-style estimate of the fundamental period on a few
//! seconds of input, independent of any oscillator's state.
//!
//! It takes the raw input: d' is a ratio of differences, so neither the units nor an offset
//! change it, and a time-invariant input is what the difference function needs (normalising by
//! running statistics that are still settling would make a periodic input look aperiodic).
//!
//! The input is decimated by `D` (two cascaded box filters of D samples, then one sample in D),
//! and for every lag τ = 1..L (decimated samples) the difference function
//! d(τ) = Σ_j ρ^{n−j} (x_j − x_{j−τ})² is kept up to date with exponential forgetting ρ, at a
//! cost of L multiply-adds per decimated sample. Every few decimated samples the cumulative-mean
//! normalised difference d'(τ) = d(τ) τ / Σ_{k ≤ τ} d(k) is searched (de Cheveigné and Kawahara
//! 2002): the period is the first lag whose d' dips below the threshold, refined by parabolic
//! interpolation. Taking the first dip rather than the deepest is what prefers the fundamental
//! over its multiples; d' at that lag is the aperiodicity (0: exactly periodic; about 1: noise).
//! The period is then measured again at the dip of its highest multiple in range, k times more
//! finely: a 5 Hz fundamental spans only 5 decimated samples, its twentieth multiple 100.

use crate::isa::{Isa, dispatch};

/// When two dips of d' repeat as well as each other: the shortest lag among the dips that repeat
/// as well as the deepest is the period. A signal that repeats approximately at one period and
/// exactly at a multiple of it (a walk's steps and its strides) reads as the multiple when the
/// multiple's dip is deeper by more than the margin.
///
/// A clean input's d' is near 0 at every multiple of its period and differs between them by
/// the lag's quantisation: its margin is absolute ([`MARGIN`]). A person's or a heart's d' is
/// large at every multiple (no two cycles alike): its margin is relative ([`RELATIVE_MARGIN`]
/// of the deepest, plus [`FLOOR`]). Hysteresis about the period chosen last ([`HOLD`], of the
/// same kind) keeps a reading near the boundary from alternating between a period and its
/// multiple: it is kept while it repeats within the margin plus the hysteresis, and left for a
/// shorter one only when that repeats within the margin less the hysteresis.
pub const MARGIN: f64 = 0.1;
/// The absolute hysteresis of [`MARGIN`].
pub const HOLD: f64 = 0.05;
/// The relative margin, of the deepest dip's d'.
pub const RELATIVE_MARGIN: f64 = 0.15;
/// The relative hysteresis of [`RELATIVE_MARGIN`].
pub const RELATIVE_HOLD: f64 = 0.05;
/// The absolute part of the relative margin: d' below it is as good as exact.
pub const FLOOR: f64 = 0.02;

/// Which margin a supervisor judges dips by (see [`MARGIN`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Margin {
    /// [`MARGIN`] and [`HOLD`], absolute: for clean input.
    Absolute,
    /// [`RELATIVE_MARGIN`] and [`RELATIVE_HOLD`] of the deepest dip, plus [`FLOOR`]: for input
    /// whose cycles all differ.
    Relative,
}

impl Margin {
    /// The largest d' that repeats as well as `deepest`, with the hysteresis `hold` (−1, 0, +1).
    fn bound(self, deepest: f64, hold: f64) -> f64 {
        match self {
            Margin::Absolute => deepest + MARGIN + hold * HOLD,
            Margin::Relative => deepest * (1.0 + RELATIVE_MARGIN + hold * RELATIVE_HOLD) + FLOOR,
        }
    }
}

/// The supervisor evaluates its estimate every this many seconds.
pub const EVALUATION_INTERVAL: f64 = 0.2;

/// 2⁻⁵⁴: 1 − x rounds to exactly 1 for any x below it.
const NEGLIGIBLE_BESIDE_ONE: f64 = f64::EPSILON / 4.0;

/// What the supervisor concludes from the last few seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodEstimate {
    /// The fundamental period, s; None while nothing periodic is found.
    pub period: Option<f64>,
    /// d' at the chosen lag (or the smallest d' when none is below the threshold): 0 is exactly
    /// periodic, about 1 is white noise.
    pub aperiodicity: f64,
    /// Mean of d(τ) over the lags, relative to twice the input's variance: about 1 for a moving
    /// signal, near 0 for a constant.
    pub activity: f64,
}

/// The incremental YIN estimator.
#[derive(Debug, Clone)]
pub struct PeriodSupervisor {
    decimation: usize,
    dt_dec: f64,
    started: bool,
    /// Two cascaded box filters of `decimation` samples: rings and running sums.
    box1: Box<[f64]>,
    box2: Box<[f64]>,
    sums: [f64; 2],
    head: usize,
    tick: usize,
    /// d(τ) of the decimated samples.
    differences: Differences,
    /// Exponentially weighted sums of x and x² and their weight, for the variance.
    sum_x: f64,
    sum_x2: f64,
    weight: f64,
    rho: f64,
    min_lag: usize,
    threshold: f64,
    margin: Margin,
    evaluate_every: usize,
    since_evaluation: usize,
    /// Scratch for d' and for the running sums of d(τ) it is relative to.
    dn: Box<[f64]>,
    running: Box<[f64]>,
    estimate: PeriodEstimate,
}

impl PeriodSupervisor {
    /// A supervisor for periods in [`min_period`, `max_period`] s of a signal sampled every `dt`,
    /// decimated by `decimation`, with a forgetting time constant `window` s and YIN `threshold`.
    pub fn new(
        dt: f64,
        decimation: usize,
        min_period: f64,
        max_period: f64,
        window: f64,
        threshold: f64,
    ) -> Self {
        assert!(decimation >= 1 && min_period > 0.0 && max_period > min_period && window > 0.0);
        let dt_dec = dt * decimation as f64;
        // One lag beyond the longest period so that its dip has a right-hand neighbour.
        let lags = (max_period / dt_dec).ceil() as usize + 2;
        let min_lag = ((min_period / dt_dec).floor() as usize).max(2);
        Self {
            decimation,
            dt_dec,
            started: false,
            box1: vec![0.0; decimation].into(),
            box2: vec![0.0; decimation].into(),
            sums: [0.0; 2],
            head: 0,
            tick: 0,
            differences: Differences::new(lags),
            sum_x: 0.0,
            sum_x2: 0.0,
            weight: 0.0,
            rho: (-dt_dec / window).exp(),
            min_lag,
            threshold,
            margin: Margin::Absolute,
            evaluate_every: ((EVALUATION_INTERVAL / dt_dec).round() as usize).max(1),
            since_evaluation: 0,
            dn: vec![0.0; lags].into(),
            running: vec![0.0; lags].into(),
            estimate: PeriodEstimate {
                period: None,
                aperiodicity: 1.0,
                activity: 0.0,
            },
        }
    }

    /// The same supervisor judging dips by `margin`.
    pub fn with_margin(mut self, margin: Margin) -> Self {
        self.margin = margin;
        self
    }

    /// The estimate before anything was found.
    pub const NONE: PeriodEstimate = PeriodEstimate {
        period: None,
        aperiodicity: 1.0,
        activity: 0.0,
    };

    /// The latest estimate.
    pub fn estimate(&self) -> PeriodEstimate {
        self.estimate
    }

    /// Sets the forgetting time constant, s (to follow the period found: a few periods long).
    pub fn set_window(&mut self, window: f64) {
        self.rho = (-self.dt_dec / window).exp();
    }

    /// Forgets everything.
    pub fn reset(&mut self) {
        self.started = false;
        self.box1.fill(0.0);
        self.box2.fill(0.0);
        self.sums = [0.0; 2];
        self.tick = 0;
        self.differences.reset();
        (self.sum_x, self.sum_x2, self.weight) = (0.0, 0.0, 0.0);
        self.estimate = PeriodEstimate {
            period: None,
            aperiodicity: 1.0,
            activity: 0.0,
        };
    }

    /// Adds one input sample; returns true when the estimate was re-evaluated.
    #[inline]
    pub fn push(&mut self, u: f64) -> bool {
        let n = self.decimation as f64;
        if !self.started {
            // Start the filters at the first sample, not from zero: no start-up step.
            self.started = true;
            self.box1.fill(u);
            self.box2.fill(u);
            self.sums = [n * u, n * u];
        }
        // Two box filters of D samples: a triangular low-pass against aliasing.
        self.sums[0] += u - self.box1[self.head];
        self.box1[self.head] = u;
        let stage1 = self.sums[0] / n;
        self.sums[1] += stage1 - self.box2[self.head];
        self.box2[self.head] = stage1;
        self.head += 1;
        if self.head == self.decimation {
            self.head = 0;
        }
        self.tick += 1;
        if self.tick < self.decimation {
            return false;
        }
        self.tick = 0;
        self.add_decimated(self.sums[1] / n)
    }

    fn add_decimated(&mut self, x: f64) -> bool {
        self.differences.push(x, self.rho);
        self.sum_x = self.rho * self.sum_x + x;
        self.sum_x2 = self.rho * self.sum_x2 + x * x;
        self.weight = self.rho * self.weight + 1.0;
        self.since_evaluation += 1;
        // Evaluate once there are two of the shortest periods; lags beyond half the history are
        // not looked at until there is data for them.
        if self.since_evaluation >= self.evaluate_every
            && self.differences.count() >= 4 * self.min_lag
        {
            self.since_evaluation = 0;
            self.evaluate();
            return true;
        }
        false
    }

    /// The lag of the dip at index i (lag i + 1), refined by a parabola through its neighbours.
    fn dip(&self, i: usize) -> f64 {
        let (a, b, c) = (self.dn[i - 1], self.dn[i], self.dn[i + 1]);
        let denominator = a - 2.0 * b + c;
        let shift = if denominator > 0.0 {
            (0.5 * (a - c) / denominator).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        i as f64 + 1.0 + shift
    }

    /// The lag index of the period and d' there, by the rule of the module's documentation: of
    /// the dips of d' (its local minima at lags of at least the shortest period) below the
    /// threshold, the shortest that repeats as well as the deepest by the supervisor's
    /// [`Margin`], with its hysteresis about the period chosen at the last evaluation. Without a dip below the
    /// threshold: no period, and the smallest d' as the aperiodicity.
    fn choose(&self, lags: usize) -> (Option<usize>, f64) {
        let dn = &self.dn[..lags];
        let lo = self.min_lag - 1;
        let is_dip = |i: usize| i > lo && i + 1 < lags && dn[i] <= dn[i - 1] && dn[i] < dn[i + 1];
        let deepest = (lo..lags.saturating_sub(1)).min_by(|&a, &b| dn[a].total_cmp(&dn[b]));
        let Some(deepest) = deepest else {
            return (None, 1.0);
        };
        let floor = dn[deepest];
        if floor >= self.threshold {
            return (None, floor);
        }
        // The deepest dip itself (the minimum over the range may sit at its edge).
        let best = (lo..lags)
            .filter(|&i| is_dip(i) && dn[i] < self.threshold)
            .min_by(|&a, &b| dn[a].total_cmp(&dn[b]));
        let Some(best) = best else {
            return (None, floor);
        };
        let good = |i: usize, hold: f64| is_dip(i) && dn[i] <= self.margin.bound(dn[best], hold);
        let shortest = (lo..lags).find(|&i| good(i, 0.0)).unwrap_or(best);
        // Hysteresis about the previous reading: it is kept while it repeats within the margin
        // plus the hysteresis, unless a shorter period repeats within the margin less it (the
        // previous reading was a multiple of that one).
        if let Some(previous) = self.estimate.period {
            let lag = previous / self.dt_dec;
            let near =
                ((0.85 * lag) as usize).max(lo + 1)..=((1.15 * lag).ceil() as usize).min(lags - 1);
            let held = near
                .filter(|&i| good(i, 1.0))
                .min_by(|&a, &b| dn[a].total_cmp(&dn[b]));
            if let Some(i) = held {
                let shorter = (lo..i).find(|&j| (j as f64) < 0.85 * i as f64 && good(j, -1.0));
                let chosen = shorter.unwrap_or(i);
                return (Some(chosen), dn[chosen]);
            }
        }
        (Some(shortest), dn[shortest])
    }

    fn evaluate(&mut self) {
        // Lags up to two thirds of the history: each lag's sum is divided by the weight of the
        // terms it has summed, (1 − ρ^m)/(1 − ρ) after m terms, so that a long lag with fewer terms
        // so far is compared fairly.
        let lags = self
            .differences
            .lags()
            .min(2 * self.differences.count() / 3);
        // ρ^m for lag 1, then one factor 1/ρ fewer per lag (m falls by one).
        let mut rho_m =
            crate::fastmath::exp(self.differences.count().saturating_sub(1) as f64 * self.rho.ln());
        let (inv_rho, one_minus_rho) = (1.0 / self.rho, 1.0 - self.rho);
        // First d(τ) / weight and its running sum (serial), then d' = d τ / Σ (lag by lag, on
        // vectors): one division in each loop.
        let differences = &self.differences.d()[..lags];
        let (dn, sums) = (&mut self.dn[..lags], &mut self.running[..lags]);
        let mut cumulative = 0.0;
        for (tau, ((&d, dn), sum)) in differences
            .iter()
            .zip(dn.iter_mut())
            .zip(sums.iter_mut())
            .enumerate()
        {
            // 1 − ρ^m rounds to exactly 1 below 2⁻⁵⁴: the division is skipped, not changed.
            let d = if rho_m < NEGLIGIBLE_BESIDE_ONE {
                d * one_minus_rho
            } else if rho_m < 1.0 {
                d * one_minus_rho / (1.0 - rho_m)
            } else {
                0.0
            };
            rho_m = (rho_m * inv_rho).min(1.0);
            cumulative += d;
            *dn = d * (tau + 1) as f64;
            *sum = cumulative;
        }
        for (dn, &sum) in dn.iter_mut().zip(sums.iter()) {
            let relative = *dn / sum;
            *dn = if sum > 0.0 { relative } else { 1.0 };
        }
        let mean_d = cumulative / lags as f64;
        // The mean squared difference of an aperiodic signal is twice its variance.
        let mean = self.sum_x / self.weight;
        let variance = (self.sum_x2 / self.weight - mean * mean).max(0.0);
        let activity = if variance > 0.0 {
            mean_d / (2.0 * variance)
        } else {
            0.0
        };
        let (index, aperiodicity) = self.choose(lags);
        let period = index.filter(|&i| i > 0 && i + 1 < lags).map(|i| {
            let first = self.dip(i);
            // A periodic signal dips again at every multiple of its period: the dip at the
            // highest multiple in range measures the period k times more finely.
            let multiples = (lags - 2) as f64 / first;
            let mut refined = first;
            for k in (2..=multiples.floor() as usize).rev() {
                let centre = (k as f64 * first).round() as usize;
                let half = ((0.25 * first).round() as usize).max(1);
                let (lo, hi) = (
                    centre.saturating_sub(half).max(1),
                    (centre + half).min(lags - 2),
                );
                if lo > hi {
                    continue;
                }
                // The lag index of the deepest point near k·T (index = lag − 1).
                let j = (lo - 1..hi)
                    .min_by(|&a, &b| self.dn[a].total_cmp(&self.dn[b]))
                    .unwrap_or(centre - 1);
                if j > 0 && self.dn[j] < self.margin.bound(aperiodicity, 0.0).min(self.threshold) {
                    refined = self.dip(j) / k as f64;
                    break;
                }
            }
            refined * self.dt_dec
        });
        self.estimate = PeriodEstimate {
            period,
            aperiodicity,
            activity,
        };
    }
}

dispatch! {
    /// d(τ) ← ρ d(τ) + (x − x_{−τ})² for the lags of `d`, `older` holding x_{−τ}.
    fn accumulate = accumulate_body(d: &mut [f64], older: &[f64], x: f64, rho: f64)
}

#[inline(always)]
fn accumulate_body(d: &mut [f64], older: &[f64], x: f64, rho: f64) {
    for (d, old) in d.iter_mut().zip(older) {
        let diff = x - old;
        *d = rho * *d + diff * diff;
    }
}

/// The difference function d(τ) = Σ_j ρ^{n−j} (x_j − x_{j−τ})² of a sample stream for the lags
/// τ = 1..=L, kept up to date with L multiply-adds a sample.
#[derive(Debug, Clone)]
struct Differences {
    /// The last L + 1 samples, newest first from `head`, stored twice over (at i and i + L + 1)
    /// so that they are one slice: x[head + τ] is τ samples older than x[head].
    x: Box<[f64]>,
    head: usize,
    count: usize,
    /// d(τ) at index τ − 1.
    d: Box<[f64]>,
    /// The instruction set the update runs on.
    isa: Isa,
}

impl Differences {
    fn new(lags: usize) -> Self {
        Self {
            x: vec![0.0; 2 * (lags + 1)].into(),
            head: 0,
            count: 0,
            d: vec![0.0; lags].into(),
            isa: Isa::detect(),
        }
    }

    /// Adds sample `x` with forgetting factor ρ: d(τ) ← ρ d(τ) + (x − x_{−τ})².
    #[inline]
    fn push(&mut self, x: f64, rho: f64) {
        let cap = self.d.len() + 1;
        self.head = self.head.checked_sub(1).unwrap_or(cap - 1);
        self.x[self.head] = x;
        self.x[self.head + cap] = x;
        let filled = self.count.min(self.d.len());
        let older = &self.x[self.head + 1..self.head + 1 + filled];
        accumulate(self.isa, &mut self.d[..filled], older, x, rho);
        self.count += 1;
    }

    /// Forgets every sample.
    fn reset(&mut self) {
        self.count = 0;
        self.d.fill(0.0);
    }

    /// d(τ) at index τ − 1 (0 at lags longer than the samples so far).
    fn d(&self) -> &[f64] {
        &self.d
    }

    /// L.
    fn lags(&self) -> usize {
        self.d.len()
    }

    /// Samples pushed since the last reset.
    fn count(&self) -> usize {
        self.count
    }
}

/// Whether the input repeats faster than the range a [`PeriodSupervisor`] looks in: the same
/// normalised difference d' at the tick's own rate, for the lags shorter than the shortest period
/// looked for. The supervisor decimates its input, so a period shorter than its range aliases onto
/// a longer one or a multiple of it (a 20 Hz sine sampled at 100 Hz reads as 5 Hz, an 8 Hz one as
/// 4 Hz): this is what tells them apart.
#[derive(Debug, Clone)]
pub struct ShortPeriods {
    /// d(τ) of the samples.
    differences: Differences,
    rho: f64,
    /// Dips are looked for at lags up to this (below the shortest period of the range).
    longest: usize,
    threshold: f64,
    dt: f64,
}

impl ShortPeriods {
    /// For samples every `dt` s and periods below 0.9 × `min_period` s, forgetting over `window`
    /// s, with d' below `threshold` counting as repeating.
    pub fn new(dt: f64, min_period: f64, window: f64, threshold: f64) -> Self {
        let longest = ((0.9 * min_period / dt).floor() as usize).max(2);
        let lags = longest + 1;
        Self {
            differences: Differences::new(lags),
            rho: (-dt / window).exp(),
            longest,
            threshold,
            dt,
        }
    }

    /// Adds one sample.
    #[inline]
    pub fn push(&mut self, u: f64) {
        self.differences.push(u, self.rho);
    }

    /// Forgets everything.
    pub fn reset(&mut self) {
        self.differences.reset();
    }

    /// The frequency the input repeats at, Hz, when that is above the range: the first dip of d'
    /// below the threshold among the short lags, refined by a parabola.
    pub fn above_range(&self) -> Option<f64> {
        if self.differences.count() < 4 * self.differences.lags() {
            return None;
        }
        let mut dn = [0.0; 64];
        let lags = self.differences.lags().min(dn.len());
        let mut cumulative = 0.0;
        let differences = &self.differences.d()[..lags];
        for (tau, (&d, out)) in differences.iter().zip(dn.iter_mut()).enumerate() {
            cumulative += d;
            *out = if cumulative > 0.0 {
                d * (tau + 1) as f64 / cumulative
            } else {
                1.0
            };
        }
        // Index i is lag i + 1; a dip needs a neighbour on each side.
        let i = (1..self.longest.min(lags - 1))
            .find(|&i| dn[i] < self.threshold && dn[i] <= dn[i - 1] && dn[i] < dn[i + 1])?;
        let (a, b, c) = (dn[i - 1], dn[i], dn[i + 1]);
        let curvature = a - 2.0 * b + c;
        let shift = if curvature > 0.0 {
            (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        Some(1.0 / ((i as f64 + 1.0 + shift) * self.dt))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::Signal;
    use std::f64::consts::TAU;

    fn supervisor() -> PeriodSupervisor {
        PeriodSupervisor::new(0.01, 4, 0.15, 4.0, 4.0, 0.2)
    }

    #[test]
    fn the_avx2_build_gives_the_baseline_builds_bits() {
        // Where the CPU has no AVX2 both run the baseline build and the test holds trivially.
        let mut fast = supervisor();
        let mut baseline = supervisor();
        baseline.differences.isa = Isa::Baseline;
        for k in 0..6000 {
            let t = k as f64 * 0.01;
            let x = Signal::Fig8.value(t) + 0.1 * (0.3 * TAU * t).sin();
            assert_eq!(fast.push(x), baseline.push(x));
            assert_eq!(fast.estimate(), baseline.estimate());
        }
        assert_eq!(fast.differences.d(), baseline.differences.d());
    }

    fn run(f: impl Fn(f64) -> f64, seconds: f64) -> PeriodEstimate {
        let mut s = supervisor();
        for k in 0..(seconds / 0.01) as usize {
            s.push(f(k as f64 * 0.01));
        }
        s.estimate()
    }

    #[test]
    fn finds_the_fundamental_of_the_papers_signals() {
        for (signal, period) in [
            (Signal::Fig4, 1.0),
            (Signal::Fig6, 1.0),
            (Signal::Fig7, 1.0),
            (Signal::Fig8, 1.0),
            (Signal::Fig9, 2.0),
            (Signal::Fig14, 1.0),
        ] {
            let e = run(|t| signal.value(t), 20.0);
            let found = e
                .period
                .unwrap_or_else(|| panic!("{}: nothing periodic, {e:?}", signal.name()));
            assert!(
                (found - period).abs() < 0.02 * period,
                "{}: {found} s, {e:?}",
                signal.name()
            );
            assert!(
                e.aperiodicity < 0.05 && e.activity > 0.3,
                "{}: {e:?}",
                signal.name()
            );
        }
    }

    #[test]
    fn covers_a_third_of_a_hertz_to_five_hertz() {
        for f in [0.3, 0.5, 1.0, 2.0, 3.5, 5.0] {
            let e = run(
                |t| (TAU * f * t).sin() + 0.5 * (2.0 * TAU * f * t).cos(),
                20.0,
            );
            let found = e.period.unwrap();
            assert!((found * f - 1.0).abs() < 0.03, "{f} Hz: {found} s");
        }
    }

    #[test]
    fn periods_shorter_than_the_range_are_seen_for_what_they_are() {
        let run = |f: &dyn Fn(f64) -> f64| {
            let mut s = ShortPeriods::new(0.01, 1.0 / 6.0, 1.0, 0.3);
            for k in 0..500 {
                s.push(f(k as f64 * 0.01));
            }
            s.above_range()
        };
        for hz in [8.0, 12.5, 20.0] {
            let seen = run(&|t| (TAU * hz * t).sin()).expect("above the range");
            assert!((seen / hz - 1.0).abs() < 0.03, "{hz} Hz seen as {seen}");
        }
        // In the range, with harmonics: nothing repeats at the short lags.
        for hz in [0.5, 2.0, 5.0] {
            let inside = run(&|t| (TAU * hz * t).sin() + 0.5 * (3.0 * TAU * hz * t).cos());
            assert_eq!(inside, None, "{hz} Hz");
        }
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let noise: Vec<f64> = (0..500)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        assert_eq!(
            run(&|t| noise[(t / 0.01).round() as usize]),
            None,
            "white noise"
        );
    }

    #[test]
    fn white_noise_constants_and_ramps_are_not_periodic() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut s = supervisor();
        for _ in 0..2000 {
            s.push(noise());
        }
        let e = s.estimate();
        assert!(e.period.is_none() && e.aperiodicity > 0.5, "noise: {e:?}");
        let e = run(|_| 3.0, 20.0);
        assert!(e.period.is_none() && e.activity == 0.0, "constant: {e:?}");
    }
}
