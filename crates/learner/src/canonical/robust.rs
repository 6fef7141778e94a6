//! The robust canonical system: an adaptive oscillator on normalised input, watched by a period
//! supervisor, with a lock state and a phase that never jumps.
//!
//! Per tick: the sample is normalised ([`Normalizer`]) and the adaptive Fourier series steps on
//! it; the supervisor takes the raw sample (its d' needs no normalisation). Five times a second the supervisor's verdict is compared with the
//! oscillator: when they agree for about a period the system is *locked*; when the oscillator
//! sits on a multiple (or a fraction) of the supervisor's fundamental for a confirmed while, the
//! series is re-expressed on the fundamental and a [`Remap`] tells the learner to re-map the
//! weights learned so far onto the new phase; any other disagreement re-seeds the frequency.
//! White noise, a constant, a ramp or a stopped hand leave the supervisor without a period, and
//! the system unlocked.
//!
//! The phase Φ handed out tracks the oscillator's phase with a bounded correction:
//! Φ ← Φ + Ω·dt + clamp(κ·(φ + δ − Φ − Ω·dt), ±margin·Ω·dt), so Φ never moves by more than
//! (1 + margin)·Ω·dt in a tick, whatever the oscillator does.

use super::demod::Demodulator;
use super::fourier::AdaptiveFourier;
use super::normalize::Normalizer;
use super::period::{EVALUATION_INTERVAL, Margin, PeriodEstimate, PeriodSupervisor, ShortPeriods};
use crate::anchor::PeriodMean;
use crate::params::RobustParams;
use crate::phase::{wrap, wrap_pi};
use std::f64::consts::TAU;

/// Gain of the phase tracker, per cycle: slow enough to ignore the oscillator's phase wobble within
/// a period, fast enough to follow a hand's wandering tempo; steady frequency drifts fare worse the
/// higher it is (tests/robust.rs `SHORT_OF`). docs/LEARNER.md has the figures.
const KAPPA: f64 = 8.0;

/// The windows of the two period supervisors, in periods of the fundamental found: the steady one
/// averages the cycle-to-cycle wander of a person's tempo or a heart's rate, the quick one
/// notices a new tempo within a couple of periods.
const STEADY_PERIODS: f64 = 4.0;
const QUICK_PERIODS: f64 = 1.5;

/// The steady supervisor forgets its window when the quick one's period differs from its own by
/// more than this (relative): the tempo changed.
const NEW_TEMPO: f64 = 0.15;

/// The period in use has settled when it stayed within [`SETTLED_CHANGE`] (relative) from one
/// evaluation to the next for [`SETTLED_PERIODS`] periods: then the loop is held near it (see
/// `learn`). A tempo that changes by steps moves it by more; a hand's wander and a steady drift do
/// not.
const SETTLED_PERIODS: f64 = 3.0;
const SETTLED_CHANGE: f64 = 0.02;

/// A gap in the input of this many periods or more restarts the windows (see `restart`).
const RESTART_AFTER: f64 = 0.125;

/// Rate at which a confident supervisor pulls the oscillator's frequency, per cycle, when they
/// disagree by more than `DEADBAND`; within it the oscillator tracks on its own.
const PULL: f64 = 4.0;
const DEADBAND: f64 = 0.02;

/// A change of the fundamental by an integer ratio, for the learner to carry the weights over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remap {
    /// New period / old period (2, 3, 4 or 1/2, 1/3, 1/4).
    pub factor: f64,
    /// Φ at the change: the old phase Φ_sw + factor·(Φ − Φ_sw) is the new phase Φ.
    pub pivot: f64,
}

/// Disagreement beyond which the supervisor re-seeds a tracking PLL: below it the loop follows
/// the signal itself (a drifting frequency runs ahead of the supervisor's windowed estimate).
const RESEED_PLL: f64 = 0.2;

/// What the supervisor's latest verdict asks of the oscillator.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    /// Oscillator and supervisor agree.
    Agree,
    /// They disagree, but not enough to override a tracking loop: not locked, no correction.
    Doubt,
    /// The oscillator is on the k-th multiple of the fundamental.
    Divide(usize),
    /// The oscillator is on the k-th fraction of the fundamental.
    Multiply(usize),
    /// Some other frequency: re-seed at the supervisor's.
    Reseed(f64),
    /// No periodic input.
    Aperiodic,
}

