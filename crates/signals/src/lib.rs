//! Synthetic demonstrations: hand-like movements ([`HandMotion`]: a circle, a horizontal
//! figure-8, two-drum hits) with jitter in amplitude and frequency and a little sensor noise, and
//! the paper's test signals ([`Synth::Paper`]). Every generator is a pure function of time and
//! seed: sampling it at t gives the same value whenever, in whatever order, on any platform.
//!
//! # Units and parameters
//!
//! Hand-like movements are in mouse-like pixels, x to the right and y down as on a screen,
//! around [`HandParams::center`]. With the defaults ([`HandParams::default`]): f₀ = 1 Hz,
//! amplitude A = 150 px, frequency jitter ε_f = 5 %, amplitude jitter ε_a = 10 %,
//! noise σ = 0.5 px.
//!
//! * **Phase.** φ(t) = φ₀ + 2π ∫₀ᵗ f(s) ds with the instantaneous frequency
//!   f(t) = f₀ (1 + ε_f m_f(t)). φ₀ is drawn from the seed.
//! * **Amplitude.** A(t) = A (1 + ε_a m_a(t)).
//! * **Jitter.** m_f and m_a are each 0.5 sin(2πν₁t + θ₁) + 0.3 sin(2πν₂t + θ₂) +
//!   0.2 sin(2πν₃t + θ₃), with νⱼ uniform in [0.05 f₀, 0.25 f₀] and θⱼ uniform in [0, 2π),
//!   drawn from the seed: a slow wander over 4 to 20 cycles, as a person's tempo and size drift.
//!   |m| ≤ 1, so f(t) stays in f₀ (1 ± ε_f) and A(t) in A (1 ± ε_a), exactly.
//! * **Noise.** Gaussian, σ px, independent per channel and per sample time (times are told
//!   apart to the microsecond).
//!
//! The shapes, at phase φ, with a = A(t):
//!
//! * `circle`: x = a cos φ, y = a sin φ.
//! * `figure8`: a horizontal figure-8, x = a sin φ, y = (a/2) sin 2φ (x at f, y at 2f).
//! * `drums`: a stick hitting a left and a right drum in turn. Each half-cycle starts with a hit;
//!   the tip lifts by a and falls back in a sharp stroke: it rises for the first 70 % of the
//!   half-cycle and comes down in the last 30 %, reversing at the impact. x = −a cos φ (the left
//!   drum at −a, the right at +a); the right drum sits 0.3 a lower (larger y) than the left, so
//!   the height channel y alone is a 1-D hitting motion that repeats at f₀ too.
//!
//! **Two-handed drumming** (`drumming`, [`Synth::Drumming`]): two hands, four channels (the
//! right hand's x, y, then the left hand's), sent as two devices. Each hand beats a drum once a
//! cycle with the stroke above (it lifts by a over 70 % of the cycle and strikes in the last
//! 30 %), the left half a cycle after the right: the hands alternate. Both sway sideways
//! together by ±a/4 at the beat, x = c ± a/4·cos φ, the left hand 1.5 a to the left of the
//! right. Phase, tempo wander, amplitude wander and noise are those of a hand-like movement.
//!
//! The paper's signals (`fig3` … `fig14`, [`rhythm_learner::signals::Signal`]) are exact, in the
//! paper's units, one channel, with no jitter or noise.

use rhythm_learner::signals::Signal;
use std::f64::consts::{PI, TAU};

/// A hand-like movement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// A circle.
    Circle,
    /// A horizontal figure-8: x at the fundamental, y at twice it.
    Figure8,
    /// A stick hitting two drums in turn, with a sharp downward stroke.
    Drums,
}

impl Shape {
    /// Every shape.
    pub const ALL: [Shape; 3] = [Shape::Circle, Shape::Figure8, Shape::Drums];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Circle => "circle",
            Shape::Figure8 => "figure8",
            Shape::Drums => "drums",
        }
    }

    /// The shape of a name given by [`Shape::name`].
    pub fn from_name(name: &str) -> Option<Shape> {
        Shape::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The unit shape at phase φ (amplitude 1, centred at 0): (x, y).
    pub fn at(self, phi: f64) -> [f64; 2] {
        match self {
            Shape::Circle => [phi.cos(), phi.sin()],
            Shape::Figure8 => [phi.sin(), 0.5 * (2.0 * phi).sin()],
            Shape::Drums => drums(phi),
        }
    }
}

