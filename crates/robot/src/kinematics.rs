//! Forward kinematics of one arm: hand and elbow positions, the 3×4 position Jacobian, and the
//! map from a normalised 2-D point to the arm's workspace rectangle.
//!
//! Frames and axes are those of the crate documentation. The chain of one arm, with `s` the
//! shoulder offset, `L1` the upper arm and `L2` the forearm, `R_a(θ)` a rotation about axis `a`:
//!
//! ```text
//! R1 = R_{−y}(q1)        R2 = R1 · R_x(q2)        R3 = R2 · R_z(q3)        R4 = R3 · R_y(q4)
//! elbow = s + R3 · (0, 0, −L1)
//! hand  = elbow + R4 · (0, 0, −L2)
//! ```
//!
//! `Ri` is the orientation of link i (the link joint i moves). The Jacobian is the geometric one,
//! exact rather than differenced: column i is `a_i × (hand − p_i)`, with `a_i` the world direction
//! of joint i's axis (`−y`, `R1·x`, `R2·z`, `R3·y`) and `p_i` a point on it (the shoulder for
//! J1–J3, the elbow for J4).

use nalgebra::{Matrix3, Matrix3x4, Point3, Vector3, Vector4};

use crate::joints::{Arm, JOINTS_PER_ARM, Joint, LinkLengths};

/// The kinematic and dynamic model of one arm, built by [`RobotModel`](crate::RobotModel).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    pub(crate) arm: Arm,
    pub(crate) shoulder: Vector3<f64>,
    pub(crate) upper_arm: f64,
    pub(crate) forearm: f64,
    pub(crate) gravity: f64,
    pub(crate) lower: Vector4<f64>,
    pub(crate) upper: Vector4<f64>,
    /// +1, or −1 for the joints whose sign the mirroring flips.
    pub(crate) mirror: Vector4<f64>,
    pub(crate) masses: [f64; JOINTS_PER_ARM],
    pub(crate) centers_of_mass: [Vector3<f64>; JOINTS_PER_ARM],
    pub(crate) reflected_inertia: Vector4<f64>,
    pub(crate) workspace: WorkspacePlane,
}

/// The shoulder, elbow and hand positions of one arm configuration (torso frame, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPoints {
    /// Shoulder centre (fixed).
    pub shoulder: Point3<f64>,
    /// Elbow axis centre.
    pub elbow: Point3<f64>,
    /// Hand reference point.
    pub hand: Point3<f64>,
}

/// Everything about one configuration that FK, the Jacobian and the dynamics share.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frames {
    /// Orientation of links 1–4.
    pub rotations: [Matrix3<f64>; JOINTS_PER_ARM],
    /// World direction of joint axes 1–4.
    pub axes: [Vector3<f64>; JOINTS_PER_ARM],
    /// A point on each joint axis.
    pub pivots: [Vector3<f64>; JOINTS_PER_ARM],
    pub elbow: Vector3<f64>,
    pub hand: Vector3<f64>,
}

pub(crate) fn rot_neg_y(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}

