//! The `[daemon]` section of `config/rhythm.toml`: addresses, input channels, the mapping onto the
//! robot, loop timing, control security, the store and the recorder.
//!
//! Every struct rejects unknown keys, every field has a default, and every address defaults to
//! loopback. [`DaemonConfig::validate`] checks the values and names the offending key by its dotted
//! path under `daemon.`; nothing is built from a configuration that did not pass it.

use std::net::SocketAddr;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// The most learned DOF the daemon maps onto the robot (the joints of both arms).
pub const MAX_DOF: usize = 8;

/// An invalid daemon setting: which key, and what was wrong with its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`daemon.{key}`: {message}")]
pub struct ConfigError {
    /// Dotted key relative to `[daemon]`.
    pub key: String,
    /// What was expected.
    pub message: String,
}

fn invalid(key: impl Into<String>, message: impl Into<String>) -> ConfigError {
    ConfigError {
        key: key.into(),
        message: message.into(),
    }
}

/// Everything the daemon is configured with.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaemonConfig {
    /// UDP addresses.
    pub net: NetConfig,
    /// Where the demonstration comes from and how it is read.
    pub input: InputConfig,
    /// How learned DOF become joint targets.
    pub mapping: MappingConfig,
    /// The 100 Hz loop's scheduling.
    #[serde(rename = "loop")]
    pub timing: LoopConfig,
    /// Who may command the daemon.
    pub control: ControlConfig,
    /// The robot link.
    pub robot: RobotConfig,
    /// Stored primitives and checkpoints.
    pub store: StoreConfig,
    /// The MCAP recorder (`--record`).
    pub record: RecordConfig,
    /// The live Foxglove WebSocket server (`--foxglove`).
    pub foxglove: FoxgloveConfig,
    /// Logging to stderr.
    pub log: LogConfig,
    /// The ROS 2 node (`rhythm daemon --ros2`).
    pub ros2: Ros2Config,
}

/// `[daemon.net]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetConfig {
    /// Where `InputSample` datagrams arrive.
    pub input: SocketAddr,
    /// Where `Control` datagrams arrive; replies go back to their sender.
    pub control: SocketAddr,
    /// Where `JointState` datagrams arrive; `JointTargets` are sent from this socket, so a joint
    /// server that answers the sender of its targets reaches it.
    pub joint_state: SocketAddr,
    /// The joint server `JointTargets` go to; `JointState` is accepted only from its IP address.
    pub robot: SocketAddr,
    /// At most this many datagrams are read from each socket per loop tick (the rest wait in the
    /// socket's buffer for the next tick, or are dropped by the kernel when it is full).
    pub max_datagrams_per_tick: usize,
}

impl Default for NetConfig {
    fn default() -> Self {
        let local = |port| SocketAddr::from(([127, 0, 0, 1], port));
        Self {
            input: local(7300),
            control: local(7301),
            joint_state: local(7302),
            robot: local(7310),
            max_datagrams_per_tick: 256,
        }
    }
}

/// One learned DOF: the device channel it comes from and the range that maps onto [−1, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofSource {
    /// Name of the DOF (in primitives and status).
    pub name: String,
    /// `InputSample.device` it comes from.
    pub device: u16,
    /// Channel index within that device's samples, 0..8.
    pub channel: u8,
    /// The channel value that maps to −1; with `max`, a fixed range. Both absent: the range is
    /// learned from the demonstration ([`crate::range`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// The channel value that maps to +1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// `[daemon.input]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InputConfig {
    /// The learned DOF, in order: the learner learns each channel normalised onto [−1, 1].
    pub dofs: Vec<DofSource>,
    /// A device whose newest sample is older than this (ms) gives no demonstration: learning
    /// pauses.
    pub stale_ms: f64,
    /// The learner runs this far (ms) behind the loop's clock, so that the samples on both sides
    /// of each learner tick have normally arrived and the tick's value is interpolated, not held.
    pub delay_ms: f64,
    /// Samples kept per device (fixed memory): enough for the longest host pause at the device's
    /// rate.
    pub buffer: usize,
    /// A learned range puts the demonstration's extent at ±`fill` of the normalised range, so
    /// that an amplitude or centre modulation of the replay has room on the robot's workspace.
    pub fill: f64,
    /// Time constant (s) with which a learned range follows the demonstration's extent.
    pub range_settle_s: f64,
    /// Networks input samples are accepted from (CIDR); others are refused and counted.
    pub allow: Vec<String>,
}