/// Fraction of a half-cycle the stick rises; it comes down in the rest.
pub const DRUM_RISE: f64 = 0.7;
/// How much lower the right drum is than the left, in units of the amplitude.
pub const DRUM_DROP: f64 = 0.3;

fn drums(phi: f64) -> [f64; 2] {
    let half = phi.rem_euclid(TAU) / PI;
    let (which, s) = (half.floor(), half.fract());
    // The surfaces the stick leaves and reaches in this half-cycle (y down).
    let (from, to) = if which < 1.0 {
        (0.0, DRUM_DROP)
    } else {
        (DRUM_DROP, 0.0)
    };
    let w = if s < DRUM_RISE {
        0.5 * s / DRUM_RISE
    } else {
        0.5 + 0.5 * (s - DRUM_RISE) / (1.0 - DRUM_RISE)
    };
    let lift = (PI * w).sin();
    // The tip moves over to the other drum's height on the way down.
    let base = if s < DRUM_RISE {
        from
    } else {
        from + (to - from) * (0.5 - 0.5 * (PI * (s - DRUM_RISE) / (1.0 - DRUM_RISE)).cos())
    };
    [-phi.cos(), base - lift]
}

/// Why a generator cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthError {
    /// No such signal or shape.
    #[error("unknown signal `{0}`; known: {names}", names = names().join(", "))]
    Unknown(String),
    /// A parameter is out of range.
    #[error("{name} = {value}: {expected}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// Hand parameters given for a paper signal, which has none.
    #[error("`{0}` is the paper's exact signal: it takes no frequency, amplitude, jitter or noise")]
    Exact(&'static str),
}

/// Parameters of a hand-like movement; see the module documentation for their meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandParams {
    /// Fundamental frequency f₀, Hz: one circle, one figure-8, one left-and-right pair of hits.
    pub frequency: f64,
    /// Amplitude A, px: the circle's radius, the figure-8's half width, the drums' half spacing
    /// and the stick's lift.
    pub amplitude: f64,
    /// Centre of the movement, px.
    pub center: [f64; 2],
    /// Relative frequency jitter ε_f, in [0, 0.5).
    pub frequency_jitter: f64,
    /// Relative amplitude jitter ε_a, in [0, 0.5).
    pub amplitude_jitter: f64,
    /// Standard deviation σ of the sensor noise, px.
    pub noise: f64,
}

impl Default for HandParams {
    fn default() -> Self {
        Self {
            frequency: 1.0,
            amplitude: 150.0,
            center: [0.0, 0.0],
            frequency_jitter: 0.05,
            amplitude_jitter: 0.10,
            noise: 0.5,
        }
    }
}

impl HandParams {
    /// The same movement without jitter or noise.
    pub fn exact(self) -> Self {
        Self {
            frequency_jitter: 0.0,
            amplitude_jitter: 0.0,
            noise: 0.0,
            ..self
        }
    }

    fn validate(&self) -> Result<(), SynthError> {
        let check = |name, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SynthError::Param {
                    name,
                    value,
                    expected,
                })
            }
        };
        let f = self.frequency;
        check("frequency", f, f > 0.0 && f <= 50.0, "Hz in (0, 50]")?;
        let a = self.amplitude;
        check("amplitude", a, a >= 0.0, "px, ≥ 0")?;
        for c in self.center {
            check("center", c, true, "px, finite")?;
        }
        let j = self.frequency_jitter;
        check(
            "frequency_jitter",
            j,
            (0.0..0.5).contains(&j),
            "a fraction in [0, 0.5)",
        )?;
        let j = self.amplitude_jitter;
        check(
            "amplitude_jitter",
            j,
            (0.0..0.5).contains(&j),
            "a fraction in [0, 0.5)",
        )?;
        let n = self.noise;
        check("noise", n, n >= 0.0, "px, ≥ 0")
    }
}

/// Weights of the three components of a jitter signal; they sum to 1, so |m| ≤ 1.
const JITTER_WEIGHTS: [f64; 3] = [0.5, 0.3, 0.2];
/// Range of the jitter frequencies, as fractions of f₀.
const JITTER_BAND: (f64, f64) = (0.05, 0.25);

