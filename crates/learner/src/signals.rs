//! The paper's demonstration signals, as exact functions of time, for tests, benchmarks and figures.
//!
//! Where the paper's text and formula disagree, the reading chosen is stated on the signal.

use std::f64::consts::PI;

/// A test signal of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Fig. 3: sin of the integral of ω_t, ω_t = 20 − 0.625 t rad/s for t < 16 s, then 10, 22 from
    /// t = 20 s and 17 from t = 30 s (ω_t read as the instantaneous frequency).
    Fig3,
    /// Fig. 4: 0.5 + 0.8 sin 2πt + 2 sin 4πt + sin 6πt + sin 12πt.
    Fig4,
    /// Fig. 6: sin 2πt + cos 4πt + 0.4 sin 6πt.
    Fig6,
    /// Fig. 8: two components, 2π and 4π rad/s, as its caption says; the paper gives no formula,
    /// so the first two terms of Fig. 6 are used: sin 2πt + cos 4πt.
    Fig8,
    /// Fig. 7: 0.65 sin 2πt + 1.5 cos 4πt + 0.3 sin 6πt.
    Fig7,
    /// Fig. 9: 3 + 2 sin πt + sin 2πt + sin(4πt + π/3) + 0.5 sin 6πt + cos 8πt.
    Fig9,
    /// Fig. 10: sin 4πt, and from t₀ = 10 s a component at half the frequency fading in,
    /// sin 4πt + (1 − e^{−0.085 (t − t₀)}) sin 2πt (the paper's e^{0.085t} read as a decay).
    Fig10,
    /// Fig. 14: cos 2πt + sin 4πt.
    Fig14,
}

/// Start of the fading-in component of [`Signal::Fig10`], s.
pub const FIG10_ONSET: f64 = 10.0;

impl Signal {
    /// Every signal, in figure order.
    pub const ALL: [Signal; 8] = [
        Signal::Fig3,
        Signal::Fig4,
        Signal::Fig6,
        Signal::Fig8,
        Signal::Fig7,
        Signal::Fig9,
        Signal::Fig10,
        Signal::Fig14,
    ];

    /// The short name used on the command line (`fig3` …).
    pub fn name(self) -> &'static str {
        match self {
            Signal::Fig3 => "fig3",
            Signal::Fig4 => "fig4",
            Signal::Fig6 => "fig6",
            Signal::Fig8 => "fig8",
            Signal::Fig7 => "fig7",
            Signal::Fig9 => "fig9",
            Signal::Fig10 => "fig10",
            Signal::Fig14 => "fig14",
        }
    }

    /// The signal of a name given by [`Signal::name`].
    pub fn from_name(name: &str) -> Option<Signal> {
        Signal::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The value at time t, s.
    pub fn value(self, t: f64) -> f64 {
        let s = |w: f64| (w * t).sin();
        match self {
            Signal::Fig3 => fig3_phase(t).sin(),
            Signal::Fig4 => {
                0.5 + 0.8 * s(2.0 * PI) + 2.0 * s(4.0 * PI) + s(6.0 * PI) + s(12.0 * PI)
            }
            Signal::Fig6 => s(2.0 * PI) + (4.0 * PI * t).cos() + 0.4 * s(6.0 * PI),
            Signal::Fig8 => s(2.0 * PI) + (4.0 * PI * t).cos(),
            Signal::Fig7 => 0.65 * s(2.0 * PI) + 1.5 * (4.0 * PI * t).cos() + 0.3 * s(6.0 * PI),
            Signal::Fig9 => {
                3.0 + 2.0 * s(PI)
                    + s(2.0 * PI)
                    + (4.0 * PI * t + PI / 3.0).sin()
                    + 0.5 * s(6.0 * PI)
                    + (8.0 * PI * t).cos()
            }
            Signal::Fig10 => {
                let fade = if t > FIG10_ONSET {
                    1.0 - (-0.085 * (t - FIG10_ONSET)).exp()
                } else {
                    0.0
                };
                s(4.0 * PI) + fade * s(2.0 * PI)
            }
            Signal::Fig14 => (2.0 * PI * t).cos() + s(4.0 * PI),
        }
    }

    /// The fundamental frequency at time t, rad/s.
    pub fn fundamental(self, t: f64) -> f64 {
        match self {
            Signal::Fig3 => fig3_omega(t),
            Signal::Fig4 | Signal::Fig6 | Signal::Fig8 | Signal::Fig7 | Signal::Fig14 => 2.0 * PI,
            Signal::Fig9 => PI,
            Signal::Fig10 => {
                if t > FIG10_ONSET {
                    2.0 * PI
                } else {
                    4.0 * PI
                }
            }
        }
    }
}