impl Default for InputConfig {
    fn default() -> Self {
        let dof = |name: &str, channel| DofSource {
            name: name.to_owned(),
            device: 1,
            channel,
            min: None,
            max: None,
        };
        Self {
            dofs: vec![dof("x", 0), dof("y", 1)],
            stale_ms: 200.0,
            delay_ms: 20.0,
            buffer: 256,
            fill: 0.5,
            range_settle_s: 2.0,
            allow: loopback(),
        }
    }
}

/// Joint space or task space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Space {
    /// Each DOF drives one joint: q = offset + scale · y.
    Joint,
    /// The DOF are a 2-D (or 3-D) hand position on the arm's workspace, solved by IK.
    Task,
}

/// Which arm a task-space mapping drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmName {
    /// Joints 0–3.
    Right,
    /// Joints 4–7.
    Left,
    /// Both hands (two-handed movements): DOF 0–1 the right hand, DOF 2–3 the left.
    Both,
}

impl ArmName {
    /// The robot crate's arm (for both: the right, whose hand DOF 0–1 give).
    pub fn arm(self) -> rhythm_robot::Arm {
        match self {
            ArmName::Right | ArmName::Both => rhythm_robot::Arm::Right,
            ArmName::Left => rhythm_robot::Arm::Left,
        }
    }
}

/// One DOF's joint in joint space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointMap {
    /// Joint index 0..8 (0–3 right arm, 4–7 left arm: shoulder pitch, roll, upper-arm yaw, elbow).
    pub joint: usize,
    /// rad per unit of the normalised DOF.
    pub scale: f64,
    /// rad at y = 0.
    pub offset: f64,
}

/// `[daemon.mapping]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MappingConfig {
    /// `"task"` or `"joint"`.
    pub space: Space,
    /// Task space: the arm whose hand follows the DOF (`"right"`, `"left"`), or `"both"`: four
    /// DOF, the right hand's u, v then the left hand's, each arm solved by its own IK.
    pub arm: ArmName,
    /// Task space with 3 DOF: extent (m) of the third DOF along x (forwards), centred on the
    /// workspace rectangle.
    pub depth: f64,
    /// Joint space: one entry per DOF, in order.
    pub joints: Vec<JointMap>,
    /// Give the learner the measured position of each DOF (the robot's joints mapped back, ỹ)
    /// for the slow-down feedback of eqs. (16)–(17) in replay, and the range the robot can
    /// follow for the repulsion of eqs. (18)–(19); the gains are `[learner.feedback]`. Off by
    /// default: `learner.feedback.delay` must first match the robot link's latency.
    pub feedback: bool,
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            space: Space::Task,
            arm: ArmName::Right,
            depth: 0.06,
            joints: vec![
                JointMap {
                    joint: 0,
                    scale: 0.6,
                    offset: 0.6,
                },
                JointMap {
                    joint: 3,
                    scale: 0.5,
                    offset: -0.8,
                },
            ],
            feedback: false,
        }
    }
}

/// `[daemon.loop]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopConfig {
    /// Deadlines fall this far after each multiple of the period on the monotonic clock (µs), so
    /// that they do not coincide with other processes' round-millisecond timers.
    pub offset_us: u64,
    /// Sleep until this long before each deadline, then spin (µs).
    pub spin_us: u64,
    /// SCHED_FIFO priority of the loop thread, 1–99; 0 does not ask for real-time scheduling.
    pub fifo_priority: i32,
    /// Lock the process's memory (mlockall) so that the loop never waits for a page fault.
    pub mlock: bool,
    /// Refuse to start when SCHED_FIFO is not granted (otherwise the loop runs as a normal
    /// thread with 1 ns timer slack and says so in its log and status).
    pub require_realtime: bool,
    /// Pin the loop thread to this CPU (absent: wherever the kernel places it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu: Option<usize>,
    /// After a late wake-up the learner runs at most this many missed ticks (catch-up); the
    /// rest of a longer pause is dropped and counted.
    pub catch_up_max: u32,
}

