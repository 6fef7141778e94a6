//! One simulated joint: the position PID and the servo plant it drives, stepped at 1 ms.
//!
//! # Controller
//!
//! A position PID with velocity feed-forward and anti-windup, sampled at the start of each step
//! and held for the step (zero-order hold), as a servo amplifier does:
//!
//! ```text
//! e = r − q                       position error (the tracking error)
//! u = kp·e + I + kd·(ṙ − q̇)       the derivative acts on the velocity error: with ṙ the
//!                                 reference velocity this is the velocity feed-forward
//! τ = clamp(u, ±τ_max)            the motor torque
//! I ← clamp(I + ki·e·dt, ±I_max)  integrated after τ, unless the output is saturated and e
//!                                 would push it further into saturation (conditional
//!                                 integration), so the integral never winds up
//! ```
//!
//! # Plant
//!
//! A decoupled rigid joint (see `rhythm_robot::dynamics`): with `J(q)` the effective inertia
//! (link inertia `M_ii(q)` plus the reflected rotor inertia), `G(q)` the gravity torque, `b`
//! viscous and `τ_c` Coulomb friction and `τ_ext` an external push,
//!
//! ```text
//! J(q)·q̈ = τ + τ_ext − G(q) − b·q̇ − τ_c·sign(q̇)
//! ```
//!
//! # Integrator
//!
//! Semi-implicit (symplectic) Euler at dt = 1 ms, with both friction terms taken implicitly:
//!
//! ```text
//! v*  = (q̇ + dt·(τ + τ_ext − G)/J) / (1 + dt·b/J)            implicit viscous friction
//! q̇'  = shrink(v*, dt·τ_c/J)                                  implicit Coulomb friction
//! q'  = q + dt·q̇'                                             position from the new velocity
//! ```
//!
//! with `shrink(v, δ) = 0` if `|v| ≤ δ`, else `v − δ·sign(v)`. The implicit Coulomb step is the
//! exact solution of the friction inclusion over the step: a joint at rest stays at rest while
//! the net torque is within `τ_c` (sticks), and friction can stop a joint but never reverse it,
//! so it cannot chatter around zero velocity as an explicit `sign(q̇)` would.
//!
//! **Stability.** Friction is dissipative and taken implicitly, so it cannot destabilise the
//! step. For the PD part on a constant set point, with `a = kp·dt²/J` and `c = (kd + b)·dt/J`,
//! one step maps the error `x = q − r` and the velocity `v` as `v' = (1 − c)·v − (kp·dt/J)·x`,
//! `x' = x + dt·v'`, whose characteristic polynomial is `λ² − (2 − a − c)·λ + (1 − c)`. By
//! Jury's criterion both roots lie inside the unit circle if and only if `a > 0`, `0 < c < 2`
//! and `a + 2c < 4`; [`stability_margin`] is `4 − (a + 2c)`. At the shipped gains, even with the
//! rotor's inertia alone (1.6·10⁻³ kg·m², less than any joint sees), the shoulder joints have
//! `a = 0.025`, `c = 0.64` and the distal joints `a = 0.016`, `c = 0.26`: a margin of at least
//! 2.7 of 4, so 1 ms needs no sub-stepping. The integral term adds a slow third pole (its zero
//! `ki/kp` is at 5 rad/s, against a loop bandwidth of 80–160 rad/s).
//!
//! # Guided mode
//!
//! In guided mode (kinesthetic teaching) the joint yields to an external hand: the motor
//! compensates gravity, and follows the reference with a low stiffness `k_g` and damping `d_g`
//! only; the position PID and its integral rest. The joint's limits still hold:
//!
//! ```text
//! u = G(q) + k_g·(r − q) + d_g·(ṙ − q̇)
//!   − kp·(q − q_max)               beyond a position limit (q_min likewise): the servo's own
//!                                 stiffness pushes it back inside
//!   + Δτ_v                        the torque that keeps the step's velocity within the allowed
//!                                 band (a dead-beat brake, stable at any gain)
//! τ = clamp(u, ±τ_max)
//! ```
//!
//! The allowed band is ±`velocity_max`, narrowed towards a limit to `√(2·a_max·d)` at a distance
//! `d` from it, so that braking at `acceleration_max` stops the joint on the limit.
//!
//! A hand stronger than the motor can still push a joint past a limit: the hard stop then holds
//! it, and the impact is counted and latched as it is in normal mode. On leaving guided mode the
//! integral is set to the gravity torque, so the stiff servo takes over without a sag or a kick.
//!
//! # Hard stops
//!
//! Each joint has mechanical stops at its position limits widened by a margin. A step that would
//! carry the joint past a stop puts it on the stop with zero velocity into the stop (an
//! inelastic impact); the impact speed is reported, and a joint resting against a stop is not a
//! new hit.

