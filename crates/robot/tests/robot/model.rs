//! The joint table, the TOML schema and the built-in model.

use rhythm_robot::{Arm, JOINT_COUNT, JOINT_NAMES, JointKind, JointLimits, ModelError, RobotModel};

use crate::hoap2;

const SHIPPED: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../config/hoap2.toml"
));

#[test]
fn shipped_file_is_the_builtin_model() {
    let parsed = RobotModel::from_toml_str(SHIPPED).expect("config/hoap2.toml parses");
    assert_eq!(parsed, hoap2());
}

#[test]
fn serialised_model_parses_back_to_itself() {
    let model = hoap2();
    let text = model.to_toml_string();
    assert_eq!(RobotModel::from_toml_str(&text).expect("round trip"), model);
}

fn parse_error(text: &str) -> String {
    match RobotModel::from_toml_str(text) {
        Err(ModelError::Parse(e)) => e.to_string(),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn misspelt_joint_key_is_rejected_by_name() {
    let text = SHIPPED.replacen("velocity_max = 5.0", "velocity_maxx = 5.0", 1);
    assert_ne!(text, SHIPPED);
    let msg = parse_error(&text);
    assert!(msg.contains("velocity_maxx"), "{msg}");
}

#[test]
fn unknown_key_is_rejected_at_every_level() {
    for (from, to, key) in [
        (
            "gravity = 9.80665",
            "gravity = 9.80665\ngravty = 9.8",
            "gravty",
        ),
        (
            "upper_arm = 0.101",
            "upper_arm = 0.101\nhand = 0.02",
            "hand",
        ),
        ("[joints.elbow.servo]", "[joints.elbow.srvo]", "srvo"),
        ("[arms.left.workspace]", "[arms.left.workspac]", "workspac"),
        ("kd = 0.4", "kd = 0.4\nkf = 0.1", "kf"),
        ("width = 0.1", "width = 0.1\ndepth = 0.1", "depth"),
        ("mass = 0.168", "mass = 0.168\ninertia = 1e-4", "inertia"),
    ] {
        let text = SHIPPED.replacen(from, to, 1);
        assert_ne!(text, SHIPPED, "{from}");
        let msg = parse_error(&text);
        assert!(msg.contains(key), "{key}: {msg}");
    }
}

#[test]
fn missing_key_is_rejected_by_name() {
    let text = SHIPPED.replacen("integral_limit = 2.0", "", 1);
    let msg = parse_error(&text);
    assert!(msg.contains("integral_limit"), "{msg}");
}

fn invalid_key(text: &str) -> String {
    match RobotModel::from_toml_str(text) {
        Err(ModelError::Invalid { key, .. }) => key,
        other => panic!("expected a validation error, got {other:?}"),
    }
}

#[test]
fn out_of_range_values_are_rejected_with_their_key() {
    for (from, to, key) in [
        (
            "position_min = -2.007",
            "position_min = 0.5",
            "joints.elbow.position_min",
        ),
        (
            "velocity_max = 5.0",
            "velocity_max = 0.0",
            "joints.shoulder_pitch.velocity_max",
        ),
        (
            "acceleration_max = 50.0",
            "acceleration_max = -1.0",
            "joints.shoulder_pitch.acceleration_max",
        ),
        (
            "mass = 0.201",
            "mass = -0.2",
            "joints.shoulder_roll.link.mass",
        ),
        ("forearm = 0.100", "forearm = nan", "links.forearm"),
        (
            "gear_ratio = 400.0",
            "gear_ratio = 0.0",
            "joints.shoulder_pitch.servo.gear_ratio",
        ),
        (
            "height = 0.1",
            "height = inf",
            "arms.right.workspace.height",
        ),
        (
            "shoulder_offset = [0.0, 0.111, 0.0]",
            "shoulder_offset = [0.0, inf, 0.0]",
            "arms.left.shoulder_offset",
        ),
    ] {
        let text = SHIPPED.replacen(from, to, 1);
        assert_ne!(text, SHIPPED, "{from}");
        assert_eq!(invalid_key(&text), key);
    }
}

#[test]
fn right_arm_has_the_reference_figures() {
    let model = hoap2();
    let expected = [
        (-1.588, 2.635, 0.199),
        (-1.676, 0.017, 0.201),
        (-1.588, 1.588, 0.218),
        (-2.007, 0.017, 0.168),
    ];
    for (k, (min, max, mass)) in expected.into_iter().enumerate() {
        let j = model.joint(k);
        assert_eq!(j.arm, Arm::Right);
        assert_eq!(j.kind, JointKind::ALL[k]);
        assert_eq!((j.limits.position_min, j.limits.position_max), (min, max));
        assert_eq!(j.limits.velocity_max, 5.0);
        assert_eq!(j.limits.torque_max, 9.0);
        assert_eq!(j.link.mass, mass);
    }
    let links = model.spec().links;
    assert_eq!((links.upper_arm, links.forearm), (0.101, 0.100));
}

#[test]
fn left_arm_mirrors_roll_and_yaw_ranges() {
    let model = hoap2();
    for kind in JointKind::ALL {
        let right = model.joint(Arm::Right.joint_index(kind));
        let left = model.joint(Arm::Left.joint_index(kind));
        let (r, l) = (right.limits, left.limits);
        match kind {
            JointKind::ShoulderRoll | JointKind::UpperArmYaw => {
                assert_eq!(l.position_min, -r.position_max, "{kind:?}");
                assert_eq!(l.position_max, -r.position_min, "{kind:?}");
            }
            JointKind::ShoulderPitch | JointKind::Elbow => {
                assert_eq!(l, r, "{kind:?}");
            }
        }
        assert_eq!(
            JointLimits {
                position_min: 0.0,
                position_max: 0.0,
                ..l
            },
            JointLimits {
                position_min: 0.0,
                position_max: 0.0,
                ..r
            }
        );
        assert_eq!(left.servo, right.servo);
        assert_eq!(left.link.mass, right.link.mass);
        let (rc, lc) = (right.link.center_of_mass, left.link.center_of_mass);
        assert_eq!(lc, [rc[0], -rc[1], rc[2]]);
    }
    let left_roll = model.joint(5).limits;
    assert_eq!(
        (left_roll.position_min, left_roll.position_max),
        (-0.017, 1.676)
    );
}

#[test]
fn joint_indices_and_names_agree() {
    let model = hoap2();
    for (i, joint) in model.joints().iter().enumerate() {
        assert_eq!(joint.index(), i);
        assert_eq!(joint.name(), JOINT_NAMES[i]);
        assert_eq!(
            joint.name(),
            format!("{}_{}", joint.arm.name(), joint.kind.name())
        );
    }
    assert_eq!(Arm::Left.joint_index(JointKind::Elbow), JOINT_COUNT - 1);
    assert_eq!(Arm::Right.joint_index(JointKind::ShoulderPitch), 0);
}

#[test]
fn arm_joint_vectors_round_trip() {
    let mut q = [0.0; JOINT_COUNT];
    for (i, x) in q.iter_mut().enumerate() {
        *x = i as f64;
    }
    let left = Arm::Left.joints_of(&q);
    assert_eq!(left.as_slice(), &[4.0, 5.0, 6.0, 7.0]);
    let mut out = [0.0; JOINT_COUNT];
    Arm::Right.set_joints(&mut out, &Arm::Right.joints_of(&q));
    Arm::Left.set_joints(&mut out, &left);
    assert_eq!(out, q);
}

#[test]
fn rest_configuration_is_the_hanging_pose() {
    let model = hoap2();
    assert_eq!(model.rest_configuration(), [0.0; JOINT_COUNT]);
    assert!(model.within_limits(&model.rest_configuration()));
}

#[test]
fn reflected_inertia_is_rotor_times_ratio_squared() {
    let servo = hoap2().joint(0).servo;
    let expected = servo.rotor_inertia * servo.gear_ratio * servo.gear_ratio;
    assert_eq!(servo.reflected_inertia(), expected);
    assert!((expected - 1.6e-3).abs() < 1e-12);
}
