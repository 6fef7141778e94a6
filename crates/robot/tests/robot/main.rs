//! Tests of rhythm-robot, one module per module of the crate.

mod dynamics;
mod ik;
mod kinematics;
mod limits;
mod model;

use proptest::prelude::*;
use rhythm_robot::nalgebra::Vector4;
use rhythm_robot::{Arm, ArmModel, RobotModel};

/// The shipped model; every test runs against it.
fn hoap2() -> RobotModel {
    RobotModel::hoap2()
}

/// Either arm.
fn any_arm() -> impl Strategy<Value = Arm> {
    prop_oneof![Just(Arm::Right), Just(Arm::Left)]
}

/// A configuration of `arm` drawn uniformly within its limits.
fn within_limits(arm: &ArmModel) -> impl Strategy<Value = Vector4<f64>> + use<> {
    let (lo, hi) = (*arm.lower_limits(), *arm.upper_limits());
    [lo[0]..=hi[0], lo[1]..=hi[1], lo[2]..=hi[2], lo[3]..=hi[3]].prop_map(Vector4::from)
}

/// The pose that mirrors right-arm configuration `q` on the left arm (and back).
fn mirror(q: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(q[0], -q[1], -q[2], q[3])
}