use rhythm_robot::{JointLimits, ServoParams};

/// Where a joint's mechanical stops are (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardStops {
    /// The lower stop.
    pub lower: f64,
    /// The upper stop.
    pub upper: f64,
}

impl HardStops {
    /// Stops at the position limits, widened by `margin` (rad, ≥ 0) on each side.
    pub fn around(limits: &JointLimits, margin: f64) -> Self {
        Self {
            lower: limits.position_min - margin,
            upper: limits.position_max + margin,
        }
    }
}

/// The controller's set point for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetPoint {
    /// Reference position r (rad).
    pub position: f64,
    /// Reference velocity ṙ (rad/s), the velocity feed-forward.
    pub velocity: f64,
}

/// What the plant sees in one step besides the motor torque.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Load {
    /// Effective inertia J(q) (kg·m²), > 0.
    pub inertia: f64,
    /// Gravity torque G(q) (N·m): what the motor must apply to hold still.
    pub gravity: f64,
    /// External torque τ_ext (N·m), e.g. a push.
    pub external: f64,
}

/// What happened in one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// The position error `r − q` the controller saw at the start of the step (rad).
    pub error: f64,
    /// The motor torque applied over the step (N·m).
    pub torque: f64,
    /// Whether the controller's output reached the torque limit.
    pub saturated: bool,
    /// The speed at which the joint hit a stop in this step (rad/s, ≥ 0), if it did.
    pub impact_speed: Option<f64>,
}

/// The low stiffness and damping a joint keeps in guided mode (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedGains {
    /// `k_g` (N·m/rad).
    pub stiffness: f64,
    /// `d_g` (N·m·s/rad).
    pub damping: f64,
}

/// One joint: its PID, its plant state and its stops.
#[derive(Debug, Clone, PartialEq)]
pub struct JointServo {
    params: ServoParams,
    limits: JointLimits,
    torque_max: f64,
    stops: HardStops,
    /// Position q (rad).
    position: f64,
    /// Velocity q̇ (rad/s).
    velocity: f64,
    /// Integral-term torque I (N·m).
    integral: f64,
    /// Last motor torque (N·m).
    torque: f64,
    /// Whether the joint rests against a stop.
    in_contact: bool,
}

impl JointServo {
    /// A joint at rest at `position` (clamped onto the stops), with no integral.
    pub fn new(params: ServoParams, limits: &JointLimits, stops: HardStops, position: f64) -> Self {
        Self {
            params,
            limits: *limits,
            torque_max: limits.torque_max,
            stops,
            position: position.clamp(stops.lower, stops.upper),
            velocity: 0.0,
            integral: 0.0,
            torque: 0.0,
            in_contact: false,
        }
    }

    /// Position q (rad).
    pub fn position(&self) -> f64 {
        self.position
    }

    /// Velocity q̇ (rad/s).
    pub fn velocity(&self) -> f64 {
        self.velocity
    }

    /// The motor torque of the last step (N·m).
    pub fn torque(&self) -> f64 {
        self.torque
    }

    /// The integral term's torque (N·m).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Whether the joint rests against a stop.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// The servo parameters.
    pub fn params(&self) -> &ServoParams {
        &self.params
    }

    /// The stops.
    pub fn stops(&self) -> &HardStops {
        &self.stops
    }

    /// One step of `dt` seconds: the PID output from the state at the start of the step, then
    /// the plant (see the module documentation).
    pub fn step(&mut self, set_point: SetPoint, load: Load, dt: f64) -> StepReport {
        let p = &self.params;
        let error = set_point.position - self.position;
        let velocity_error = set_point.velocity - self.velocity;
        let unsaturated = p.kp * error + self.integral + p.kd * velocity_error;
        let saturated = unsaturated.abs() >= self.torque_max;
        // Conditional integration: while saturated, only integrate errors that lead out of it.
        if !saturated || error * unsaturated < 0.0 {
            self.integral =
                (self.integral + p.ki * error * dt).clamp(-p.integral_limit, p.integral_limit);
        }
        self.drive(error, unsaturated, load, dt)
    }