impl LoopConfig {
    /// What the loop thread asks of the kernel.
    pub fn realtime(&self) -> rhythm_rt::Request {
        rhythm_rt::Request {
            fifo_priority: self.fifo_priority,
            mlock: self.mlock,
            cpu: self.cpu,
            require: self.require_realtime,
        }
    }
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            offset_us: 650,
            spin_us: 150,
            fifo_priority: 80,
            mlock: true,
            require_realtime: false,
            cpu: None,
            catch_up_max: 50,
        }
    }
}

/// `[daemon.control]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// Networks control datagrams are accepted from (CIDR, e.g. "127.0.0.0/8").
    pub allow: Vec<String>,
    /// A file holding the shared secret in hex (16–256 bytes); empty: no authentication.
    pub key_file: PathBuf,
    /// How long `rhythm ctl` waits for a reply (ms).
    pub timeout_ms: u64,
    /// Serve a control address beyond loopback without a key (anyone who can reach it may
    /// switch modes and move the arm). Without this, such a configuration is refused at start.
    pub insecure: bool,
}

/// The loopback networks, the default of every allowlist.
fn loopback() -> Vec<String> {
    vec!["127.0.0.0/8".to_owned(), "::1/128".to_owned()]
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            allow: loopback(),
            key_file: PathBuf::new(),
            timeout_ms: 2000,
            insecure: false,
        }
    }
}

/// `[daemon.robot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Robot model (TOML as config/hoap2.toml); empty: the built-in HOAP-2.
    pub model: PathBuf,
    /// A joint state older than this (ms) means the link is lost.
    pub timeout_ms: f64,
    /// The joint server's hold timeout (ms): after a gap this long in the targets (the loop was
    /// paused) the arm has braked to a hold, so the targets restart from the first joint state
    /// measured after it rather than continue from where they were.
    pub hold_after_ms: f64,
    /// Send the shaped velocities with the targets (velocity feed-forward).
    pub send_velocities: bool,
    /// Fraction of each joint's velocity limit held in reserve: targets are shaped to
    /// `(1 − margin) · velocity_max`, so that a target arriving a little early, which a joint
    /// server measures from where its reference is on arrival, is still within the limit.
    pub velocity_margin: f64,
    /// Distance (rad) the targets keep from each joint's position limits, so that a servo's
    /// overshoot does not reach the hard stop.
    pub position_margin: f64,
    /// The joint server's control address, where `reset-fault` is forwarded to clear its
    /// latched faults; empty: `net.robot` (the simulator serves control on its target port).
    pub control: String,
    /// A file holding the joint server's control key in hex (its `network.control_key`);
    /// empty: the forwarded command is not signed.
    pub key_file: PathBuf,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            model: PathBuf::new(),
            timeout_ms: 100.0,
            hold_after_ms: 30.0,
            send_velocities: true,
            velocity_margin: 0.2,
            position_margin: 0.01,
            control: String::new(),
            key_file: PathBuf::new(),
        }
    }
}

/// `[daemon.store]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StoreConfig {
    /// Directory of stored primitives (`NAME.json`) and the checkpoint (`checkpoint.json`).
    pub dir: PathBuf,
    /// Seconds of learning between checkpoints.
    pub checkpoint_interval_s: f64,
}

impl Default for StoreConfig {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("rhythm-store"),
            checkpoint_interval_s: 1.0,
        }
    }
}

/// `[daemon.record]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordConfig {
    /// Ticks queued for the recorder; a full queue drops ticks (counted), never blocks the loop.
    pub queue: usize,
    /// How the MCAP chunks are compressed.
    pub compression: Compression,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            queue: 2048,
            compression: Compression::Zstd,
        }
    }
}