/// The oscillator a robust canonical system drives.
#[derive(Debug, Clone)]
#[expect(
    clippy::large_enum_variant,
    reason = "one per clock, never in a collection; a box would put an indirection on the tick"
)]
pub enum Oscillator {
    /// The adaptive Fourier series, on normalised input.
    Fourier(AdaptiveFourier),
    /// A phase accumulator at the supervisor's frequency with the fundamental's phase fitted over
    /// the last whole periods: a phase-locked loop on the supervisor.
    Pll {
        /// The phase detector.
        demod: Demodulator,
        /// The frequency ψ runs at, rad/s.
        reference: f64,
        /// Its rate of change, rad/s² (the second integrator of a type-2 frequency loop).
        rate: f64,
    },
}

impl Oscillator {
    /// The oscillator's frequency: for the PLL, its loop's reference plus the measured drift δ̇
    /// (smoothed over a window once the loop has settled).
    fn omega(&self) -> f64 {
        match self {
            Oscillator::Fourier(f) => f.omega(),
            Oscillator::Pll {
                demod, reference, ..
            } => {
                if demod.settled() {
                    *reference + demod.smoothed_drift()
                } else {
                    demod.omega()
                }
            }
        }
    }

    fn phase(&self) -> f64 {
        match self {
            Oscillator::Fourier(f) => f.phase(),
            Oscillator::Pll { demod, .. } => demod.phase(),
        }
    }

    /// Takes a correction of the frequency: the Fourier series divides, multiplies or is set; the
    /// PLL's reference is moved to the new frequency and its loop starts over (the rate at zero,
    /// the phase detector re-seeded). Any other verdict changes nothing.
    fn correct(&mut self, correction: Verdict) {
        match self {
            Oscillator::Fourier(f) => match correction {
                Verdict::Divide(k) => f.divide(k),
                Verdict::Multiply(k) => f.multiply(k),
                Verdict::Reseed(omega) => f.set_omega(omega),
                Verdict::Agree | Verdict::Doubt | Verdict::Aperiodic => {}
            },
            Oscillator::Pll {
                reference,
                demod,
                rate,
            } => {
                *reference = match correction {
                    Verdict::Divide(k) => *reference / k as f64,
                    Verdict::Multiply(k) => *reference * k as f64,
                    Verdict::Reseed(omega) => omega,
                    Verdict::Agree | Verdict::Doubt | Verdict::Aperiodic => return,
                };
                *rate = 0.0;
                demod.reseeded();
            }
        }
    }
}

/// The robust canonical system.
#[derive(Debug, Clone)]
pub struct Robust {
    params: RobustParams,
    norm: Normalizer,
    /// The input minus its mean over the longest period: offsets and slow drifts removed by a
    /// time-invariant filter (so the period is untouched), for the supervisor and the PLL.
    detrend: PeriodMean,
    detrend_len: f64,
    /// The period supervisor over a few periods (the mean period, steady on a signal whose
    /// period wanders), and a quick one over a period and a half (which notices a new tempo).
    supervisor: PeriodSupervisor,
    quick: PeriodSupervisor,
    /// Periods shorter than the range, and the frequency of the last one seen (Hz).
    short: ShortPeriods,
    above: Option<f64>,
    /// The estimate in use, from [`Robust::consult`], and whether it is the steady one's (the
    /// input does not repeat clearly over a period and a half).
    estimate: PeriodEstimate,
    wandering: bool,
    /// Consecutive evaluations over which the period in use moved by less than
    /// [`SETTLED_CHANGE`], and that period at the last one.
    still: usize,
    last_period: Option<f64>,
    osc: Oscillator,
    /// The phase handed out and its offset from the oscillator's.
    phase: f64,
    delta: f64,
    omega: f64,
    locked: bool,
    /// Consecutive agreeing / failing evaluations.
    agreeing: usize,
    failing: usize,
    /// A correction waiting for confirmation, and for how many evaluations it has persisted.
    pending: Option<(Verdict, usize)>,
    remap: Option<Remap>,
    period: Option<f64>,
    /// Whether the supervisor has seeded the oscillator's frequency yet, and whether the system
    /// has been locked since (until then every confident period refines the seed).
    seeded: bool,
    ever_locked: bool,
    /// Supervisor evaluations left in which a better estimate may still refine the first seed.
    refine_left: usize,
    /// The supervisor's fundamental while it is confident and agrees, rad/s.
    reference: Option<f64>,
    /// The oscillator's ω averaged over about a period (its ripple removed).
    omega_mean: f64,
    /// Time run free since the last sample, s.
    idle: f64,
}