    /// Sets the integral term's torque (clamped to its limit): how a servo takes over from
    /// guided mode holding the gravity torque.
    pub fn set_integral(&mut self, torque: f64) {
        let limit = self.params.integral_limit;
        self.integral = if torque.is_finite() {
            torque.clamp(-limit, limit)
        } else {
            0.0
        };
    }

    /// One guided step of `dt` seconds (see the module documentation): the joint yields to
    /// `load.external` within its limits.
    pub fn step_guided(
        &mut self,
        set_point: SetPoint,
        load: Load,
        gains: GuidedGains,
        dt: f64,
    ) -> StepReport {
        let p = &self.params;
        let l = &self.limits;
        let (q, v) = (self.position, self.velocity);
        let error = set_point.position - q;
        let mut u =
            load.gravity + gains.stiffness * error + gains.damping * (set_point.velocity - v);
        if q > l.position_max {
            u -= p.kp * (q - l.position_max);
        } else if q < l.position_min {
            u -= p.kp * (q - l.position_min);
        }
        // The speed allowed towards each limit: the velocity limit, less near a limit so that
        // braking at `acceleration_max` stops the joint on it.
        let a = l.acceleration_max;
        let up = l
            .velocity_max
            .min((2.0 * a * (l.position_max - q).max(0.0)).sqrt());
        let down = l
            .velocity_max
            .min((2.0 * a * (q - l.position_min).max(0.0)).sqrt());
        // The velocity this torque would give (viscous friction implicit, as in the plant), and
        // the torque that brings it within the allowed band in this step.
        let inertia = load.inertia;
        let damped = 1.0 + dt * p.viscous_friction / inertia;
        let v_star = (v + dt * (u + load.external - load.gravity) / inertia) / damped;
        let v_allowed = v_star.clamp(-down, up);
        if v_allowed != v_star {
            u += (v_allowed - v_star) * damped * inertia / dt;
        }
        self.drive(error, u, load, dt)
    }

    /// The motor torque `demanded`, clamped to the torque limit, drives the plant over one step
    /// of `dt` seconds; the step's report, with the position error `error` it started from.
    fn drive(&mut self, error: f64, demanded: f64, load: Load, dt: f64) -> StepReport {
        let torque = demanded.clamp(-self.torque_max, self.torque_max);
        let saturated = demanded.abs() >= self.torque_max;
        let impact_speed = self.integrate(torque, load, dt);
        StepReport {
            error,
            torque,
            saturated,
            impact_speed,
        }
    }

    /// The plant over one step under motor torque `torque`; the impact speed if it hit a stop.
    fn integrate(&mut self, torque: f64, load: Load, dt: f64) -> Option<f64> {
        let p = &self.params;
        self.torque = torque;
        let inertia = load.inertia;
        let drive = torque + load.external - load.gravity;
        let v_star =
            (self.velocity + dt * drive / inertia) / (1.0 + dt * p.viscous_friction / inertia);
        let stick = dt * p.coulomb_friction / inertia;
        let mut velocity = if v_star.abs() <= stick {
            0.0
        } else {
            v_star - stick.copysign(v_star)
        };
        let mut position = self.position + dt * velocity;

        let mut impact_speed = None;
        let beyond = if position > self.stops.upper {
            position = self.stops.upper;
            true
        } else if position < self.stops.lower {
            position = self.stops.lower;
            true
        } else {
            false
        };
        if beyond {
            if !self.in_contact {
                impact_speed = Some(velocity.abs());
            }
            velocity = 0.0;
        }
        self.in_contact = beyond;
        self.position = position;
        self.velocity = velocity;
        impact_speed
    }
}