/// MCAP chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Compression {
    /// Zstandard: the smallest files.
    Zstd,
    /// LZ4: faster, larger.
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// `[daemon.foxglove]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FoxgloveConfig {
    /// `host:port` of the Foxglove WebSocket server; empty: no server. Clients can only watch
    /// (the server offers no publishing, parameters or services).
    pub address: String,
    /// Messages queued per client; a client that falls behind loses its oldest messages.
    pub backlog: usize,
}

impl Default for FoxgloveConfig {
    fn default() -> Self {
        Self {
            address: String::new(),
            backlog: 1024,
        }
    }
}

impl FoxgloveConfig {
    /// The server's address, if one is configured.
    pub fn addr(&self) -> Result<Option<SocketAddr>, ConfigError> {
        let a = self.address.trim();
        if a.is_empty() {
            return Ok(None);
        }
        a.parse()
            .map(Some)
            .map_err(|_| invalid("foxglove.address", "must be host:port, e.g. 127.0.0.1:8765"))
    }
}

/// `[daemon.ros2]`: the ROS 2 node of `rhythm daemon --ros2` (crate `rhythm-ros2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Config {
    /// Run the node (`--ros2` sets it).
    pub enabled: bool,
    /// The DDS domain; absent: `ROS_DOMAIN_ID` from the environment, else 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain_id: Option<u16>,
    /// The node's namespace, prefixed to every topic (`/` or empty: none).
    pub namespace: String,
    /// The node's name.
    pub node_name: String,
    /// Keep all DDS traffic, discovery included, on 127.0.0.1 with multicast off.
    pub loopback_only: bool,
    /// `reliable` or `best_effort`, for every topic.
    pub reliability: Reliability,
    /// History depth (keep last) of every topic.
    pub depth: usize,
    /// Tick records and demonstration samples queued between the loop and the node.
    pub queue: usize,
    /// Take mode switches from `rhythm/set_mode` (`std_msgs/msg/String`) and modulations from
    /// `rhythm/set_modulation` (`std_msgs/msg/Float64MultiArray`). A ROS 2 graph has no
    /// authentication without SROS2: anyone on it could then switch the arm's mode.
    pub control: bool,
}

/// A topic's DDS reliability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Lost samples are repeated (the ROS 2 default; matches every subscriber).
    Reliable,
    /// Lost samples stay lost (sensor-data QoS; a reliable subscriber does not match).
    BestEffort,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            enabled: false,
            domain_id: None,
            namespace: String::new(),
            node_name: "rhythm".to_owned(),
            loopback_only: true,
            reliability: Reliability::Reliable,
            depth: 10,
            queue: 256,
            control: false,
        }
    }
}

/// The highest DDS domain whose ports fit UDP (7400 + 250 · domain + 11 + 2 · participant).
pub const MAX_DOMAIN_ID: u16 = 232;

impl Ros2Config {
    /// The domain: `domain_id`, else `ROS_DOMAIN_ID` (`env`), else 0.
    pub fn domain(&self, env: Option<&str>) -> Result<u16, ConfigError> {
        let domain = match (self.domain_id, env.map(str::trim)) {
            (Some(d), _) => d,
            (None, None | Some("")) => 0,
            (None, Some(text)) => text.parse().map_err(|_| {
                invalid(
                    "ros2.domain_id",
                    format!(
                        "ROS_DOMAIN_ID is `{}`, not a domain number 0..={MAX_DOMAIN_ID}",
                        text.escape_debug()
                    ),
                )
            })?,
        };
        if domain > MAX_DOMAIN_ID {
            return Err(invalid(
                "ros2.domain_id",
                format!("{domain} is beyond {MAX_DOMAIN_ID}, the last domain whose ports fit UDP"),
            ));
        }
        Ok(domain)
    }