impl Signal {
    /// The phase of the fundamental at time t, rad (unwrapped): the integral of
    /// [`Signal::fundamental`], restarted at Fig. 10's onset (where the fundamental halves).
    pub fn phase(self, t: f64) -> f64 {
        match self {
            Signal::Fig3 => fig3_phase(t),
            _ => self.fundamental(t) * t,
        }
    }
}

/// ω_t of Fig. 3, rad/s.
pub fn fig3_omega(t: f64) -> f64 {
    if t < 16.0 {
        20.0 - 0.625 * t
    } else if t < 20.0 {
        10.0
    } else if t < 30.0 {
        22.0
    } else {
        17.0
    }
}

/// The phase of Fig. 3: the integral of ω_t from 0.
pub fn fig3_phase(t: f64) -> f64 {
    let chirp = |t: f64| 20.0 * t - 0.3125 * t * t;
    if t < 16.0 {
        chirp(t)
    } else if t < 20.0 {
        chirp(16.0) + 10.0 * (t - 16.0)
    } else if t < 30.0 {
        chirp(16.0) + 40.0 + 22.0 * (t - 20.0)
    } else {
        chirp(16.0) + 40.0 + 220.0 + 17.0 * (t - 30.0)
    }
}

/// The smallest RMS of `y` against `f` shifted in time by any s in [0, period) (sampled in
/// `steps` steps), over the samples of `y` at t = t0 + k·dt: the error of a shape whose phase
/// origin is arbitrary. Returns (RMS, the best shift s).
pub fn aligned_rms(
    y: &[f64],
    t0: f64,
    dt: f64,
    period: f64,
    steps: usize,
    f: impl Fn(f64) -> f64,
) -> (f64, f64) {
    (0..steps)
        .map(|k| {
            let s = period * k as f64 / steps as f64;
            let sq: f64 = y
                .iter()
                .enumerate()
                .map(|(i, v)| (v - f(t0 + i as f64 * dt + s)).powi(2))
                .sum();
            ((sq / y.len().max(1) as f64).sqrt(), s)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NAN, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TAU_F: f64 = 2.0 * PI;

    #[test]
    fn aligned_rms_finds_the_shift_of_a_delayed_sine() {
        // sin(2π(t − 0.03)) against sin 2πt: the best shift is 1 − 0.03 s, the error that of
        // the shift's quantisation (1 ms in 1000 steps).
        let dt = 0.01;
        let y: Vec<f64> = (0..300)
            .map(|k| (TAU_F * (5.0 + k as f64 * dt - 0.03)).sin())
            .collect();
        let (a, s) = aligned_rms(&y, 5.0, dt, 1.0, 1000, |t| (TAU_F * t).sin());
        assert!(a < 0.02 && (s - (1.0 - 0.03)).abs() < 0.002, "{a} {s}");
    }

    #[test]
    fn fig3_phase_is_the_integral_of_its_frequency() {
        let dt = 1e-4;
        let mut t = 0.0;
        let mut integral = 0.0;
        while t < 40.0 {
            integral += dt * fig3_omega(t + dt / 2.0);
            t += dt;
        }
        assert!((integral - fig3_phase(t)).abs() < 1e-3 * fig3_phase(t));
    }

    #[test]
    fn names_round_trip() {
        for s in Signal::ALL {
            assert_eq!(Signal::from_name(s.name()), Some(s));
        }
    }
}
