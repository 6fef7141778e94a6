//! Damped-least-squares inverse kinematics of one arm's hand position, within the joint limits.
//!
//! The solver is a projected Levenberg–Marquardt iteration on the box of joint limits. At a
//! configuration `q` inside the box, with error `e = target − hand(q)` and Jacobian `J`:
//!
//! 1. **Active set.** A joint that sits on a limit and whose step would push it further out is
//!    frozen: its Jacobian column is zeroed and the step recomputed, until no more joints freeze.
//! 2. **Step.** `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` (a 3×3 Cholesky solve), scaled down so that no joint
//!    moves more than `max_step`.
//! 3. **Projection.** The candidate `q' = clamp(q + Δq)` is clamped into the limits, so every
//!    iterate, and hence every answer, is within the limits, whatever the target.
//! 4. **Damping schedule.** If `|e(q')| < |e(q)|` the step is taken and λ shrinks (÷3, down to
//!    `min_damping`); otherwise it is refused and λ grows (×10). λ beyond `max_damping`, or a
//!    step that gains less than 10⁻³ of the tolerance, means no descent direction is left: a
//!    local minimum of the distance within the box, which is how an unreachable target ends.
//!
//! The arm is redundant for a 3-D position (4 joints); the minimum-norm step keeps the answer
//! near the warm start, so a stream of nearby targets gives a continuous stream of solutions.
//!
//! **Restarts.** If the warm start does not converge (a joint limit can trap the descent away
//! from a reachable target: from a random start about one solve in four ends so), the solver
//! restarts, alternating between two kinds of start until `restarts` have been tried:
//!
//! * *Closed-form candidates*, best first. The distance from shoulder to target fixes the elbow
//!   angle up to its sign (law of cosines); the elbow then lies on a circle about the
//!   shoulder–target line, and each point of that circle (the swivel angle, sampled every 15°)
//!   fixes pitch and roll through the upper arm's direction (two roll branches) and yaw through
//!   the forearm's. They are ranked by how far they lie outside the limits, then by their
//!   distance from the warm start, and clamped into the limits. One within the limits is
//!   already exact, so the first restart usually converges at once, on the answer nearest the
//!   warm start. They also cover the elbow's thin hyperextended branch (0 to 0.017 rad), which
//!   descent from a flexed start cannot reach across the straight-arm singularity.
//! * *Fixed seeds* spread over the shoulder joints' ranges (mirror images on the two arms),
//!   with the elbow at the angle the distance requires. Near the shoulder's gimbal singularity
//!   (upper arm along ±y, roll near −π/2) pitch changes too fast with the swivel angle for the
//!   sampled candidates to land within the limits, and descent from these seeds does better.
//!
//! Measured on random round trips (target = FK of a uniform configuration within the limits,
//! warm start another one): together they left no failure in 5·10⁶ (`restarts` = 8), where the
//! candidates alone failed about 1 in 10⁴ and the seeds alone about 1 in 10⁶.
//!
//! **Ending the search.** No configuration brings the hand closer to the target than the shell
//! of shoulder–hand distances that the link lengths and the elbow's range allow; an answer
//! within `tolerance` of that bound is optimal, so it ends the search as convergence does (a
//! target beyond full reach in a direction the straight arm can point costs a few steps, not
//! every restart). A restart replaces the best answer so far only if it is closer to the target
//! by more than `tolerance`, so ties go to the warm start and continuity. Everything is
//! deterministic, the solver does not allocate, and the work is bounded by
//! `max_iterations × (1 + restarts)` step evaluations.

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Point3, Vector3, Vector4};

use crate::joints::JOINTS_PER_ARM;
use crate::kinematics::{ArmModel, rot_neg_y, rot_x};

/// Swivel angles sampled for the closed-form restart candidates (every 15°).
const SWIVEL_SAMPLES: usize = 24;