pub(crate) fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn rot_y(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

impl ArmModel {
    pub(crate) fn new(
        arm: Arm,
        shoulder: Vector3<f64>,
        links: LinkLengths,
        gravity: f64,
        joints: &[Joint; JOINTS_PER_ARM],
        workspace: WorkspacePlane,
    ) -> Self {
        Self {
            arm,
            shoulder,
            upper_arm: links.upper_arm,
            forearm: links.forearm,
            gravity,
            lower: Vector4::from_fn(|i, _| joints[i].limits.position_min),
            upper: Vector4::from_fn(|i, _| joints[i].limits.position_max),
            mirror: Vector4::from_fn(|i, _| arm.mirror_sign(joints[i].kind)),
            masses: joints.map(|j| j.link.mass),
            centers_of_mass: joints.map(|j| Vector3::from(j.link.center_of_mass)),
            reflected_inertia: Vector4::from_fn(|i, _| joints[i].servo.reflected_inertia()),
            workspace,
        }
    }

    /// Which arm this is.
    pub fn arm(&self) -> Arm {
        self.arm
    }

    /// Lower position limits of the four joints (rad).
    pub fn lower_limits(&self) -> &Vector4<f64> {
        &self.lower
    }

    /// Upper position limits of the four joints (rad).
    pub fn upper_limits(&self) -> &Vector4<f64> {
        &self.upper
    }

    /// Whether every joint of `q` is within its position limits (false if any is NaN).
    pub fn within_limits(&self, q: &Vector4<f64>) -> bool {
        (0..JOINTS_PER_ARM).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// `q` with each joint clamped into its limits; a NaN joint becomes the limit-clamped zero.
    pub fn clamp_to_limits(&self, q: &Vector4<f64>) -> Vector4<f64> {
        Vector4::from_fn(|i, _| {
            let x = if q[i].is_nan() { 0.0 } else { q[i] };
            x.clamp(self.lower[i], self.upper[i])
        })
    }

    /// The configuration whose joint `i` lies the fraction `f[i]` of the way through its range,
    /// measured on the right arm and mirrored for the left, so that the same fractions give
    /// mirror-image poses on the two arms.
    pub fn configuration_at_fractions(&self, f: &Vector4<f64>) -> Vector4<f64> {
        Vector4::from_fn(|i, _| {
            let t = f[i].clamp(0.0, 1.0);
            let (lo, hi) = (self.lower[i], self.upper[i]);
            // Exact at both ends, and exactly negated between mirrored arms.
            let x = if self.mirror[i] < 0.0 {
                hi * (1.0 - t) + lo * t
            } else {
                lo * (1.0 - t) + hi * t
            };
            x.clamp(lo, hi)
        })
    }

    /// The fixed shoulder centre (torso frame, m).
    pub fn shoulder(&self) -> Point3<f64> {
        Point3::from(self.shoulder)
    }

    /// Upper arm plus forearm: the largest distance the hand can be from the shoulder (m).
    pub fn reach(&self) -> f64 {
        self.upper_arm + self.forearm
    }

    /// The rectangle normalised 2-D inputs map onto.
    pub fn workspace(&self) -> &WorkspacePlane {
        &self.workspace
    }

    pub(crate) fn frames(&self, q: &Vector4<f64>) -> Frames {
        let r1 = rot_neg_y(q[0]);
        let r2 = r1 * rot_x(q[1]);
        let r3 = r2 * rot_z(q[2]);
        let r4 = r3 * rot_y(q[3]);
        // The arm points along −z of each link frame.
        let elbow = self.shoulder - r3.column(2) * self.upper_arm;
        let hand = elbow - r4.column(2) * self.forearm;
        Frames {
            rotations: [r1, r2, r3, r4],
            axes: [
                -Vector3::y(),
                r1.column(0).into_owned(),
                r2.column(2).into_owned(),
                r3.column(1).into_owned(),
            ],
            pivots: [self.shoulder, self.shoulder, self.shoulder, elbow],
            elbow,
            hand,
        }
    }

    /// Hand position for configuration `q` (torso frame, m).
    pub fn hand_position(&self, q: &Vector4<f64>) -> Point3<f64> {
        Point3::from(self.frames(q).hand)
    }

    /// Elbow position for configuration `q` (torso frame, m).
    pub fn elbow_position(&self, q: &Vector4<f64>) -> Point3<f64> {
        // J3 turns about the upper arm's own axis, so R2 already gives its direction.
        let r2 = rot_neg_y(q[0]) * rot_x(q[1]);
        Point3::from(self.shoulder - r2.column(2) * self.upper_arm)
    }

    /// Shoulder, elbow and hand positions for configuration `q`.
    pub fn points(&self, q: &Vector4<f64>) -> ArmPoints {
        let f = self.frames(q);
        ArmPoints {
            shoulder: Point3::from(self.shoulder),
            elbow: Point3::from(f.elbow),
            hand: Point3::from(f.hand),
        }
    }

    /// The 3×4 position Jacobian ∂hand/∂q at `q` (m/rad).
    pub fn jacobian(&self, q: &Vector4<f64>) -> Matrix3x4<f64> {
        let f = self.frames(q);
        Self::point_jacobian(&f, &f.hand, JOINTS_PER_ARM)
    }

    /// The hand position and the Jacobian at `q`, sharing one evaluation of the chain.
    pub fn hand_and_jacobian(&self, q: &Vector4<f64>) -> (Point3<f64>, Matrix3x4<f64>) {
        let f = self.frames(q);
        (
            Point3::from(f.hand),
            Self::point_jacobian(&f, &f.hand, JOINTS_PER_ARM),
        )
    }

    /// The Jacobian of a point fixed to link `moved_by` (1–4), whose world position is `point`:
    /// joints beyond `moved_by` do not move it, so their columns are zero.
    pub(crate) fn point_jacobian(
        f: &Frames,
        point: &Vector3<f64>,
        moved_by: usize,
    ) -> Matrix3x4<f64> {
        let mut j = Matrix3x4::zeros();
        for i in 0..moved_by {
            j.set_column(i, &f.axes[i].cross(&(point - f.pivots[i])));
        }
        j
    }
}

/// A rectangle in a vertical plane in front of the robot, and the map from a normalised 2-D
/// point onto it.
///
/// The point `(u, v) ∈ [−1, 1]²` maps to `center + (0, u·width/2, v·height/2)`: `u` runs along +y
/// (towards the robot's left), `v` along +z (up). Inputs outside the square are clamped onto the
/// rectangle's edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspacePlane {
    center: Point3<f64>,
    width: f64,
    height: f64,
}

impl WorkspacePlane {
    /// A rectangle of `width` (along y) by `height` (along z) centred on `center` (m).
    pub fn new(center: Point3<f64>, width: f64, height: f64) -> Self {
        Self {
            center,
            width,
            height,
        }
    }

    /// Centre of the rectangle (torso frame, m).
    pub fn center(&self) -> Point3<f64> {
        self.center
    }

    /// Extent along y (m).
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Extent along z (m).
    pub fn height(&self) -> f64 {
        self.height
    }

    /// The 3-D point of the normalised 2-D point `(u, v)`, or `None` if either is not finite.
    pub fn point(&self, u: f64, v: f64) -> Option<Point3<f64>> {
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        let u = u.clamp(-1.0, 1.0);
        let v = v.clamp(-1.0, 1.0);
        Some(Point3::new(
            self.center.x,
            self.center.y + 0.5 * u * self.width,
            self.center.z + 0.5 * v * self.height,
        ))
    }

    /// The normalised 2-D coordinates of `p` projected onto the plane (not clamped).
    pub fn normalized(&self, p: &Point3<f64>) -> (f64, f64) {
        (
            2.0 * (p.y - self.center.y) / self.width,
            2.0 * (p.z - self.center.z) / self.height,
        )
    }
}
