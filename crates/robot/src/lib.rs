//! The HOAP-2 arm model shared by the rhythm daemon and the simulated joint server.
//!
//! This crate is pure computation: it does no I/O (the caller reads `config/hoap2.toml` and hands
//! the text to [`RobotModel::from_toml_str`]), keeps no clock and holds no global state.
//!
//! * [`joints`]: the arms, the joints of an arm, their limits, links and servo parameters.
//! * [`model`]: the joint table (limits, link masses, servo plant parameters), the TOML schema and
//!   the built-in [`RobotModel::hoap2`] default.
//! * [`kinematics`]: forward kinematics of the hand and elbow, the 3×4 position Jacobian, and the
//!   mapping of a normalised 2-D point onto a rectangle of the reachable workspace.
//! * [`ik`]: damped-least-squares inverse kinematics for a hand position that never leaves the
//!   joint limits.
//! * [`dynamics`]: gravity torques, the point-mass joint-space inertia and the effective inertia a
//!   simulated servo sees.
//! * [`limits`]: limit checks and clamps, and the [`TargetShaper`] that owns the invariant "no
//!   target beyond a joint's position, velocity or acceleration limit".
//! * [`urdf`]: the URDF of both arms generated from the model, and each URDF joint's transform
//!   at a configuration (what Foxglove's 3D panel draws the arm from).
//!
//! # Conventions
//!
//! **Joint order.** Eight joints, indexed `0..8`: indices 0–3 are the right arm, 4–7 the left arm,
//! each arm in the order shoulder pitch (J1), shoulder roll (J2), upper-arm yaw (J3), elbow (J4).
//! [`Arm::joint_index`] and [`JOINT_NAMES`] spell this out.
//!
//! **Base frame.** The torso frame: origin on the body's mid-sagittal plane at the height of the
//! shoulder joints (midway between the two shoulder centres), x forward, y to the robot's left,
//! z up. Gravity acts along −z. Lengths are metres, angles radians, torques newton-metres.
//!
//! **Zero configuration.** All angles zero: both arms hang straight down (hand at
//! shoulder + (0, 0, −(upper arm + forearm))), elbows straight.
//!
//! **Joint axes** (the same, in the base frame at the zero configuration, for both arms):
//!
//! | joint | axis | positive rotation, right arm |
//! |---|---|---|
//! | J1 shoulder pitch | −y | raises the arm forwards |
//! | J2 shoulder roll | +x, after J1 | swings the arm towards +y (adduction; the right arm abducts with negative angles) |
//! | J3 upper-arm yaw | +z along the upper arm, after J1, J2 | turns a forwards-pointing forearm towards +y (internal rotation) |
//! | J4 elbow | +y, after J1, J2, J3 | moves the hand backwards (flexion is negative) |
//!
//! **Mirroring.** The left arm is the mirror image of the right arm in the x–z plane
//! (y ↦ −y). Because both arms share the axes above, the left arm's pose that mirrors a right-arm
//! configuration (q1, q2, q3, q4) is (q1, −q2, −q3, q4): roll and yaw change sign, pitch and elbow
//! do not. The left arm's limits follow: for roll and yaw, the right arm's range [min, max]
//! becomes [−max, −min]; pitch and elbow ranges are copied. Velocity, acceleration and torque
//! limits, masses and servo parameters are copied, and each link's centre of mass has its y
//! coordinate negated. Forward kinematics then satisfies `hand_left(mirror(q)) = mirror(hand_right(q))`
//! whenever the two shoulder offsets are mirror images (they are in the shipped model).

//!
//! # Example: one daemon tick
//!
//! ```
//! use rhythm_robot::{Arm, IkOptions, RobotModel, TargetShaper};
//!
//! let model = RobotModel::hoap2(); // or RobotModel::from_toml_str(&text)?
//! let mut shaper = TargetShaper::new(&model, 0.01, &model.rest_configuration())?;
//!
//! // A normalised 2-D input for the right hand, solved from the previous IK answer (here the
//! // rest pose; warm-starting from the last answer keeps successive solutions continuous).
//! let previous_answer = Arm::Right.joints_of(&model.rest_configuration());
//! let ik = model
//!     .arm(Arm::Right)
//!     .solve_ik_on_workspace(0.3, -0.5, &previous_answer, &IkOptions::default())?;
//! assert!(ik.converged);
//!
//! // The left arm holds where it is; every joint passes through the shaper.
//! let mut desired = shaper.positions();
//! Arm::Right.set_joints(&mut desired, &ik.joints);
//! let targets = shaper.step(&desired);
//! assert!(model.within_limits(&targets));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod dynamics;
pub mod ik;
pub mod joints;
pub mod kinematics;
pub mod limits;
pub mod model;
pub mod urdf;

pub use ik::{IkError, IkOptions, IkSolution};
pub use joints::{
    Arm, JOINT_COUNT, JOINT_NAMES, JOINTS_PER_ARM, Joint, JointKind, JointLimits, LinkLengths,
    LinkParams, ServoParams,
};
pub use kinematics::{ArmModel, ArmPoints, WorkspacePlane};
pub use limits::{JointCommand, JointMask, JointShaper, ShaperError, StepClamp, TargetShaper};
pub use model::{
    ArmSpec, ArmsSpec, JointSpec, JointsSpec, ModelError, RobotModel, RobotSpec, WorkspaceSpec,
};

/// Re-exported so callers name the same nalgebra types this crate's API uses.
pub use nalgebra;