impl Robust {
    /// A robust canonical system for samples every `dt` s, with the adaptive Fourier series
    /// (`pll = false`) or the phase-locked loop (`pll = true`) as its oscillator.
    pub fn new(params: &RobustParams, dt: f64, pll: bool) -> Self {
        let max_period = 1.0 / params.min_frequency;
        let osc = if pll {
            Oscillator::Pll {
                demod: Demodulator::new(params.omega0, dt, max_period.max(1.0) * 1.5 + 1.0),
                reference: params.omega0,
                rate: 0.0,
            }
        } else {
            Oscillator::Fourier(AdaptiveFourier::new(
                params.omega0,
                params.harmonics,
                params.k,
                params.eta,
            ))
        };
        Self {
            params: params.clone(),
            // Windows as long as the longest period until a period is known, then a few periods
            // long (see `supervise`).
            norm: Normalizer::new(dt, max_period.max(2.0)),
            detrend: PeriodMean::new((max_period / dt).ceil() as usize + 1),
            detrend_len: (max_period / dt).round(),
            supervisor: PeriodSupervisor::new(
                dt,
                4,
                1.0 / params.max_frequency,
                max_period,
                2.0,
                params.wander_aperiodicity,
            )
            .with_margin(Margin::Relative),
            quick: PeriodSupervisor::new(
                dt,
                4,
                1.0 / params.max_frequency,
                max_period,
                2.0,
                params.yin_threshold,
            ),
            short: ShortPeriods::new(
                dt,
                1.0 / params.max_frequency,
                1.0,
                params.lock_aperiodicity,
            ),
            above: None,
            estimate: PeriodSupervisor::NONE,
            wandering: false,
            still: 0,
            last_period: None,
            osc,
            phase: 0.0,
            delta: 0.0,
            omega: params.omega0,
            locked: false,
            agreeing: 0,
            failing: 0,
            pending: None,
            remap: None,
            period: None,
            seeded: false,
            ever_locked: false,
            refine_left: usize::MAX,
            reference: None,
            omega_mean: params.omega0,
            idle: 0.0,
        }
    }

    /// One learning step driven by the demonstration sample `y` (any units).
    #[inline]
    pub fn learn(&mut self, y: f64, dt: f64) {
        if self.idle > 0.0 {
            if self.idle >= RESTART_AFTER * TAU / self.omega_band() {
                self.restart();
            }
            self.idle = 0.0;
        }
        let u = self.norm.push(y);
        self.detrend.push(y);
        let x = y - self.detrend.mean(self.detrend_len);
        let evaluated = self.supervisor.push(x);
        self.quick.push(x);
        self.short.push(x);
        if evaluated {
            self.above = self.short.above_range();
            self.consult();
        }
        // The oscillator's time scale: its smoothed frequency, within the supervisor's band.
        let cycles = self.omega_band() / TAU;
        match &mut self.osc {
            Oscillator::Fourier(f) => {
                f.learn(u, dt, cycles);
                if let Some(reference) = self.reference
                    && (self.omega_mean / reference - 1.0).abs() > DEADBAND
                {
                    f.pull(reference, PULL * cycles, dt);
                }
            }
            Oscillator::Pll {
                demod,
                reference,
                rate,
            } => {
                demod.push(x, *reference);
                // A type-2 frequency-locked loop: the reference follows the frequency the fit
                // measures, and a frequency that drifts at a steady rate is followed without lag.
                // Its natural frequency is half the window's inverse (the measurement lags by half
                // a window), critically damped. It waits for a whole window measured at the
                // current reference. The supervisor only seeds and re-seeds it.
                // Acquisition (up to the first lock, and while a seed is being refined) is the
                // supervisor's; the loop takes over then.
                if self.ever_locked
                    && self.refine_left == 0
                    && demod.settled()
                    && demod.share() > 0.02
                {
                    let wn = 0.5 / demod.window();
                    let error = demod.omega() - *reference;
                    if self.locked {
                        *rate += dt * wn * wn * error;
                    }
                    *reference += dt * (2.0 * wn * error + *rate);
                    // The loop measures each period, the supervisor the period over a few: a loop
                    // beyond half the lock tolerance from the supervisor's settled period (or the
                    // steady one's on wandering input) follows the cycle-to-cycle noise of its own
                    // measurement, not the tempo. Right after a step of the tempo the loop is
                    // left to re-seed: held, it would ring about the new period.
                    let settled = self.estimate.period.is_some_and(|p| {
                        self.still as f64 * EVALUATION_INTERVAL >= SETTLED_PERIODS * p
                    });
                    if let Some(mean) = self.reference.filter(|_| self.wandering || settled) {
                        let band = 0.5 * self.params.lock_tolerance * mean;
                        let clamped = reference.clamp(mean - band, mean + band);
                        if clamped != *reference {
                            *reference = clamped;
                            *rate = 0.0;
                        }
                    }
                }
            }
        }
        // Average over an eighth of a period: the ripple within a period, not the frequency's trend.
        let a = (8.0 * self.omega_mean.max(1.0) * dt / TAU).min(1.0);
        self.omega_mean += a * (self.osc.omega() - self.omega_mean);
        if evaluated {
            self.supervise();
        }
        self.track(dt);
    }