    /// Checks the values that do not depend on the environment.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let name_ok = |s: &str| {
            s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        };
        if !name_ok(&self.node_name) {
            return Err(invalid(
                "ros2.node_name",
                "must start with a letter and hold only letters, digits and `_`",
            ));
        }
        let ns = self.namespace.trim_start_matches('/');
        if !ns.is_empty() && !ns.split('/').all(name_ok) {
            return Err(invalid(
                "ros2.namespace",
                "must be `/` or empty, or names of letters, digits and `_` joined by `/`",
            ));
        }
        if self.depth == 0 || self.depth > 10_000 {
            return Err(invalid("ros2.depth", "must be 1..=10000"));
        }
        if self.queue == 0 || self.queue > 65_536 {
            return Err(invalid("ros2.queue", "must be 1..=65536"));
        }
        self.domain(None).map(drop)
    }
}

/// Log line format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// Human-readable lines.
    Plain,
    /// One JSON object per line.
    Json,
}

/// `[daemon.log]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogConfig {
    /// `"plain"` or `"json"`.
    pub format: LogFormat,
    /// A `tracing` filter, e.g. "info" or "rhythm_daemon=debug".
    pub level: String,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            format: LogFormat::Plain,
            level: "info".to_owned(),
        }
    }
}

/// An IP network of an allowlist (shared with the joint server's control).
pub use rhythm_wire::IpNet;

fn parse_all(networks: &[String]) -> Vec<IpNet> {
    networks
        .iter()
        .filter_map(|a| IpNet::parse(a).ok())
        .collect()
}

