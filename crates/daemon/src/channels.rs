//! The channels a recording and the live view carry: topics, schema names, JSON Schemas (with
//! the DOF and joint names and every unit), and the messages of one tick.
//!
//! | topic | schema | one message |
//! |---|---|---|
//! | `/rhythm/input` | `rhythm.Input` | per tick: `dof` (names), `demo` (normalised), `presence`, `age_ms` |
//! | `/rhythm/learner` | `rhythm.Learner` | per tick: `mode`, `dof`, `omega` (rad/s), `phase` (rad), `locked` (per clock), `y`, `ydot`, `measured` (ỹ) (per DOF, normalised) |
//! | `/rhythm/joint_states` | `sensor_msgs/msg/JointState` | per tick: the newest measured joints (rad, rad/s, N·m); arrays empty before the first |
//! | `/rhythm/joint_commands` | `sensor_msgs/msg/JointState` | per tick: the targets sent (rad, rad/s; no effort); arrays empty when none was sent |
//! | `/rhythm/loop` | `rhythm.Loop` | per tick: `period_us`, `lateness_us`, `exec_us`, `missed`, `learner_steps`, `link` |
//! | `/tf` | `foxglove.FrameTransforms` | per tick with a joint state: every URDF joint of the measured arm |
//! | `/rhythm/target_hands` | `foxglove.SceneUpdate` | per tick: a sphere at each hand position the targets sent command (FK of the targets) |
//! | `/robot_description` | `std_msgs/msg/String` | once at the start: the URDF of [`rhythm_robot::urdf`] |
//!
//! Every message is JSON on a `jsonschema` channel; the tick is the message's sequence number,
//! its time the tick's grid time on the wall clock. The JSON Schema of each channel says the
//! unit of every number; joint names are those of `rhythm_robot::JOINT_NAMES`, frame names those
//! of the URDF.

use rhythm_robot::urdf::{self, ROOT_FRAME};
use rhythm_robot::{JOINT_NAMES, RobotModel};
use serde_json::{Value, json};

use crate::controller::TickRecord;

/// A channel: its topic, its schema's name and its JSON Schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Topic.
    pub topic: &'static str,
    /// Schema name (Foxglove recognises the `foxglove.*` and ROS names).
    pub schema_name: &'static str,
    /// JSON Schema text.
    pub schema: String,
}

/// The channel indices, in the order of [`Channels::list`].
pub mod index {
    /// `/rhythm/input`.
    pub const INPUT: usize = 0;
    /// `/rhythm/learner`.
    pub const LEARNER: usize = 1;
    /// `/rhythm/joint_states`.
    pub const JOINT_STATES: usize = 2;
    /// `/rhythm/joint_commands`.
    pub const JOINT_COMMANDS: usize = 3;
    /// `/rhythm/loop`.
    pub const LOOP: usize = 4;
    /// `/tf`.
    pub const TF: usize = 5;
    /// `/rhythm/target_hands`.
    pub const TARGET_HANDS: usize = 6;
    /// `/robot_description`.
    pub const ROBOT_DESCRIPTION: usize = 7;
    /// How many there are.
    pub const COUNT: usize = 8;
}

/// Radius of the target-hand spheres (m).
const MARKER_SIZE: f64 = 0.03;

fn numbers(description: &str) -> Value {
    json!({"type": "array", "items": {"type": ["number", "null"]}, "description": description})
}

fn names(description: &str) -> Value {
    json!({"type": "array", "items": {"type": "string"}, "description": description})
}

fn object(description: &str, props: Value) -> Value {
    let required: Vec<&String> = props
        .as_object()
        .map(|o| o.keys().collect())
        .unwrap_or_default();
    json!({"type": "object", "description": description, "properties": props, "required": required})
}