    /// Takes the quick supervisor's estimate while the input repeats clearly over its short
    /// window (d' at the period below `lock_aperiodicity`), and the steady one's otherwise: a clean signal is
    /// followed as it changes, a wandering one by its mean period. When the quick one finds a
    /// period far from the steady one's ([`NEW_TEMPO`]), the tempo changed and the steady
    /// supervisor forgets its window, which mixes the old tempo with the new.
    fn consult(&mut self) {
        let steady = self.supervisor.estimate();
        let quick = self.quick.estimate();
        let clear = self.params.lock_aperiodicity;
        self.wandering = !(quick.period.is_some() && quick.aperiodicity < clear);
        self.estimate = match quick.period {
            Some(fresh) if quick.aperiodicity < clear => {
                if steady
                    .period
                    .is_some_and(|p| (p / fresh - 1.0).abs() > NEW_TEMPO)
                {
                    self.supervisor.reset();
                }
                quick
            }
            _ => steady,
        };
        self.still = match (self.estimate.period, self.last_period) {
            (Some(now), Some(then)) if (now / then - 1.0).abs() < SETTLED_CHANGE => {
                self.still.saturating_add(1)
            }
            _ => 0,
        };
        self.last_period = self.estimate.period;
    }

    /// The d' below which the estimate in use counts as periodic.
    fn aperiodicity_bound(&self) -> f64 {
        if self.wandering {
            self.params.wander_aperiodicity
        } else {
            self.params.lock_aperiodicity
        }
    }

    /// After a gap in the input (a replay, or a demonstration that stopped): the windows of the
    /// period supervisor and of the phase detector held a signal that does not continue into
    /// the new one, so they start afresh; Ω, the loop's reference and the phase run on, and the
    /// system locks again once the supervisor has a period and agrees with it (or re-seeds to a
    /// new tempo). Fitting the new samples into the old windows made the loop measure the gap's
    /// phase step as a frequency error: Ω swung by up to 60 % after resuming and was still 1.3 %
    /// off 15 s later on a hand-like figure-8, while the lock held.
    fn restart(&mut self) {
        self.supervisor.reset();
        self.quick.reset();
        self.short.reset();
        self.above = None;
        self.estimate = PeriodSupervisor::NONE;
        self.still = 0;
        self.last_period = None;
        if let Oscillator::Pll {
            demod,
            reference,
            rate,
        } = &mut self.osc
        {
            demod.restart(*reference * self.idle);
            *rate = 0.0;
        }
        self.locked = false;
        self.agreeing = 0;
        self.failing = 0;
        self.pending = None;
        self.reference = None;
        self.period = None;
    }

    /// One step without input: the oscillator and the phase run free at Ω.
    pub fn free_run(&mut self, dt: f64) {
        self.idle += dt;
        if let Oscillator::Fourier(f) = &mut self.osc {
            f.free_run(dt);
        }
        self.phase = wrap(self.phase + self.omega * dt);
        self.locked = false;
        self.agreeing = 0;
    }

    /// The smoothed oscillator frequency, within half the lowest and twice the highest fundamental
    /// the supervisor looks for.
    #[inline]
    fn omega_band(&self) -> f64 {
        let (lo, hi) = (
            TAU * self.params.min_frequency * 0.5,
            TAU * self.params.max_frequency * 2.0,
        );
        self.omega_mean.clamp(lo, hi)
    }