/// A slow random wander m(t) in [−1, 1] and its integral, in closed form.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wander {
    nu: [f64; 3],
    theta: [f64; 3],
}

impl Wander {
    fn draw(draws: &mut Draws, f0: f64) -> Self {
        let mut w = Wander {
            nu: [0.0; 3],
            theta: [0.0; 3],
        };
        for j in 0..3 {
            w.nu[j] = f0 * (JITTER_BAND.0 + (JITTER_BAND.1 - JITTER_BAND.0) * draws.unit());
            w.theta[j] = TAU * draws.unit();
        }
        w
    }

    fn value(&self, t: f64) -> f64 {
        (0..3)
            .map(|j| JITTER_WEIGHTS[j] * (TAU * self.nu[j] * t + self.theta[j]).sin())
            .sum()
    }

    /// ∫₀ᵗ m(s) ds.
    fn integral(&self, t: f64) -> f64 {
        (0..3)
            .map(|j| {
                let w = TAU * self.nu[j];
                JITTER_WEIGHTS[j] * (self.theta[j].cos() - (w * t + self.theta[j]).cos()) / w
            })
            .sum()
    }
}

/// A hand-like movement, sampled at any time t ≥ 0 (s); deterministic for its seed.
#[derive(Debug, Clone, PartialEq)]
pub struct HandMotion {
    shape: Shape,
    params: HandParams,
    seed: u64,
    phase0: f64,
    frequency_wander: Wander,
    amplitude_wander: Wander,
}

impl HandMotion {
    /// The movement `shape` with `params`; `seed` picks the jitter, the start phase and the noise.
    pub fn new(shape: Shape, params: HandParams, seed: u64) -> Result<Self, SynthError> {
        params.validate()?;
        let mut draws = Draws::new(seed);
        let phase0 = TAU * draws.unit();
        let frequency_wander = Wander::draw(&mut draws, params.frequency);
        let amplitude_wander = Wander::draw(&mut draws, params.frequency);
        Ok(Self {
            shape,
            params,
            seed,
            phase0,
            frequency_wander,
            amplitude_wander,
        })
    }

    /// The shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The parameters.
    pub fn params(&self) -> &HandParams {
        &self.params
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The phase φ(t), rad, unwrapped (one pattern per 2π).
    pub fn phase(&self, t: f64) -> f64 {
        let p = &self.params;
        self.phase0
            + TAU * p.frequency * (t + p.frequency_jitter * self.frequency_wander.integral(t))
    }

    /// The instantaneous frequency f(t) = φ̇(t)/2π, Hz.
    pub fn frequency(&self, t: f64) -> f64 {
        let p = &self.params;
        p.frequency * (1.0 + p.frequency_jitter * self.frequency_wander.value(t))
    }

    /// The amplitude envelope A(t), px.
    pub fn amplitude(&self, t: f64) -> f64 {
        let p = &self.params;
        p.amplitude * (1.0 + p.amplitude_jitter * self.amplitude_wander.value(t))
    }

    /// The position at t without sensor noise, px: (x, y).
    pub fn clean(&self, t: f64) -> [f64; 2] {
        let [u, v] = self.shape.at(self.phase(t));
        let a = self.amplitude(t);
        let [cx, cy] = self.params.center;
        [cx + a * u, cy + a * v]
    }

    /// The position at t as a sensor reads it, px: [`HandMotion::clean`] plus the noise.
    pub fn sample(&self, t: f64) -> [f64; 2] {
        let [x, y] = self.clean(t);
        let sigma = self.params.noise;
        [
            x + sigma * gaussian(self.seed, 0, t),
            y + sigma * gaussian(self.seed, 1, t),
        ]
    }
}

/// A signal `rhythm feed synth` can send.
#[derive(Debug, Clone, PartialEq)]
pub enum Synth {
    /// One of the paper's exact test signals, one channel.
    Paper(Signal),
    /// A hand-like movement, two channels (x, y).
    Hand(HandMotion),
    /// Two-handed drumming, four channels (right x, y, left x, y), two devices; the motion
    /// gives the tempo, its wander, the amplitude and the noise.
    Drumming(HandMotion),
}

/// Every name [`Synth::new`] knows: the paper's signals, the shapes, then two-handed drumming.
pub fn names() -> Vec<&'static str> {
    Signal::ALL
        .iter()
        .map(|s| s.name())
        .chain(Shape::ALL.iter().map(|s| s.name()))
        .chain([DRUMMING])
        .collect()
}