/// Candidates per target: each swivel sample, for two elbow signs and two roll branches.
const MAX_CANDIDATES: usize = 4 * SWIVEL_SAMPLES;

/// Fixed restart seeds for pitch, roll and yaw, as fractions of each joint's range (see
/// [`ArmModel::configuration_at_fractions`]); the elbow is set from the target's distance.
/// Chosen to cover raised, lowered, forwards, backwards and abducted upper-arm postures with
/// both yaw directions.
const SEED_FRACTIONS: [[f64; 3]; 8] = [
    [0.5, 0.5, 0.5],
    [0.35, 0.8, 0.5],
    [0.75, 0.5, 0.3],
    [0.25, 0.3, 0.7],
    [0.6, 0.9, 0.2],
    [0.4, 0.2, 0.8],
    [0.85, 0.7, 0.6],
    [0.15, 0.6, 0.4],
];

/// Below this, a sine counts as zero and the joint it would determine is free.
const DEGENERATE: f64 = 1e-9;

/// An accepted step that brings the hand closer by less than this fraction of the tolerance
/// counts as a stall: the attempt has found its local minimum.
const STALL_FRACTION: f64 = 1e-3;

/// Tuning of [`ArmModel::solve_ik`]. The defaults suit the HOAP-2 arm at 100 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Hand position error at which the solve counts as converged (m). Default 1e-9.
    pub tolerance: f64,
    /// Step evaluations per attempt (the warm start and each restart). Default 64.
    pub max_iterations: usize,
    /// Restarts when the warm start does not converge, alternating closed-form candidates and
    /// fixed seeds (see the module documentation; 16 at most are used). 0 keeps the answer on
    /// the warm start's branch. Default 8.
    pub restarts: usize,
    /// Initial damping λ (m). Default 1e-2.
    pub initial_damping: f64,
    /// Smallest damping λ (m); > 0 keeps the solve defined at singular configurations.
    /// Default 1e-7.
    pub min_damping: f64,
    /// Damping beyond which an attempt stops as stationary (m). Default 10.
    pub max_damping: f64,
    /// Largest change of any joint in one step (rad). Default 0.5.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-9,
            max_iterations: 64,
            restarts: 8,
            initial_damping: 1e-2,
            min_damping: 1e-7,
            max_damping: 10.0,
            max_step: 0.5,
        }
    }
}

impl IkOptions {
    fn validate(&self) -> Result<(), IkError> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.tolerance) {
            return Err(IkError::InvalidOptions("tolerance must be finite and > 0"));
        }
        if !(positive(self.min_damping)
            && self.initial_damping.is_finite()
            && self.max_damping.is_finite()
            && self.min_damping <= self.initial_damping
            && self.initial_damping <= self.max_damping)
        {
            return Err(IkError::InvalidOptions(
                "damping must satisfy 0 < min_damping <= initial_damping <= max_damping < inf",
            ));
        }
        if !positive(self.max_step) {
            return Err(IkError::InvalidOptions("max_step must be finite and > 0"));
        }
        Ok(())
    }
}

/// The answer of [`ArmModel::solve_ik`]: the best configuration found, always within the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles (rad), within the position limits.
    pub joints: Vector4<f64>,
    /// Whether `residual <= tolerance`.
    pub converged: bool,
    /// Distance from the hand at `joints` to the target (m).
    pub residual: f64,
    /// Step evaluations spent, over all attempts.
    pub iterations: usize,
}

/// Why [`ArmModel::solve_ik`] refused to start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum IkError {
    /// A target coordinate is NaN or infinite.
    #[error("inverse kinematics: the target is not finite")]
    NonFiniteTarget,
    /// A joint of the warm start is NaN or infinite.
    #[error("inverse kinematics: the warm start is not finite")]
    NonFiniteSeed,
    /// An [`IkOptions`] field is out of range.
    #[error("inverse kinematics: {0}")]
    InvalidOptions(&'static str),
}

