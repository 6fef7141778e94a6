//! The simulated teacher of kinesthetic teaching: a human hand that guides the arm through a
//! periodic joint-space movement, as torques on the joints, while the arm is in guided mode.
//!
//! The hand holds the arm with a grip of stiffness `K` and damping `D` and pulls it towards the
//! movement it has in mind, `q_t(t) = c + a·sin(φ(t) + ψ)` per guided joint:
//!
//! ```text
//! τ_teacher = clamp(K·(q_t − q) + D·(q̇_t − q̇), ±τ_hand)
//! ```
//!
//! **Tempo wander.** A human does not keep a metronome's time: the tempo drifts slowly about the
//! nominal `ω₀ = 2π f`, `φ̇ = ω₀·(1 + ε·(w₁ sin(ν₁t + θ₁) + w₂ sin(ν₂t + θ₂)))` with `w₁ + w₂ = 1`,
//! `ν₁ = 2π / P`, `ν₂ = ν₁ / 1.618` (`P` the wander period), and `θ₁, θ₂` drawn from the seed.
//! `φ(t)` is its exact integral, so the movement is a pure function of (time, seed).
//!
//! **Taking hold.** When guided mode begins, the hand takes the arm where it is: over
//! `RAMP_S` seconds the target blends smoothly from the posture at that moment into the
//! movement, so the teacher never yanks the arm.

use rhythm_robot::JOINT_COUNT;
use serde::{Deserialize, Serialize};

/// Seconds over which the hand blends from the posture it took hold of into the movement.
pub const RAMP_S: f64 = 1.5;

/// `[sim.teacher]`: the movement the simulated hand guides the arm through in guided mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TeacherConfig {
    /// Whether a simulated hand guides the arm while it is in guided mode.
    pub enabled: bool,
    /// The guided joints (0–7), each moved by `centre + amplitude · sin(φ + phase)`.
    pub joints: Vec<usize>,
    /// Each joint's centre (rad).
    pub centre: Vec<f64>,
    /// Each joint's amplitude (rad).
    pub amplitude: Vec<f64>,
    /// Each joint's phase offset (rad).
    pub phase: Vec<f64>,
    /// The nominal frequency (Hz).
    pub frequency_hz: f64,
    /// The tempo's relative wander ε, 0–0.2.
    pub wander: f64,
    /// The wander's slowest period P (s).
    pub wander_period_s: f64,
    /// The grip's stiffness K (N·m/rad).
    pub stiffness: f64,
    /// The grip's damping D (N·m·s/rad).
    pub damping: f64,
    /// The most torque the hand applies to a joint (N·m).
    pub torque_max: f64,
    /// Seed of the wander's phases.
    pub seed: u64,
}

impl Default for TeacherConfig {
    fn default() -> Self {
        // The right hand in a vertical circle: shoulder pitch and elbow a quarter period apart.
        Self {
            enabled: false,
            joints: vec![0, 3],
            centre: vec![0.6, -0.9],
            amplitude: vec![0.35, 0.35],
            phase: vec![0.0, std::f64::consts::FRAC_PI_2],
            frequency_hz: 0.75,
            wander: 0.02,
            wander_period_s: 12.0,
            stiffness: 6.0,
            damping: 0.15,
            torque_max: 4.0,
            seed: 1,
        }
    }
}