/// The name of the two-handed drumming source.
pub const DRUMMING: &str = "drumming";

/// One hand's drum stroke at phase φ: its lift, 0 on the drum, 1 at the top.
pub fn stroke(phi: f64) -> f64 {
    let s = phi.rem_euclid(TAU) / TAU;
    let w = if s < DRUM_RISE {
        0.5 * s / DRUM_RISE
    } else {
        0.5 + 0.5 * (s - DRUM_RISE) / (1.0 - DRUM_RISE)
    };
    (PI * w).sin()
}

/// Two-handed drumming at t without noise (see the module documentation): right x, y, left x,
/// y (px, y down).
pub fn drumming(motion: &HandMotion, t: f64) -> [f64; 4] {
    let phi = motion.phase(t);
    let a = motion.amplitude(t);
    let [cx, cy] = motion.params().center;
    let sway = 0.25 * a * phi.cos();
    [
        cx + 0.75 * a + sway,
        cy - a * stroke(phi),
        cx - 0.75 * a + sway,
        cy - a * stroke(phi + PI),
    ]
}

impl Synth {
    /// The signal called `name`. `params` is for shapes; giving it for a paper signal is an
    /// error (they have fixed frequencies and no jitter), and `None` means the defaults.
    pub fn new(name: &str, params: Option<HandParams>, seed: u64) -> Result<Self, SynthError> {
        if let Some(signal) = Signal::from_name(name) {
            return match params {
                None => Ok(Synth::Paper(signal)),
                Some(_) => Err(SynthError::Exact(signal.name())),
            };
        }
        if name == DRUMMING {
            return Ok(Synth::Drumming(HandMotion::new(
                Shape::Drums,
                params.unwrap_or_default(),
                seed,
            )?));
        }
        let shape = Shape::from_name(name).ok_or_else(|| SynthError::Unknown(name.into()))?;
        Ok(Synth::Hand(HandMotion::new(
            shape,
            params.unwrap_or_default(),
            seed,
        )?))
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        match self {
            Synth::Paper(s) => s.name(),
            Synth::Hand(h) => h.shape().name(),
            Synth::Drumming(_) => DRUMMING,
        }
    }

    /// How many devices it is: 2 for two hands (channels 0–1 and 2–3), else 1.
    pub fn devices(&self) -> u16 {
        match self {
            Synth::Drumming(_) => 2,
            _ => 1,
        }
    }

    /// The channels' names, also the CSV columns after `t`.
    pub fn channel_names(&self) -> &'static [&'static str] {
        match self {
            Synth::Paper(_) => &["y"],
            Synth::Hand(_) => &["x", "y"],
            Synth::Drumming(_) => &["right_x", "right_y", "left_x", "left_y"],
        }
    }

    /// Writes the value at t into `out` (at least [`Synth::channel_names`] long) and returns the
    /// number of channels.
    pub fn sample(&self, t: f64, out: &mut [f64]) -> usize {
        match self {
            Synth::Paper(s) => {
                out[0] = s.value(t);
                1
            }
            Synth::Hand(h) => {
                out[..2].copy_from_slice(&h.sample(t));
                2
            }
            Synth::Drumming(h) => {
                let clean = drumming(h, t);
                let sigma = h.params().noise;
                for (c, (o, v)) in out[..4].iter_mut().zip(clean).enumerate() {
                    *o = v + sigma * gaussian(h.seed(), c as u64, t);
                }
                4
            }
        }
    }
}