fn time_schema(sec: &str, nsec: &str) -> Value {
    object(
        "Time since the UNIX epoch",
        json!({sec: {"type": "integer", "minimum": 0, "description": "s"},
               nsec: {"type": "integer", "minimum": 0, "maximum": 999_999_999, "description": "ns"}}),
    )
}

fn vector3(unit: &str) -> Value {
    object(
        unit,
        json!({"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}),
    )
}

fn quaternion() -> Value {
    object(
        "Unit quaternion",
        json!({"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}),
    )
}

fn joint_state_schema(what: &str, effort: &str) -> Value {
    object(
        what,
        json!({
            "header": object("Stamp and frame", json!({
                "stamp": time_schema("sec", "nanosec"),
                "frame_id": {"type": "string"},
            })),
            "name": names("Joint names (rhythm_robot::JOINT_NAMES), the order of the arrays"),
            "position": numbers("Joint angles (rad)"),
            "velocity": numbers("Joint velocities (rad/s)"),
            "effort": numbers(effort),
        }),
    )
}

fn channel_list(dofs: &str) -> Vec<Channel> {
    let per_dof = |what: &str| numbers(&format!("{what}, per DOF ({dofs})"));
    let per_clock = |what: &str| numbers(&format!("{what}, per clock"));
    let specs: [(&'static str, &'static str, Value); index::COUNT] = [
        (
            "/rhythm/input",
            "rhythm.Input",
            object(
                "The demonstration at the last learner tick",
                json!({
                    "dof": names("DOF names (daemon.input.dofs)"),
                    "demo": per_dof("Demonstration normalised by the DOF's range (1 = the range's half-width; null: none)"),
                    "presence": {"type": "string", "description": "no_data, interpolated, held or stale"},
                    "age_ms": {"type": ["number", "null"], "description": "Age of the stalest device's newest sample (ms)"},
                }),
            ),
        ),
        (
            "/rhythm/learner",
            "rhythm.Learner",
            object(
                "The learner after the tick",
                json!({
                    "mode": {"type": "string", "description": "learn, replay or hold"},
                    "dof": names("DOF names (daemon.input.dofs)"),
                    "omega": per_clock("Ω, the clock's frequency (rad/s)"),
                    "phase": per_clock("Φ, the clock's phase (rad, in [0, 2π))"),
                    "locked": {"type": "array", "items": {"type": "boolean"}, "description": "Whether the clock is locked, per clock"},
                    "y": per_dof("y, the learned output (normalised units)"),
                    "ydot": per_dof("ẏ (normalised units per s)"),
                    "measured": per_dof("ỹ, the measured joints in the DOF's normalised units (null: no joint state)"),
                }),
            ),
        ),
        (
            "/rhythm/joint_states",
            "sensor_msgs/msg/JointState",
            joint_state_schema(
                "The measured joints (the joint server's newest state)",
                "Motor torques (N·m)",
            ),
        ),
        (
            "/rhythm/joint_commands",
            "sensor_msgs/msg/JointState",
            joint_state_schema(
                "The joint targets sent this tick (empty arrays: none sent)",
                "Not commanded: empty",
            ),
        ),
        (
            "/rhythm/loop",
            "rhythm.Loop",
            object(
                "The 100 Hz loop's timing",
                json!({
                    "period_us": {"type": "number", "description": "Time since the previous wake-up (µs)"},
                    "lateness_us": {"type": "number", "description": "Wake-up lateness (µs)"},
                    "exec_us": {"type": "number", "description": "Execution time of the tick (µs)"},
                    "missed": {"type": "integer", "description": "Deadlines skipped before the tick"},
                    "learner_steps": {"type": "integer", "description": "Learner ticks run"},
                    "link": {"type": "string", "description": "Robot link: waiting, up, lost or faulted"},
                }),
            ),
        ),
        (
            "/tf",
            "foxglove.FrameTransforms",
            object(
                "The measured arm: each URDF joint's transform",
                json!({
                    "transforms": {"type": "array", "items": object("Child frame in its parent frame", json!({
                        "timestamp": time_schema("sec", "nsec"),
                        "parent_frame_id": {"type": "string"},
                        "child_frame_id": {"type": "string"},
                        "translation": vector3("Origin of the child frame (m)"),
                        "rotation": quaternion(),
                    }))},
                }),
            ),
        ),
        (
            "/rhythm/target_hands",
            "foxglove.SceneUpdate",
            object(
                "Where the targets sent put the hands (FK of the targets)",
                json!({
                    "deletions": {"type": "array", "items": {"type": "object"}},
                    "entities": {"type": "array", "items": object("One entity per message", json!({
                        "timestamp": time_schema("sec", "nsec"),
                        "frame_id": {"type": "string", "description": "torso"},
                        "id": {"type": "string"},
                        "lifetime": time_schema("sec", "nsec"),
                        "frame_locked": {"type": "boolean"},
                        "metadata": {"type": "array"},
                        "arrows": {"type": "array"}, "cubes": {"type": "array"},
                        "spheres": {"type": "array", "items": object("A target hand position", json!({
                            "pose": object("Centre (m) in frame_id", json!({"position": vector3("m"), "orientation": quaternion()})),
                            "size": vector3("Diameters (m)"),
                            "color": object("RGBA in [0, 1]", json!({"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}})),
                        }))},
                        "cylinders": {"type": "array"}, "lines": {"type": "array"}, "triangles": {"type": "array"},
                        "texts": {"type": "array"}, "models": {"type": "array"},
                    }))},
                }),
            ),
        ),
        (
            "/robot_description",
            "std_msgs/msg/String",
            object(
                "The URDF of the HOAP-2 arms, generated from config/hoap2.toml",
                json!({
                    "data": {"type": "string", "description": "URDF (XML)"},
                }),
            ),
        ),
    ];
    specs
        .into_iter()
        .map(|(topic, schema_name, schema)| Channel {
            topic,
            schema_name,
            schema: schema.to_string(),
        })
        .collect()
}

fn finite(v: &[f64]) -> Vec<Value> {
    v.iter()
        .map(|&x| if x.is_finite() { json!(x) } else { Value::Null })
        .collect()
}

fn stamp(ns: u64, nsec: &str) -> Value {
    json!({"sec": ns / 1_000_000_000, nsec: ns % 1_000_000_000})
}

/// The channels and what turns a tick into their messages: the DOF names, the robot model and
/// its URDF.
#[derive(Debug, Clone)]
pub struct Channels {
    list: Vec<Channel>,
    dofs: Vec<String>,
    model: RobotModel,
    urdf: String,
}

impl Channels {
    /// The channels of a daemon with DOF `dofs` driving `model`.
    pub fn new(dofs: Vec<String>, model: RobotModel) -> Self {
        Self {
            list: channel_list(&dofs.join(", ")),
            urdf: urdf::urdf(&model),
            dofs,
            model,
        }
    }

    /// Every channel, in the order of [`index`].
    pub fn list(&self) -> &[Channel] {
        &self.list
    }

    /// The URDF the recording carries.
    pub fn urdf(&self) -> &str {
        &self.urdf
    }

    /// The DOF names.
    pub fn dofs(&self) -> &[String] {
        &self.dofs
    }

    /// The `/robot_description` message.
    pub fn robot_description(&self) -> Vec<u8> {
        json!({"data": self.urdf}).to_string().into_bytes()
    }

    /// The messages of one tick stamped `time` (ns since the UNIX epoch), by channel index:
    /// every channel but `/robot_description`, and `/tf` only with a joint state.
    pub fn tick(&self, r: &TickRecord, time: u64) -> Vec<(usize, Vec<u8>)> {
        let (n, c) = (usize::from(r.n_dof), usize::from(r.n_clocks));
        let dofs = &self.dofs[..n.min(self.dofs.len())];
        let age = if r.input_age_ns == u64::MAX {
            Value::Null
        } else {
            json!(r.input_age_ns as f64 / 1e6)
        };
        let header = json!({"stamp": stamp(time, "nanosec"), "frame_id": ""});
        let measured = match r.joint_state {
            Some((q, qd, tau)) => json!({
                "header": header, "name": JOINT_NAMES, "position": finite(&q),
                "velocity": finite(&qd), "effort": finite(&tau),
            }),
            None => {
                json!({"header": header, "name": JOINT_NAMES, "position": [], "velocity": [], "effort": []})
            }
        };
        let commanded = match r.targets {
            Some(t) => json!({
                "header": header, "name": JOINT_NAMES, "position": finite(&t),
                "velocity": finite(&r.target_velocities), "effort": [],
            }),
            None => {
                json!({"header": header, "name": JOINT_NAMES, "position": [], "velocity": [], "effort": []})
            }
        };
        let mut out = vec![
            (
                index::INPUT,
                json!({"dof": dofs, "demo": finite(&r.demo[..n]), "presence": r.presence.as_str(), "age_ms": age}),
            ),
            (
                index::LEARNER,
                json!({
                    "mode": r.mode.as_str(), "dof": dofs,
                    "omega": finite(&r.omega[..c]), "phase": finite(&r.phase[..c]),
                    "locked": (0..c).map(|i| r.locked >> i & 1 == 1).collect::<Vec<_>>(),
                    "y": finite(&r.y[..n]), "ydot": finite(&r.ydot[..n]), "measured": finite(&r.measured[..n]),
                }),
            ),
            (index::JOINT_STATES, measured),
            (index::JOINT_COMMANDS, commanded),
            (
                index::LOOP,
                json!({
                    "period_us": r.period_ns as f64 / 1e3, "lateness_us": r.lateness_ns as f64 / 1e3,
                    "exec_us": r.exec_ns as f64 / 1e3, "missed": r.missed,
                    "learner_steps": r.learner_steps, "link": r.link.as_str(),
                }),
            ),
        ];
        if let Some((q, _, _)) = r
            .joint_state
            .filter(|(q, _, _)| q.iter().all(|x| x.is_finite()))
        {
            let transforms: Vec<Value> = urdf::transforms(&self.model, &q)
                .iter()
                .map(|t| {
                    let (v, r) = (t.translation, t.rotation.quaternion());
                    json!({
                        "timestamp": stamp(time, "nsec"),
                        "parent_frame_id": t.parent, "child_frame_id": t.child,
                        "translation": {"x": v.x, "y": v.y, "z": v.z},
                        "rotation": {"x": r.i, "y": r.j, "z": r.k, "w": r.w},
                    })
                })
                .collect();
            out.push((index::TF, json!({ "transforms": transforms })));
        }
        let spheres: Vec<Value> = match r.targets.filter(|t| t.iter().all(|x| x.is_finite())) {
            Some(t) => urdf::hands(&self.model, &t)
                .iter()
                .map(|p| {
                    json!({
                        "pose": {"position": {"x": p.x, "y": p.y, "z": p.z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                        "size": {"x": MARKER_SIZE, "y": MARKER_SIZE, "z": MARKER_SIZE},
                        "color": {"r": 1.0, "g": 0.45, "b": 0.1, "a": 0.8},
                    })
                })
                .collect(),
            None => Vec::new(),
        };
        let empty: [Value; 0] = [];
        out.push((
            index::TARGET_HANDS,
            json!({"deletions": empty, "entities": [{
                "timestamp": stamp(time, "nsec"), "frame_id": ROOT_FRAME, "id": "target_hands",
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": empty,
                "arrows": empty, "cubes": empty, "spheres": spheres, "cylinders": empty,
                "lines": empty, "triangles": empty, "texts": empty, "models": empty,
            }]}),
        ));
        out.into_iter()
            .map(|(i, v)| (i, v.to_string().into_bytes()))
            .collect()
    }
}