impl TeacherConfig {
    /// What is wrong with the settings, naming the key below `teacher.`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let n = self.joints.len();
        if n == 0 || n > JOINT_COUNT {
            return Err(("joints", format!("must list 1 to {JOINT_COUNT} joints")));
        }
        for (i, &j) in self.joints.iter().enumerate() {
            if j >= JOINT_COUNT || self.joints[..i].contains(&j) {
                return Err(("joints", "must be distinct joints 0..=7".to_owned()));
            }
        }
        for (key, v) in [
            ("centre", &self.centre),
            ("amplitude", &self.amplitude),
            ("phase", &self.phase),
        ] {
            if v.len() != n || v.iter().any(|x| !x.is_finite()) {
                return Err((key, format!("needs {n} finite values, one per joint")));
            }
        }
        let positive = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key, format!("must be finite and > 0, got {v}")))
            }
        };
        positive("frequency_hz", self.frequency_hz)?;
        positive("wander_period_s", self.wander_period_s)?;
        positive("stiffness", self.stiffness)?;
        positive("torque_max", self.torque_max)?;
        if !(self.wander.is_finite() && (0.0..=0.2).contains(&self.wander)) {
            return Err((
                "wander",
                format!("must be in [0, 0.2], got {}", self.wander),
            ));
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err((
                "damping",
                format!("must be finite and >= 0, got {}", self.damping),
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Stroke {
    centre: f64,
    amplitude: f64,
    phase: f64,
}

/// The simulated hand (see the module documentation). Plain data, no allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Teacher {
    strokes: [Option<Stroke>; JOINT_COUNT],
    omega: f64,
    wander: f64,
    nu: [f64; 2],
    theta: [f64; 2],
    weight: [f64; 2],
    stiffness: f64,
    damping: f64,
    torque_max: f64,
}

/// splitmix64: a well-mixed 64-bit value of `x`.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

impl Teacher {
    /// The hand `config` describes (checked with [`TeacherConfig::check`]); `None` if it is
    /// not enabled or not valid.
    pub fn new(config: &TeacherConfig) -> Option<Self> {
        if !config.enabled || config.check().is_err() {
            return None;
        }
        let mut strokes = [None; JOINT_COUNT];
        for (i, &j) in config.joints.iter().enumerate() {
            strokes[j] = Some(Stroke {
                centre: config.centre[i],
                amplitude: config.amplitude[i],
                phase: config.phase[i],
            });
        }
        let unit = |k: u64| (mix(config.seed ^ k) >> 11) as f64 / (1u64 << 53) as f64;
        let nu1 = std::f64::consts::TAU / config.wander_period_s;
        let w1 = 0.4 + 0.3 * unit(3);
        Some(Self {
            strokes,
            omega: std::f64::consts::TAU * config.frequency_hz,
            wander: config.wander,
            nu: [nu1, nu1 / 1.618_033_988_75],
            theta: [
                std::f64::consts::TAU * unit(1),
                std::f64::consts::TAU * unit(2),
            ],
            weight: [w1, 1.0 - w1],
            stiffness: config.stiffness,
            damping: config.damping,
            torque_max: config.torque_max,
        })
    }

    /// Whether the hand guides `joint`.
    pub fn guides(&self, joint: usize) -> bool {
        self.strokes.get(joint).is_some_and(Option::is_some)
    }

    /// The movement's phase φ(t) at `t` s (the exact integral of the wandering tempo).
    pub fn phase(&self, t: f64) -> f64 {
        let mut wander = 0.0;
        for k in 0..2 {
            wander += self.weight[k]
                * (self.theta[k].cos() - (self.nu[k] * t + self.theta[k]).cos())
                / self.nu[k];
        }
        self.omega * (t + self.wander * wander)
    }

    /// The tempo φ̇(t) (rad/s).
    pub fn tempo(&self, t: f64) -> f64 {
        let mut wander = 0.0;
        for k in 0..2 {
            wander += self.weight[k] * (self.nu[k] * t + self.theta[k]).sin();
        }
        self.omega * (1.0 + self.wander * wander)
    }

    /// The movement's position and velocity for `joint` at `t` s, before taking hold.
    pub fn movement(&self, joint: usize, t: f64) -> Option<(f64, f64)> {
        let s = self.strokes.get(joint).copied().flatten()?;
        let (phi, phidot) = (self.phase(t), self.tempo(t));
        Some((
            s.centre + s.amplitude * (phi + s.phase).sin(),
            s.amplitude * phidot * (phi + s.phase).cos(),
        ))
    }

    /// What the hand aims `joint` at, `since` s after it took hold of the arm at `held`: the
    /// movement blended in from `held` over [`RAMP_S`] (smoothstep).
    pub fn aim(&self, joint: usize, t: f64, since: f64, held: f64) -> Option<(f64, f64)> {
        let (q, qdot) = self.movement(joint, t)?;
        let x = (since / RAMP_S).clamp(0.0, 1.0);
        let s = x * x * (3.0 - 2.0 * x);
        let sdot = if x < 1.0 {
            6.0 * x * (1.0 - x) / RAMP_S
        } else {
            0.0
        };
        Some((held + s * (q - held), s * qdot + sdot * (q - held)))
    }

    /// The torque the hand applies to `joint` at position `q`, velocity `qdot`, aiming at
    /// `(aim, aim_velocity)`.
    pub fn torque(&self, aim: (f64, f64), q: f64, qdot: f64) -> f64 {
        let t = self.stiffness * (aim.0 - q) + self.damping * (aim.1 - qdot);
        t.clamp(-self.torque_max, self.torque_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn teacher() -> Teacher {
        Teacher::new(&TeacherConfig {
            enabled: true,
            ..TeacherConfig::default()
        })
        .expect("the default is valid")
    }

    #[test]
    fn the_phase_is_the_integral_of_the_tempo() {
        let t = teacher();
        let h = 1e-4;
        for k in 0..200 {
            let x = 0.37 * k as f64;
            let numeric = (t.phase(x + h) - t.phase(x - h)) / (2.0 * h);
            assert!(
                (numeric - t.tempo(x)).abs() < 1e-6,
                "at {x}: {numeric} vs {}",
                t.tempo(x)
            );
        }
        assert_eq!(t.phase(0.0), 0.0);
    }

    #[test]
    fn the_tempo_wanders_within_its_bound_about_the_nominal_frequency() {
        let t = teacher();
        let omega = std::f64::consts::TAU * 0.75;
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for k in 0..60_000 {
            let w = t.tempo(0.01 * k as f64);
            lo = lo.min(w);
            hi = hi.max(w);
        }
        assert!(lo >= omega * 0.98 - 1e-12 && hi <= omega * 1.02 + 1e-12);
        assert!(hi - lo > 0.02 * omega, "it does wander: {lo}..{hi}");
        // Over 10 minutes the mean tempo is the nominal one within 0.5 %.
        let mean = t.phase(600.0) / 600.0;
        assert!((mean / omega - 1.0).abs() < 5e-3, "{mean}");
    }

    #[test]
    fn taking_hold_starts_where_the_arm_is_and_ends_on_the_movement() {
        let t = teacher();
        let held = 0.1;
        let (q0, v0) = t.aim(0, 3.0, 0.0, held).unwrap();
        assert_eq!((q0, v0), (held, 0.0));
        let after = t.aim(0, 3.0 + RAMP_S, RAMP_S, held).unwrap();
        assert_eq!(after, t.movement(0, 3.0 + RAMP_S).unwrap());
        assert!(t.aim(1, 3.0, 0.0, held).is_none(), "joint 1 is not guided");
        assert_eq!(
            t.torque((1.0, 0.0), 0.0, 0.0),
            4.0,
            "clamped at the hand's torque"
        );
    }

    #[test]
    fn bad_settings_name_their_key() {
        let mut c = TeacherConfig {
            enabled: true,
            ..TeacherConfig::default()
        };
        c.joints = vec![0, 0];
        assert_eq!(c.check().unwrap_err().0, "joints");
        c.joints = vec![0, 3];
        c.amplitude.pop();
        assert_eq!(c.check().unwrap_err().0, "amplitude");
        c.amplitude.push(0.2);
        c.wander = 0.5;
        assert_eq!(c.check().unwrap_err().0, "wander");
    }
}