    /// Whether Φ follows the oscillator's phase: its correction towards it is within its bound
    /// (Φ is not still catching up with a phase it was seeded or re-seeded at, which would make
    /// the weights learned meanwhile a smear of the shape over the phase).
    pub fn tracking(&self) -> bool {
        let target = wrap(self.osc.phase() + self.delta);
        let error = wrap_pi(target - self.phase).abs();
        let gain = KAPPA / TAU;
        gain * error <= self.params.phase_margin
    }

    /// Advances Φ by Ω·dt plus the bounded correction towards the oscillator's phase.
    #[inline]
    fn track(&mut self, dt: f64) {
        self.omega = self.omega_band();
        let step = self.omega * dt;
        let target = wrap(self.osc.phase() + self.delta);
        let error = wrap_pi(target - (self.phase + step));
        let limit = self.params.phase_margin * step;
        let gain = (KAPPA * self.omega / TAU * dt).min(1.0);
        self.phase = wrap(self.phase + step + (gain * error).clamp(-limit, limit));
    }

    fn verdict(&self) -> Verdict {
        // A period below the range aliases onto one inside it: never lock on it.
        if self.above.is_some() {
            return Verdict::Aperiodic;
        }
        let e = self.estimate;
        let moving = self.norm.motion() > 0.1 && e.activity > 0.1;
        let Some(period) = e
            .period
            .filter(|_| moving && e.aperiodicity < self.aperiodicity_bound())
        else {
            return Verdict::Aperiodic;
        };
        let fundamental = TAU / period;
        let ratio = self.omega_mean / fundamental;
        let tol = self.params.lock_tolerance;
        if (ratio - 1.0).abs() < tol {
            // The PLL also needs the fundamental to be there to read its phase.
            if let Oscillator::Pll { demod, .. } = &self.osc
                && !(demod.ready() && demod.share() > 0.02)
            {
                return Verdict::Aperiodic;
            }
            return Verdict::Agree;
        }
        for k in 2..=4 {
            if (ratio / k as f64 - 1.0).abs() < 1.5 * tol {
                return Verdict::Divide(k);
            }
            if (ratio * k as f64 - 1.0).abs() < 1.5 * tol {
                return Verdict::Multiply(k);
            }
        }
        if let Oscillator::Pll { demod, .. } = &self.osc
            && (ratio - 1.0).abs() < RESEED_PLL
            && demod.ready()
            && demod.share() > 0.02
        {
            // A settled loop measures the frequency itself (the supervisor lags a drift): it
            // agrees; an unsettled one is in doubt.
            return if self.seeded && demod.settled() {
                Verdict::Agree
            } else {
                Verdict::Doubt
            };
        }
        Verdict::Reseed(fundamental)
    }

    fn supervise(&mut self) {
        // A period that agrees with the loop's frequency while the fundamental is missing from
        // the signal: the phase is read from the harmonic that carries it.
        if let (Some(period), Oscillator::Pll { demod, .. }) = (self.estimate.period, &mut self.osc)
            && (self.omega_mean * period / TAU - 1.0).abs() < self.params.lock_tolerance
            && demod.ready()
            && demod.share() <= 0.02
        {
            demod.seek_harmonic();
        }
        let mut verdict = self.verdict();
        let e = self.estimate;
        // The first confident period seeds the frequency, however close the guess was, and until
        // the first lock each better estimate refines the seed. A refinement of a seed that agrees
        // is no disagreement: it counts towards the lock (a heart rate that drifts keeps refining).
        let mut refinement = false;
        if let (Verdict::Agree | Verdict::Doubt, Some(period)) = (verdict, e.period) {
            let fundamental = TAU / period;
            if !self.seeded {
                verdict = Verdict::Reseed(fundamental);
            } else if self.refine_left > 0 {
                self.refine_left -= 1;
                if (self.omega_mean / fundamental - 1.0).abs() > 0.003 {
                    refinement = verdict == Verdict::Agree;
                    verdict = Verdict::Reseed(fundamental);
                }
            }
        }
        self.period = e.period;
        if let Some(period) = e.period {
            // Average over a few periods of what was found.
            self.norm.set_window((3.0 * period).clamp(1.0, 12.0));
            self.supervisor
                .set_window((STEADY_PERIODS * period).clamp(2.0, 16.0));
            self.quick
                .set_window((QUICK_PERIODS * period).clamp(1.0, 12.0));
        }
        // A confident period is a reference for the oscillator's frequency, unless a correction
        // of another kind is on its way.
        self.reference = match verdict {
            Verdict::Agree | Verdict::Reseed(_) => e.period.map(|p| TAU / p),
            _ => None,
        };
        match verdict {
            correction if refinement => {
                self.apply(correction);
                self.pending = None;
                self.agreed();
            }
            Verdict::Doubt => {
                self.pending = None;
                self.failed(false);
            }
            Verdict::Agree => {
                self.pending = None;
                self.agreed();
            }
            Verdict::Aperiodic => {
                self.pending = None;
                // A stop is final at once; anything else after a second evaluation.
                self.failed(self.norm.motion() <= 0.1);
            }
            correction => {
                self.failed(false);
                let count = match self.pending {
                    Some((v, n)) if same_kind(v, correction) => n + 1,
                    _ => 1,
                };
                // An unmistakable change (a step of the frequency) needs no confirmation.
                let obvious = !self.seeded
                    || matches!(correction, Verdict::Reseed(w) if (self.omega_mean / w - 1.0).abs() > 0.3);
                if obvious || count >= self.params.confirm {
                    self.apply(correction);
                    self.pending = None;
                } else {
                    self.pending = Some((correction, count));
                }
            }
        }
        // Locked once they have agreed for about a period (at least two evaluations).
        let needed = e
            .period
            .map_or(2, |p| ((p / EVALUATION_INTERVAL).ceil() as usize).max(2));
        if self.agreeing >= needed {
            self.locked = true;
            self.ever_locked = true;
        }
    }