/// The SplitMix64 finaliser: a fixed, portable hash, so a seed means the same signal in every
/// version and on every platform (unlike a library generator whose stream may change).
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from a hash.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number, a pure function of (seed, channel, t to the microsecond), so that
/// times computed in different ways (k·0.01 or k/100) draw the same noise: Box–Muller on two
/// hashes.
fn gaussian(seed: u64, channel: u64, t: f64) -> f64 {
    let micros = (t * 1e6).round() as i64;
    let h = mix(mix(seed ^ mix(channel)) ^ micros as u64);
    let u1 = 1.0 - unit(h);
    let u2 = unit(mix(h));
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// A stream of uniform numbers from a seed.
struct Draws(u64);

impl Draws {
    fn new(seed: u64) -> Self {
        Draws(mix(seed))
    }

    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(1);
        unit(mix(self.0))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn drumming_hands_alternate_on_a_vertical_beat_and_go_out_as_two_devices() {
        let params = HandParams::default().exact();
        let synth = Synth::new(DRUMMING, Some(params), 3).unwrap();
        assert_eq!(synth.devices(), 2);
        assert!(names().contains(&DRUMMING));
        let Synth::Drumming(motion) = &synth else {
            panic!("{synth:?}")
        };
        let half = 0.5 / params.frequency;
        let mut out = [0.0; 4];
        for k in 0..400 {
            let t = 0.013 * k as f64;
            assert_eq!(synth.sample(t, &mut out), 4);
            let later = drumming(motion, t + half);
            // The left hand strikes half a cycle after the right: its height now is the
            // right's half a cycle later, and both sway sideways together.
            assert!((out[3] - later[1]).abs() < 1e-9, "at {t}");
            assert!((out[0] - out[2] - 1.5 * params.amplitude).abs() < 1e-9);
            // The lift spans the amplitude, from the drum (y = centre) upwards (y smaller).
            assert!(out[1] <= params.center[1] + 1e-9);
            assert!(out[1] >= params.center[1] - params.amplitude - 1e-9);
        }
        // A strike: the stick is on the drum once a cycle.
        assert!(stroke(0.0).abs() < 1e-12);
        assert!(
            (stroke(TAU * DRUM_RISE) - 1.0).abs() < 1e-12,
            "at the top 70 % into the cycle"
        );
    }

    use super::*;

    fn hand(shape: Shape, seed: u64) -> HandMotion {
        HandMotion::new(shape, HandParams::default(), seed).unwrap()
    }

    #[test]
    fn the_same_seed_is_the_same_signal_and_another_differs() {
        for shape in Shape::ALL {
            let (a, b, c) = (hand(shape, 7), hand(shape, 7), hand(shape, 8));
            let times: Vec<f64> = (0..500).map(|k| k as f64 * 0.037).collect();
            // Sampling order does not matter either.
            let forward: Vec<[f64; 2]> = times.iter().map(|&t| a.sample(t)).collect();
            let backward: Vec<[f64; 2]> = times.iter().rev().map(|&t| b.sample(t)).collect();
            assert!(forward.iter().eq(backward.iter().rev()), "{shape:?}");
            let other: Vec<[f64; 2]> = times.iter().map(|&t| c.sample(t)).collect();
            let apart = forward
                .iter()
                .zip(&other)
                .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(0.0, f64::max);
            assert!(
                apart > 10.0,
                "{shape:?}: seeds 7 and 8 differ by {apart} px at most"
            );
            // A time computed another way is the same time: the noise does not change.
            for k in 0..1000 {
                let (p, q) = (a.sample(k as f64 * 0.01), a.sample(k as f64 / 100.0));
                assert!(
                    (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9,
                    "{shape:?} k = {k}"
                );
            }
        }
    }

    #[test]
    fn a_seed_means_the_same_numbers_in_every_version() {
        // Pinned: changing the generator changes every user's recordings.
        let h = hand(Shape::Circle, 1);
        let p = h.sample(1.25);
        assert_eq!(format!("{:.6} {:.6}", p[0], p[1]), PINNED_CIRCLE_SEED1_T125);
    }

    const PINNED_CIRCLE_SEED1_T125: &str = "3.345090 -160.976699";

    #[test]
    fn frequency_jitter_is_bounded_and_present() {
        for seed in 0..20 {
            let h = hand(Shape::Figure8, seed);
            let (f0, eps) = (1.0, 0.05);
            let mut widest: f64 = 0.0;
            for k in 0..6000 {
                let t = k as f64 * 0.01;
                let f = h.frequency(t);
                assert!(
                    (f / f0 - 1.0).abs() <= eps + 1e-12,
                    "seed {seed}: f({t}) = {f}"
                );
                widest = widest.max((f / f0 - 1.0).abs());
                // The phase's derivative is that frequency.
                let dphi = (h.phase(t + 1e-5) - h.phase(t - 1e-5)) / 2e-5;
                assert!((dphi / TAU - f).abs() < 1e-6);
            }
            assert!(
                widest > eps / 3.0,
                "seed {seed}: frequency hardly wanders ({widest})"
            );
            // Measured cycle lengths stay within 1/(f0 (1 ± eps)).
            let cycles: Vec<f64> = crossings(|t| h.phase(t) / TAU, 60.0);
            for w in cycles.windows(2) {
                let period = w[1] - w[0];
                assert!(
                    period >= 1.0 / (f0 * (1.0 + eps)) - 2e-3
                        && period <= 1.0 / (f0 * (1.0 - eps)) + 2e-3,
                    "seed {seed}: a cycle of {period} s"
                );
            }
        }
    }

    /// Times, to 1 ms, where `cycles(t)` passes a whole number.
    fn crossings(cycles: impl Fn(f64) -> f64, until: f64) -> Vec<f64> {
        let mut out = Vec::new();
        let mut prev = cycles(0.0).floor();
        let mut t = 0.0;
        while t < until {
            t += 1e-3;
            let c = cycles(t).floor();
            if c != prev {
                out.push(t);
                prev = c;
            }
        }
        out
    }

    #[test]
    fn amplitude_jitter_is_bounded_and_the_circle_keeps_its_radius() {
        for seed in 0..20 {
            let h = hand(Shape::Circle, seed);
            let mut widest: f64 = 0.0;
            for k in 0..6000 {
                let t = k as f64 * 0.01;
                let [x, y] = h.clean(t);
                let r = x.hypot(y);
                assert!((r - h.amplitude(t)).abs() < 1e-9);
                assert!(
                    (r / 150.0 - 1.0).abs() <= 0.10 + 1e-12,
                    "seed {seed}: r = {r}"
                );
                widest = widest.max((r / 150.0 - 1.0).abs());
            }
            assert!(widest > 0.10 / 3.0, "seed {seed}: amplitude hardly wanders");
        }
    }

    #[test]
    fn noise_is_gaussian_with_the_given_sigma() {
        let params = HandParams {
            noise: 2.0,
            ..HandParams::default()
        };
        let h = HandMotion::new(Shape::Drums, params, 3).unwrap();
        let n = 20_000;
        let residuals: Vec<f64> = (0..n)
            .flat_map(|k| {
                let t = k as f64 * 0.01;
                let (s, c) = (h.sample(t), h.clean(t));
                [s[0] - c[0], s[1] - c[1]]
            })
            .collect();
        let m = residuals.len() as f64;
        let mean = residuals.iter().sum::<f64>() / m;
        let sd = (residuals.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / m).sqrt();
        assert!(mean.abs() < 4.0 * 2.0 / m.sqrt(), "mean {mean}");
        assert!((sd / 2.0 - 1.0).abs() < 0.03, "sd {sd}");
        let within_1sd = residuals.iter().filter(|r| r.abs() < 2.0).count() as f64 / m;
        assert!(
            (within_1sd - 0.6827).abs() < 0.01,
            "{within_1sd} within one sigma"
        );
        // Channels are independent.
        let corr: f64 = residuals.chunks(2).map(|p| p[0] * p[1]).sum::<f64>() / (m / 2.0) / 4.0;
        assert!(corr.abs() < 0.03, "correlation {corr}");
    }

    /// |DFT|² of `x` sampled at `rate` at frequency `f`.
    fn power(x: &[f64], rate: f64, f: f64) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let a = TAU * f * k as f64 / rate;
            re += v * a.cos();
            im += v * a.sin();
        }
        (re * re + im * im) / (x.len() as f64).powi(2)
    }

    #[test]
    fn figure8_has_x_at_the_fundamental_and_y_at_twice_it() {
        let h = HandMotion::new(Shape::Figure8, HandParams::default().exact(), 5).unwrap();
        let (x, y): (Vec<f64>, Vec<f64>) = (0..2000)
            .map(|k| {
                let p = h.sample(k as f64 * 0.01);
                (p[0], p[1])
            })
            .unzip();
        let (px1, px2) = (power(&x, 100.0, 1.0), power(&x, 100.0, 2.0));
        let (py1, py2) = (power(&y, 100.0, 1.0), power(&y, 100.0, 2.0));
        assert!(px1 > 1000.0 * px2, "x: {px1} at f0, {px2} at 2 f0");
        assert!(py2 > 1000.0 * py1, "y: {py1} at f0, {py2} at 2 f0");
        // Horizontal: twice as wide as high.
        let width =
            x.iter().cloned().fold(f64::MIN, f64::max) - x.iter().cloned().fold(f64::MAX, f64::min);
        let height =
            y.iter().cloned().fold(f64::MIN, f64::max) - y.iter().cloned().fold(f64::MAX, f64::min);
        assert!((width / height - 2.0).abs() < 0.01, "{width} × {height}");
    }

    #[test]
    fn drums_alternate_targets_with_a_sharp_downward_stroke() {
        let a = 150.0;
        let h = HandMotion::new(Shape::Drums, HandParams::default().exact(), 2).unwrap();
        // Find the hits: local maxima of y (the tip is lowest on a drum head, y down).
        let dt = 1e-3;
        let ys: Vec<(f64, [f64; 2])> = (0..10_000)
            .map(|k| (k as f64 * dt, h.clean(k as f64 * dt)))
            .collect();
        let hits: Vec<(f64, [f64; 2])> = ys
            .windows(3)
            .filter(|w| w[1].1[1] > w[0].1[1] && w[1].1[1] >= w[2].1[1])
            .map(|w| w[1])
            .collect();
        assert_eq!(hits.len(), 20, "two hits per second for 10 s");
        for pair in hits.windows(2) {
            let ([x0, y0], [x1, y1]) = (pair[0].1, pair[1].1);
            // Alternating: opposite sides, at the two drums' heights.
            assert!(x0 * x1 < 0.0 && (x0.abs() - a).abs() < 1.0 && (x1.abs() - a).abs() < 1.0);
            assert!(((y0 - y1).abs() - DRUM_DROP * a).abs() < 0.5, "{y0} {y1}");
            let (left, right) = if x0 < 0.0 { (y0, y1) } else { (y1, y0) };
            assert!(right > left, "the right drum is lower");
            // Rising takes 70 % of the half-cycle, the stroke down 30 %.
            let between: Vec<&(f64, [f64; 2])> = ys
                .iter()
                .filter(|(t, _)| *t > pair[0].0 && *t < pair[1].0)
                .collect();
            let top = between
                .iter()
                .min_by(|p, q| p.1[1].total_cmp(&q.1[1]))
                .unwrap()
                .0;
            let rise = (top - pair[0].0) / (pair[1].0 - pair[0].0);
            assert!((rise - DRUM_RISE).abs() < 0.02, "rise fraction {rise}");
        }
        // The stroke ends in an impact: the velocity reverses at a hit instead of passing zero.
        // The exact hit time: the phase is a multiple of π (linear in t without jitter).
        let (t, _) = hits[3];
        let k = (h.phase(t) / PI).round();
        let t = t - (h.phase(t) - k * PI) / TAU;
        let v_in = (h.clean(t)[1] - h.clean(t - 1e-4)[1]) / 1e-4;
        let v_out = (h.clean(t + 1e-4)[1] - h.clean(t)[1]) / 1e-4;
        assert!(
            v_in > 500.0 && v_out < -300.0,
            "into the drum {v_in} px/s, out {v_out} px/s"
        );
    }

    #[test]
    fn names_and_channels() {
        assert_eq!(
            names(),
            [
                "fig3", "fig4", "fig6", "fig8", "fig7", "fig9", "fig10", "fig14", "circle",
                "figure8", "drums", "drumming"
            ]
        );
        let paper = Synth::new("fig4", None, 0).unwrap();
        let mut out = [0.0; 8];
        assert_eq!(paper.sample(0.3, &mut out), 1);
        assert_eq!(out[0], Signal::Fig4.value(0.3));
        assert_eq!(paper.channel_names(), ["y"]);
        assert_eq!(
            Synth::new("circle", None, 0).unwrap().channel_names(),
            ["x", "y"]
        );
        assert!(matches!(
            Synth::new("square", None, 0),
            Err(SynthError::Unknown(_))
        ));
        assert_eq!(
            Synth::new("fig4", Some(HandParams::default()), 0).unwrap_err(),
            SynthError::Exact("fig4")
        );
        let bad = HandParams {
            frequency_jitter: 0.7,
            ..HandParams::default()
        };
        assert!(matches!(
            Synth::new("drums", Some(bad), 0),
            Err(SynthError::Param {
                name: "frequency_jitter",
                ..
            })
        ));
    }
}