/// Jury's stability test for the PD loop of one joint under semi-implicit Euler: returns
/// `4 − (2c + a)` with `a = kp·dt²/J`, `c = (kd + b)·dt/J`; the discrete loop is stable when
/// this is positive (and `a`, `c` are). `inertia` is the smallest effective inertia the joint
/// can see.
pub fn stability_margin(params: &ServoParams, inertia: f64, dt: f64) -> f64 {
    let a = params.kp * dt * dt / inertia;
    let c = (params.kd + params.viscous_friction) * dt / inertia;
    4.0 - (2.0 * c + a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhythm_robot::RobotModel;

    fn joint(index: usize) -> (ServoParams, JointLimits) {
        let model = RobotModel::hoap2();
        let j = model.joint(index);
        (j.servo, j.limits)
    }

    /// A joint with its position loop off (no P, I or D): only the plant and friction act.
    fn unpowered(index: usize) -> (ServoParams, JointLimits) {
        let (mut params, limits) = joint(index);
        params.kp = 0.0;
        params.ki = 0.0;
        params.kd = 0.0;
        (params, limits)
    }

    /// A servo at `position` between stops right at its position limits.
    fn between_stops(params: ServoParams, limits: &JointLimits, position: f64) -> JointServo {
        JointServo::new(params, limits, HardStops::around(limits, 0.0), position)
    }

    /// The load of inertia `inertia` (kg·m²) under gravity torque `gravity` and external torque
    /// `external` (N·m).
    fn load(inertia: f64, gravity: f64, external: f64) -> Load {
        Load {
            inertia,
            gravity,
            external,
        }
    }

    #[test]
    fn coulomb_friction_holds_a_joint_against_a_small_torque_and_never_reverses_it() {
        let (params, limits) = unpowered(0);
        let mut s = between_stops(params, &limits, 0.5);
        let load = load(2e-3, 0.0, 0.9 * params.coulomb_friction);
        for _ in 0..1000 {
            s.step(SetPoint::default(), load, 1e-3);
        }
        assert_eq!(s.velocity(), 0.0, "sticks below the friction torque");
        assert_eq!(s.position(), 0.5);

        // Spinning freely at 1 rad/s, friction stops it; the velocity never changes sign.
        s.velocity = 1.0;
        let free = Load {
            external: 0.0,
            ..load
        };
        let mut steps = 0;
        while s.velocity() != 0.0 {
            s.step(SetPoint::default(), free, 1e-3);
            assert!(s.velocity() >= 0.0);
            steps += 1;
            assert!(steps < 1000);
        }
    }

    #[test]
    fn a_stop_is_inelastic_and_counts_one_hit_per_contact() {
        let (p, limits) = unpowered(3);
        let stops = HardStops::around(&limits, 0.0);
        let mut s = between_stops(p, &limits, 0.0);
        let push = load(2e-3, 0.0, 1.0);
        let mut hits = Vec::new();
        for _ in 0..200 {
            if let Some(v) = s.step(SetPoint::default(), push, 1e-3).impact_speed {
                hits.push(v);
            }
            assert!(s.position() <= stops.upper);
        }
        assert_eq!(hits.len(), 1, "resting against the stop is one contact");
        assert!(hits[0] > 0.0);
        assert_eq!(s.position(), stops.upper);
        assert_eq!(s.velocity(), 0.0);
        assert!(s.in_contact());
        // Pulled away and pushed back: a second hit.
        let pull = Load {
            external: -1.0,
            ..push
        };
        for _ in 0..50 {
            s.step(SetPoint::default(), pull, 1e-3);
        }
        assert!(!s.in_contact());
        let mut again = 0;
        for _ in 0..200 {
            again += usize::from(
                s.step(SetPoint::default(), push, 1e-3)
                    .impact_speed
                    .is_some(),
            );
        }
        assert_eq!(again, 1);
    }

    #[test]
    fn the_integral_does_not_wind_up_while_saturated() {
        let (params, limits) = joint(0);
        let mut s = between_stops(params, &limits, 0.0);
        // Blocked by a load far beyond the torque limit: the error stays large and the output
        // saturated; the integral must not grow beyond what it had.
        let blocked = load(5e-3, -20.0, 0.0);
        let target = SetPoint {
            position: 0.0,
            velocity: 0.0,
        };
        for _ in 0..2000 {
            let r = s.step(target, blocked, 1e-3);
            if s.position() < -0.5 {
                assert!(r.saturated);
            }
        }
        assert!(s.integral().abs() <= params.integral_limit);
        assert!(
            s.integral().abs() < 0.5 * params.integral_limit,
            "integrating while saturated would have reached the limit: {}",
            s.integral()
        );
    }

    #[test]
    fn the_shipped_gains_pass_jurys_test_with_a_wide_margin() {
        let model = RobotModel::hoap2();
        for j in model.joints() {
            // The smallest inertia a joint can see is its rotor's alone.
            let margin = stability_margin(&j.servo, j.servo.reflected_inertia(), 1e-3);
            assert!(margin > 2.0, "{}: margin {margin}", j.name());
        }
    }
}