impl DaemonConfig {
    /// Checks every value; `dt` is the learner's tick, which is also the loop's period.
    pub fn validate(&self, dt: f64) -> Result<(), ConfigError> {
        self.ros2.validate()?;
        let n = self.input.dofs.len();
        if !(1..=MAX_DOF).contains(&n) {
            return Err(invalid(
                "input.dofs",
                format!("need 1..={MAX_DOF} DOF, got {n}"),
            ));
        }
        for (i, d) in self.input.dofs.iter().enumerate() {
            let at = |f: &str| format!("input.dofs[{i}].{f}");
            if d.name.trim().is_empty() || d.name.trim() != d.name {
                return Err(invalid(
                    at("name"),
                    "must be non-empty, without surrounding spaces",
                ));
            }
            if self.input.dofs[..i].iter().any(|o| o.name == d.name) {
                return Err(invalid(at("name"), format!("`{}` appears twice", d.name)));
            }
            if usize::from(d.channel) >= rhythm_wire::MAX_CHANNELS {
                return Err(invalid(
                    at("channel"),
                    format!("must be 0..{}", rhythm_wire::MAX_CHANNELS),
                ));
            }
            match (d.min, d.max) {
                (None, None) => {}
                (Some(min), Some(max)) if min.is_finite() && max.is_finite() && min != max => {}
                (Some(_), Some(_)) => {
                    return Err(invalid(at("max"), "min and max must be finite and differ"));
                }
                _ => {
                    return Err(invalid(
                        at("max"),
                        "give both min and max (a fixed range), or neither (the range is \
                         learned from the demonstration)",
                    ));
                }
            }
            if self.input.dofs[..i]
                .iter()
                .any(|o| o.device == d.device && o.channel == d.channel)
            {
                return Err(invalid(
                    at("channel"),
                    "two DOF read the same device channel",
                ));
            }
        }
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(key, format!("must be finite and > 0, got {v}")))
            }
        };
        positive("input.stale_ms", self.input.stale_ms)?;
        if !(self.input.delay_ms.is_finite()
            && self.input.delay_ms >= 0.0
            && self.input.delay_ms < self.input.stale_ms)
        {
            return Err(invalid(
                "input.delay_ms",
                format!(
                    "must be in [0, input.stale_ms), got {}",
                    self.input.delay_ms
                ),
            ));
        }
        if !(self.input.fill.is_finite() && self.input.fill > 0.0 && self.input.fill <= 1.0) {
            return Err(invalid(
                "input.fill",
                format!("must be in (0, 1], got {}", self.input.fill),
            ));
        }
        positive("input.range_settle_s", self.input.range_settle_s)?;
        if self.input.allow.is_empty() {
            return Err(invalid(
                "input.allow",
                "must name at least one network (loopback: \"127.0.0.0/8\")",
            ));
        }
        for (i, a) in self.input.allow.iter().enumerate() {
            IpNet::parse(a).map_err(|e| invalid(format!("input.allow[{i}]"), e))?;
        }
        if !(4..=65536).contains(&self.input.buffer) {
            return Err(invalid("input.buffer", "must be 4..=65536 samples"));
        }
        if !(1..=4096).contains(&self.net.max_datagrams_per_tick) {
            return Err(invalid("net.max_datagrams_per_tick", "must be 1..=4096"));
        }
        let m = &self.mapping;
        match m.space {
            Space::Task if m.arm == ArmName::Both => {
                if n != 4 {
                    return Err(invalid(
                        "mapping.space",
                        format!(
                            "task space for both arms needs 4 DOF (the right hand's u, v, then \
                             the left hand's), got {n}"
                        ),
                    ));
                }
            }
            Space::Task => {
                if !(2..=3).contains(&n) {
                    return Err(invalid(
                        "mapping.space",
                        format!("task space needs 2 or 3 DOF (a hand position), got {n}"),
                    ));
                }
                positive("mapping.depth", m.depth)?;
            }
            Space::Joint => {
                if m.joints.len() != n {
                    return Err(invalid(
                        "mapping.joints",
                        format!("needs one entry per DOF: {n}, got {}", m.joints.len()),
                    ));
                }
                for (i, j) in m.joints.iter().enumerate() {
                    if j.joint >= rhythm_robot::JOINT_COUNT {
                        return Err(invalid(
                            format!("mapping.joints[{i}].joint"),
                            "must be 0..8",
                        ));
                    }
                    if m.joints[..i].iter().any(|o| o.joint == j.joint) {
                        return Err(invalid(
                            format!("mapping.joints[{i}].joint"),
                            "two DOF drive the same joint",
                        ));
                    }
                    if !(j.scale.is_finite() && j.offset.is_finite()) {
                        return Err(invalid(
                            format!("mapping.joints[{i}].scale"),
                            "scale and offset must be finite",
                        ));
                    }
                }
            }
        }
        let t = &self.timing;
        let period_us = dt * 1e6;
        if t.offset_us as f64 >= period_us {
            return Err(invalid("loop.offset_us", "must be less than the period"));
        }
        if t.spin_us as f64 >= period_us {
            return Err(invalid("loop.spin_us", "must be less than the period"));
        }
        if !(0..=99).contains(&t.fifo_priority) {
            return Err(invalid("loop.fifo_priority", "must be 0..=99"));
        }
        if t.require_realtime && t.fifo_priority == 0 {
            return Err(invalid(
                "loop.require_realtime",
                "needs loop.fifo_priority in 1..=99 (0 does not ask for SCHED_FIFO)",
            ));
        }
        if !(1..=10_000).contains(&t.catch_up_max) {
            return Err(invalid("loop.catch_up_max", "must be 1..=10000"));
        }
        if self.control.allow.is_empty() {
            return Err(invalid(
                "control.allow",
                "must name at least one network (loopback: \"127.0.0.0/8\")",
            ));
        }
        for (i, a) in self.control.allow.iter().enumerate() {
            IpNet::parse(a).map_err(|e| invalid(format!("control.allow[{i}]"), e))?;
        }
        if self.control.timeout_ms == 0 {
            return Err(invalid("control.timeout_ms", "must be > 0"));
        }
        self.robot_control()?;
        positive("robot.timeout_ms", self.robot.timeout_ms)?;
        positive("robot.hold_after_ms", self.robot.hold_after_ms)?;
        let m = self.robot.velocity_margin;
        if !(m.is_finite() && (0.0..0.5).contains(&m)) {
            return Err(invalid(
                "robot.velocity_margin",
                format!("must be in [0, 0.5), got {m}"),
            ));
        }
        let m = self.robot.position_margin;
        if !(m.is_finite() && (0.0..=0.1).contains(&m)) {
            return Err(invalid(
                "robot.position_margin",
                format!("must be in [0, 0.1] rad, got {m}"),
            ));
        }
        positive(
            "store.checkpoint_interval_s",
            self.store.checkpoint_interval_s,
        )?;
        if self.store.dir.as_os_str().is_empty() {
            return Err(invalid("store.dir", "must not be empty"));
        }
        self.foxglove.addr()?;
        if !(1..=1 << 16).contains(&self.foxglove.backlog) {
            return Err(invalid("foxglove.backlog", "must be 1..=65536 messages"));
        }
        if !(16..=1 << 20).contains(&self.record.queue) {
            return Err(invalid("record.queue", "must be 16..=1048576 ticks"));
        }
        Ok(())
    }

    /// The control allowlist, parsed (valid after [`validate`](Self::validate)).
    pub fn allowlist(&self) -> Vec<IpNet> {
        parse_all(&self.control.allow)
    }

    /// The input allowlist, parsed (valid after [`validate`](Self::validate)).
    pub fn input_allowlist(&self) -> Vec<IpNet> {
        parse_all(&self.input.allow)
    }

    /// The joint server's control address: `robot.control`, or `net.robot` when it is empty.
    pub fn robot_control(&self) -> Result<SocketAddr, ConfigError> {
        let text = self.robot.control.trim();
        if text.is_empty() {
            return Ok(self.net.robot);
        }
        text.parse().map_err(|_| {
            invalid(
                "robot.control",
                format!("`{text}` is not an address (IP:PORT), or empty for net.robot"),
            )
        })
    }

    /// Refuses a control address beyond loopback without a key: anyone who can reach it could
    /// switch modes and move the arm. `control.insecure` opts out.
    pub fn check_exposure(&self, has_key: bool) -> Result<(), ConfigError> {
        let ip = self.net.control.ip();
        if ip.is_loopback() || has_key || self.control.insecure {
            return Ok(());
        }
        let reach = if ip.is_unspecified() {
            "every interface".to_owned()
        } else {
            ip.to_string()
        };
        Err(invalid(
            "net.control",
            format!(
                "{} listens on {reach} without a key: anyone who can reach it could switch modes \
                 and move the arm. Give a key (`daemon.control.key_file`, e.g. from `openssl rand \
                 -hex 32`), listen on loopback, or accept the risk with \
                 `daemon.control.insecure = true`",
                self.net.control
            ),
        ))
    }

    /// The DOF names, in order.
    pub fn dof_names(&self) -> Vec<String> {
        self.input.dofs.iter().map(|d| d.name.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_on_loopback() {
        let c = DaemonConfig::default();
        c.validate(0.01).unwrap();
        for a in [c.net.input, c.net.control, c.net.joint_state, c.net.robot] {
            assert!(a.ip().is_loopback(), "{a}");
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut c = DaemonConfig::default();
        c.input.dofs.truncate(1);
        assert_eq!(c.validate(0.01).unwrap_err().key, "mapping.space");
        let mut c = DaemonConfig::default();
        c.input.dofs[1].channel = 0;
        assert_eq!(c.validate(0.01).unwrap_err().key, "input.dofs[1].channel");
        let mut c = DaemonConfig::default();
        c.control.allow = vec!["300.1.1.1".into()];
        assert_eq!(c.validate(0.01).unwrap_err().key, "control.allow[0]");
        let mut c = DaemonConfig::default();
        c.mapping.space = Space::Joint;
        c.mapping.joints[1].joint = 0;
        assert_eq!(c.validate(0.01).unwrap_err().key, "mapping.joints[1].joint");
        let mut c = DaemonConfig::default();
        c.timing.offset_us = 20_000;
        assert_eq!(c.validate(0.01).unwrap_err().key, "loop.offset_us");
        let mut c = DaemonConfig::default();
        c.input.delay_ms = 300.0;
        assert_eq!(c.validate(0.01).unwrap_err().key, "input.delay_ms");
    }

    #[test]
    fn a_range_is_both_bounds_or_none_and_exposure_needs_a_key() {
        let mut c = DaemonConfig::default();
        c.input.dofs[0].min = Some(0.0);
        assert_eq!(c.validate(0.01).unwrap_err().key, "input.dofs[0].max");
        c.input.dofs[0].max = Some(0.0);
        assert_eq!(c.validate(0.01).unwrap_err().key, "input.dofs[0].max");
        c.input.dofs[0].max = Some(640.0);
        c.validate(0.01).unwrap();
        let mut c = DaemonConfig::default();
        c.input.allow = vec![];
        assert_eq!(c.validate(0.01).unwrap_err().key, "input.allow");
        let mut c = DaemonConfig::default();
        c.robot.control = "sim:7310".into();
        assert_eq!(c.validate(0.01).unwrap_err().key, "robot.control");
        let mut c = DaemonConfig::default();
        assert_eq!(c.robot_control().unwrap(), c.net.robot);
        c.check_exposure(false).unwrap();
        c.net.control = "0.0.0.0:7301".parse().unwrap();
        let e = c.check_exposure(false).unwrap_err();
        assert_eq!(e.key, "net.control");
        assert!(
            e.message.contains("daemon.control.key_file")
                && e.message.contains("daemon.control.insecure = true"),
            "{e}"
        );
        c.check_exposure(true).unwrap();
        c.control.insecure = true;
        c.check_exposure(false).unwrap();
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let e = serde_json::from_str::<DaemonConfig>(r#"{"loop": {"spin": 1}}"#).unwrap_err();
        assert!(e.to_string().contains("spin"), "{e}");
    }

    #[test]
    fn ros2_domain_comes_from_the_key_then_the_environment_then_zero() {
        let mut c = Ros2Config::default();
        assert_eq!(c.domain(None).unwrap(), 0);
        assert_eq!(c.domain(Some(" 7 ")).unwrap(), 7);
        assert_eq!(c.domain(Some("")).unwrap(), 0);
        assert_eq!(c.domain(Some("seven")).unwrap_err().key, "ros2.domain_id");
        assert_eq!(c.domain(Some("233")).unwrap_err().key, "ros2.domain_id");
        c.domain_id = Some(3);
        assert_eq!(c.domain(Some("7")).unwrap(), 3);
        c.domain_id = Some(MAX_DOMAIN_ID + 1);
        assert_eq!(c.validate().unwrap_err().key, "ros2.domain_id");
    }

    #[test]
    fn ros2_names_and_sizes_are_checked() {
        let check = |f: &dyn Fn(&mut Ros2Config)| {
            let mut c = Ros2Config::default();
            f(&mut c);
            c.validate().map_err(|e| e.key)
        };
        assert_eq!(check(&|_| {}), Ok(()));
        assert_eq!(check(&|c| c.namespace = "/lab/arm_1".into()), Ok(()));
        assert_eq!(check(&|c| c.namespace = "/".into()), Ok(()));
        assert_eq!(
            check(&|c| c.namespace = "/lab//arm".into()),
            Err("ros2.namespace".into())
        );
        assert_eq!(
            check(&|c| c.namespace = "/1lab".into()),
            Err("ros2.namespace".into())
        );
        assert_eq!(
            check(&|c| c.node_name = "rhythm-1".into()),
            Err("ros2.node_name".into())
        );
        assert_eq!(check(&|c| c.depth = 0), Err("ros2.depth".into()));
        assert_eq!(check(&|c| c.queue = 0), Err("ros2.queue".into()));
        let text = r#"{"enabled": true, "domain_id": 5, "reliability": "best_effort"}"#;
        let c: Ros2Config = serde_json::from_str(text).unwrap();
        assert_eq!(
            (c.domain_id, c.reliability),
            (Some(5), Reliability::BestEffort)
        );
    }
}