/// `|e|` without overflow for huge (finite) targets, where `e.norm()` would square past f64.
fn distance(e: &Vector3<f64>) -> f64 {
    let n2 = e.norm_squared();
    if n2.is_finite() {
        n2.sqrt()
    } else {
        let m = e.amax();
        m * (e / m).norm()
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Candidate {
    joints: Vector4<f64>,
    /// How far outside the limits (rad, summed over joints).
    violation: f64,
    /// Squared joint-space distance from the warm start (rad²).
    distance: f64,
}

struct Attempt {
    joints: Vector4<f64>,
    residual: f64,
    iterations: usize,
}

impl ArmModel {
    /// The configuration within the joint limits whose hand is nearest `target` (torso frame, m),
    /// searched from the warm start `seed` (clamped into the limits first).
    ///
    /// The answer is within the limits for every target, reachable or not; `converged` says
    /// whether it reaches the target within `options.tolerance`.
    pub fn solve_ik(
        &self,
        target: &Point3<f64>,
        seed: &Vector4<f64>,
        options: &IkOptions,
    ) -> Result<IkSolution, IkError> {
        options.validate()?;
        if !target.iter().all(|x| x.is_finite()) {
            return Err(IkError::NonFiniteTarget);
        }
        if !seed.iter().all(|x| x.is_finite()) {
            return Err(IkError::NonFiniteSeed);
        }
        let target = target.coords;
        // No configuration brings the hand closer than the link lengths and the elbow's range
        // allow; an answer within tolerance of that bound is optimal and ends the search.
        let done = self.distance_bound(&target) + options.tolerance;
        let mut best = self.descend(&target, seed, done, options);
        let mut iterations = best.iterations;
        if best.residual > done && options.restarts > 0 {
            let mut buffer = [Candidate::default(); MAX_CANDIDATES];
            let count =
                self.closed_form_candidates(&target, &self.clamp_to_limits(seed), &mut buffer);
            let candidates = &mut buffer[..count];
            // Unstable sort: no allocation; ties are broken the same way for the same input.
            candidates.sort_unstable_by(|a, b| {
                a.violation
                    .total_cmp(&b.violation)
                    .then(a.distance.total_cmp(&b.distance))
            });
            // Alternate the closed-form candidates, best first, with the fixed seeds: the
            // candidates are exact wherever they fall within the limits, but near the
            // shoulder's gimbal singularity (upper arm along ±y) their pitch varies too fast
            // with the swivel angle to be sampled, and there the seeds' descent does better.
            let elbow = (-self.elbow_angle_for_distance(distance(&(target - self.shoulder))))
                .clamp(self.lower[3], self.upper[3]);
            let seeds = SEED_FRACTIONS.iter().map(|f| {
                let mut q = self.configuration_at_fractions(&Vector4::new(f[0], f[1], f[2], 0.0));
                q[3] = elbow;
                q
            });
            let mut closed_form = candidates.iter().map(|c| self.clamp_to_limits(&c.joints));
            let starts = seeds
                .flat_map(|fixed| [closed_form.next(), Some(fixed)])
                .flatten();
            let mut previous: Option<Vector4<f64>> = None;
            let mut restarts = 0;
            for start in starts {
                if restarts == options.restarts || best.residual <= done {
                    break;
                }
                if previous.is_some_and(|p| (p - start).amax() <= DEGENERATE) {
                    continue;
                }
                previous = Some(start);
                restarts += 1;
                let attempt = self.descend(&target, &start, done, options);
                iterations += attempt.iterations;
                if attempt.residual < best.residual - options.tolerance {
                    best = attempt;
                }
            }
        }
        debug_assert!(self.within_limits(&best.joints));
        Ok(IkSolution {
            joints: best.joints,
            converged: best.residual <= options.tolerance,
            residual: best.residual,
            iterations,
        })
    }

    /// [`solve_ik`](Self::solve_ik) for the normalised 2-D point `(u, v)` of this arm's
    /// [workspace rectangle](crate::WorkspacePlane::point).
    pub fn solve_ik_on_workspace(
        &self,
        u: f64,
        v: f64,
        seed: &Vector4<f64>,
        options: &IkOptions,
    ) -> Result<IkSolution, IkError> {
        let target = self
            .workspace()
            .point(u, v)
            .ok_or(IkError::NonFiniteTarget)?;
        self.solve_ik(&target, seed, options)
    }

    /// The magnitude of the elbow angle that puts the hand `distance` from the shoulder, by the
    /// law of cosines (0 beyond full reach, π at zero distance).
    fn elbow_angle_for_distance(&self, distance: f64) -> f64 {
        let (l1, l2) = (self.upper_arm, self.forearm);
        let c = (distance * distance - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        c.clamp(-1.0, 1.0).acos()
    }

    /// How far `q` lies outside the limits, summed over the joints (rad).
    fn violation(&self, q: &Vector4<f64>) -> f64 {
        (0..JOINTS_PER_ARM)
            .map(|i| (self.lower[i] - q[i]).max(0.0) + (q[i] - self.upper[i]).max(0.0))
            .sum()
    }

    /// Of `angle − 2π`, `angle` and `angle + 2π`, the one nearest the range of joint `i`.
    fn wrap_towards_range(&self, i: usize, angle: f64) -> f64 {
        let outside = |x: f64| (self.lower[i] - x).max(0.0) + (x - self.upper[i]).max(0.0);
        [angle - TAU, angle + TAU]
            .into_iter()
            .fold(
                angle,
                |best, x| if outside(x) < outside(best) { x } else { best },
            )
    }

    /// Closed-form configurations whose hand is at `target` or, if the link lengths cannot
    /// span the distance, on the ray from the shoulder towards it at the nearest distance they
    /// can. The joints may lie outside their limits (the ranking sees that). Writes them into
    /// `out` and returns how many. Joints the geometry leaves free (pitch with the upper arm
    /// along ±y, yaw with the elbow straight) take their value from `seed`.
    fn closed_form_candidates(
        &self,
        target: &Vector3<f64>,
        seed: &Vector4<f64>,
        out: &mut [Candidate; MAX_CANDIDATES],
    ) -> usize {
        let (l1, l2) = (self.upper_arm, self.forearm);
        let t = target - self.shoulder;
        let d = distance(&t);
        // Scaled by the largest component first, so that a huge target still has a direction.
        let largest = t.amax();
        let dir = if largest > DEGENERATE {
            (t / largest).normalize()
        } else {
            -Vector3::z()
        };
        // Two unit vectors spanning the plane of the elbow circle.
        let helper = if dir.x.abs() <= dir.y.abs() && dir.x.abs() <= dir.z.abs() {
            Vector3::x()
        } else if dir.y.abs() <= dir.z.abs() {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let n1 = dir.cross(&helper).normalize();
        let n2 = dir.cross(&n1);

        // Both signs of the elbow angle, unclamped: a candidate reaches the target, and the
        // ranking counts an elbow beyond its limits like any other joint.
        let theta = self.elbow_angle_for_distance(d);
        let elbows = if theta > DEGENERATE {
            [Some(-theta), Some(theta)]
        } else {
            [Some(0.0), None]
        };
        let mut count = 0;
        for q4 in elbows.into_iter().flatten() {
            // The distance this elbow angle gives (the target's, unless it is out of reach), and
            // the elbow circle for a hand that far along `dir`: centre `dir·a`, radius `r`.
            let reach = (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * q4.cos()).sqrt();
            if reach <= DEGENERATE {
                continue;
            }
            let hand = dir * reach;
            let a = (reach * reach + l1 * l1 - l2 * l2) / (2.0 * reach);
            let r = (l1 * l1 - a * a).max(0.0).sqrt();
            let samples = if r > DEGENERATE { SWIVEL_SAMPLES } else { 1 };
            let s4 = q4.sin();
            for k in 0..samples {
                let psi = TAU * k as f64 / SWIVEL_SAMPLES as f64;
                let elbow = dir * a + (n1 * psi.cos() + n2 * psi.sin()) * r;
                // Upper arm direction u = R_{−y}(q1) R_x(q2) (0, 0, −1)
                //                       = (sin q1 cos q2, sin q2, −cos q1 cos q2).
                let u = elbow.normalize();
                let roll = u.y.clamp(-1.0, 1.0).asin();
                let other_roll = if roll >= 0.0 { PI - roll } else { -PI - roll };
                for q2 in [roll, other_roll] {
                    let c2 = q2.cos();
                    let q1 = if c2.abs() > DEGENERATE {
                        self.wrap_towards_range(0, (u.x / c2).atan2(-u.z / c2))
                    } else {
                        seed[0]
                    };
                    // Forearm direction in the upper arm's frame:
                    // R2ᵀ f = (−sin q4 cos q3, −sin q4 sin q3, −cos q4).
                    let f = (hand - elbow) / l2;
                    let f2 = (rot_neg_y(q1) * rot_x(q2)).transpose() * f;
                    let q3 = if s4.abs() > DEGENERATE {
                        self.wrap_towards_range(2, (-f2.y / s4).atan2(-f2.x / s4))
                    } else {
                        seed[2]
                    };
                    let joints = Vector4::new(q1, q2, q3, q4);
                    out[count] = Candidate {
                        joints,
                        violation: self.violation(&joints),
                        distance: (joints - seed).norm_squared(),
                    };
                    count += 1;
                }
            }
        }
        count
    }

    /// A lower bound on the distance from the hand to `target` over all configurations: the
    /// target's distance from the shoulder outside the shell of distances `[d_min, d_max]`
    /// that the elbow's range gives the hand (m).
    fn distance_bound(&self, target: &Vector3<f64>) -> f64 {
        let (l1, l2) = (self.upper_arm, self.forearm);
        let (lo, hi) = (self.lower[3], self.upper[3]);
        let cos_max = if lo <= 0.0 && hi >= 0.0 {
            1.0
        } else {
            lo.cos().max(hi.cos())
        };
        let cos_min = if lo <= -PI || hi >= PI {
            -1.0
        } else {
            lo.cos().min(hi.cos())
        };
        let span = |c: f64| (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c).max(0.0).sqrt();
        let d = distance(&(target - self.shoulder));
        (d - span(cos_max)).max(span(cos_min) - d).max(0.0)
    }

    /// Projected Levenberg–Marquardt from `start` until the error is at most `done`, the
    /// iteration budget is spent, or no descent step is left.
    fn descend(
        &self,
        target: &Vector3<f64>,
        start: &Vector4<f64>,
        done: f64,
        opts: &IkOptions,
    ) -> Attempt {
        // A step is capped at `max_step` anyway, so an error much longer than the arm's reach
        // only needs its direction: shortening it keeps the solve finite for huge targets.
        let longest_error = 10.0 * self.reach();
        let stall = STALL_FRACTION * opts.tolerance;
        let mut q = self.clamp_to_limits(start);
        let (mut hand, mut jac) = self.hand_and_jacobian(&q);
        let mut e = target - hand.coords;
        let mut err = distance(&e);
        let mut lambda = opts.initial_damping;
        let mut iterations = 0;
        while err > done && iterations < opts.max_iterations {
            iterations += 1;
            let e_step = if err > longest_error {
                (e / e.amax()).normalize() * longest_error
            } else {
                e
            };
            let candidate = self
                .constrained_step(&q, &jac, &e_step, lambda, opts.max_step)
                .map(|dq| self.clamp_to_limits(&(q + dq)));
            let improved = candidate.and_then(|q_new| {
                let (hand_new, jac_new) = self.hand_and_jacobian(&q_new);
                let e_new = target - hand_new.coords;
                let err_new = distance(&e_new);
                // err − err_new from |e|² − |e_new|² = 2 e·Δh − |Δh|², free of the cancellation
                // that would hide the hand's motion behind a far target's distance.
                let dh = hand_new - hand;
                let decrease = (2.0 * e.dot(&dh) - dh.norm_squared()) / (err + err_new);
                (decrease > 0.0).then_some((q_new, hand_new, jac_new, e_new, err_new, decrease))
            });
            match improved {
                Some((q_new, hand_new, jac_new, e_new, err_new, decrease)) => {
                    q = q_new;
                    hand = hand_new;
                    jac = jac_new;
                    e = e_new;
                    err = err_new;
                    lambda = (lambda / 3.0).max(opts.min_damping);
                    if decrease <= stall {
                        break;
                    }
                }
                None => {
                    lambda *= 10.0;
                    if lambda > opts.max_damping {
                        break;
                    }
                }
            }
        }
        Attempt {
            joints: q,
            residual: err,
            iterations,
        }
    }

    /// The damped least-squares step with the joints that sit on a limit and would leave it
    /// frozen, scaled to at most `max_step` per joint. `None` if the 3×3 system is not positive
    /// definite, which the damping rules out except through non-finite input.
    fn constrained_step(
        &self,
        q: &Vector4<f64>,
        jac: &nalgebra::Matrix3x4<f64>,
        e: &Vector3<f64>,
        lambda: f64,
        max_step: f64,
    ) -> Option<Vector4<f64>> {
        let mut j = *jac;
        let damping = Matrix3::identity() * (lambda * lambda);
        let mut dq;
        loop {
            let y = (j * j.transpose() + damping).cholesky()?.solve(e);
            dq = j.transpose() * y;
            let mut froze = false;
            for i in 0..JOINTS_PER_ARM {
                let outwards = (q[i] <= self.lower[i] && dq[i] < 0.0)
                    || (q[i] >= self.upper[i] && dq[i] > 0.0);
                if outwards && j.column(i).iter().any(|&x| x != 0.0) {
                    j.column_mut(i).fill(0.0);
                    froze = true;
                }
            }
            if !froze {
                break;
            }
        }
        let largest = dq.amax();
        if largest > max_step {
            dq *= max_step / largest;
        }
        dq.iter().all(|x| x.is_finite()).then_some(dq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joints::Arm;
    use crate::model::RobotModel;

    /// Every closed-form candidate for a reachable target puts the hand on the target, whether
    /// or not it is within the limits; for an unreachable one it lies on the ray towards it.
    #[test]
    fn closed_form_candidates_reach_the_target() {
        let model = RobotModel::hoap2();
        for arm in Arm::ALL {
            let a = model.arm(arm);
            for (i, f) in [
                [0.1, 0.2, 0.3, 0.4],
                [0.9, 0.5, 0.1, 0.7],
                [0.5, 0.95, 0.8, 0.15],
                [0.3, 0.05, 0.5, 0.999],
                [0.7, 0.6, 0.02, 0.5],
            ]
            .into_iter()
            .enumerate()
            {
                let q = a.configuration_at_fractions(&Vector4::from(f));
                let target = a.hand_position(&q).coords;
                let mut out = [Candidate::default(); MAX_CANDIDATES];
                let n = a.closed_form_candidates(&target, &Vector4::zeros(), &mut out);
                assert!(n >= SWIVEL_SAMPLES, "{n}");
                for c in &out[..n] {
                    let err = (a.hand_position(&c.joints).coords - target).norm();
                    assert!(
                        err < 1e-12,
                        "{arm:?} case {i}: {} misses by {err}",
                        c.joints
                    );
                }
                // The true configuration is (near) one of them, within the limits.
                assert!(
                    out[..n].iter().any(|c| c.violation == 0.0),
                    "{arm:?} case {i}"
                );
            }
        }
    }
}