    /// An evaluation that agrees with the loop.
    fn agreed(&mut self) {
        self.agreeing += 1;
        self.failing = 0;
    }

    /// An evaluation that does not: the lock is lost at the second in a row, or at once if
    /// `at_once`.
    fn failed(&mut self, at_once: bool) {
        self.agreeing = 0;
        self.failing += 1;
        if at_once || self.failing >= 2 {
            self.locked = false;
        }
    }

    fn apply(&mut self, correction: Verdict) {
        if let Verdict::Reseed(omega) = correction
            && (!self.seeded || self.refine_left == 0)
        {
            // After a seed the supervisor refines it for three periods, no longer: a frequency
            // that drifts would otherwise be re-seeded to its lagging estimate forever.
            self.refine_left = ((3.0 * TAU / omega / EVALUATION_INTERVAL).ceil() as usize).max(3);
        }
        self.osc.correct(correction);
        // The factor maps ω to ω / factor.
        let factor = match correction {
            Verdict::Divide(k) => k as f64,
            Verdict::Multiply(k) => 1.0 / k as f64,
            Verdict::Reseed(omega) => {
                self.omega_mean = omega;
                self.seeded = true;
                return;
            }
            Verdict::Agree | Verdict::Doubt | Verdict::Aperiodic => return,
        };
        self.omega_mean /= factor;
        // The new reading is a multiple of the old frequency, which was itself off by up to the
        // lock tolerance: the supervisor refines it as it refines a seed.
        if self.refine_left == 0 {
            self.refine_left =
                ((3.0 * TAU / self.omega_mean / EVALUATION_INTERVAL).ceil() as usize).max(3);
        }
        // The phase handed out stays where it is; the weights follow (the learner's job).
        self.delta = wrap(self.phase - self.osc.phase());
        self.remap = Some(Remap {
            factor,
            pivot: self.phase,
        });
    }

    /// The fundamental frequency Ω handed out, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The phase Φ handed out, in [0, 2π).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Whether Ω and Φ can be trusted.
    pub fn locked(&self) -> bool {
        self.locked
    }

    /// The supervisor's latest estimate.
    pub fn estimate(&self) -> PeriodEstimate {
        self.estimate
    }

    /// The frequency the input repeats at when that is above the range looked in, Hz.
    pub fn above_range(&self) -> Option<f64> {
        self.above
    }

    /// The supervisor's latest period, s.
    pub fn period(&self) -> Option<f64> {
        self.period
    }

    /// The oscillator.
    pub fn oscillator(&self) -> &Oscillator {
        &self.osc
    }

    /// The running offset and scale of the input, in its units.
    pub fn offset_and_scale(&self) -> (f64, f64) {
        (self.norm.offset(), self.norm.scale())
    }

    /// A re-mapping of the fundamental that the learner has not yet applied to the weights.
    pub fn take_remap(&mut self) -> Option<Remap> {
        self.remap.take()
    }
}

fn same_kind(a: Verdict, b: Verdict) -> bool {
    match (a, b) {
        (Verdict::Reseed(_), Verdict::Reseed(_)) => true,
        _ => a == b,
    }
}
