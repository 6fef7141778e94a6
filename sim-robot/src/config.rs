//! The simulator's settings: `config/sim.toml` (a `[sim]` table), then `--set KEY=VALUE`
//! overrides, over built-in defaults equal to the shipped file.
//!
//! The robot itself (limits, masses, servo gains) is `config/hoap2.toml`, read by
//! `rhythm_robot`; this file holds only what the simulated joint server does: addresses, loop
//! timing, interpolation, watchdog, hard stops, fault injection and scheduled pushes. Every key
//! is optional (absent keys keep their defaults) and unknown keys are rejected, so a misspelt key
//! is an error rather than a silently ignored setting. `config/sim.toml` documents every key.

use std::net::SocketAddr;
use std::time::Duration;

use rhythm_robot::JOINT_COUNT;
use rhythm_wire::{ControlKey, IpNet, Push};
use serde::{Deserialize, Serialize};

use crate::faults::{FaultProfile, PauseSchedule, PushSpec};
use crate::interp::Interpolation;
use crate::servo::GuidedGains;
use crate::simulator::SimParams;
use crate::teacher::{Teacher, TeacherConfig};

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file is not valid TOML, or has an unknown key or a value of the wrong type; the
    /// message names the key and the line.
    #[error("{origin}: {error}")]
    Parse {
        /// Where the text came from (a file name).
        origin: String,
        /// What is wrong.
        error: toml::de::Error,
    },
    /// A `--set` override is malformed, names an unknown key or gives a value of the wrong type.
    #[error("--set {set}: {reason}")]
    Set {
        /// The override as given.
        set: String,
        /// What is wrong.
        reason: String,
    },
    /// A value parsed but is out of range.
    #[error("sim config: `{key}` {reason}")]
    Invalid {
        /// Dotted path of the key, below `sim`.
        key: &'static str,
        /// What was expected.
        reason: String,
    },
}

/// `config/sim.toml` as written: everything is in the `[sim]` table, so the same tables can
/// later live in a combined file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfigFile {
    /// The simulator's settings.
    #[serde(default)]
    pub sim: SimConfig,
}

/// Everything the simulated joint server is configured with.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Addresses and rates.
    pub network: NetworkConfig,
    /// The 1 kHz loop.
    pub timing: TimingConfig,
    /// How targets are taken and interpolated.
    pub targets: TargetConfig,
    /// What happens when targets stop.
    pub watchdog: WatchdogConfig,
    /// The joints' mechanical stops.
    pub hard_stops: HardStopConfig,
    /// Faults injected into received targets, and loop pauses.
    pub faults: TargetFaultConfig,
    /// Faults injected into sent states.
    pub state_faults: StateFaultConfig,
    /// Guided mode (kinesthetic teaching): how much the joints resist a guiding hand.
    pub guided: GuidedConfig,
    /// The simulated hand that guides the arm in guided mode.
    pub teacher: TeacherConfig,
    /// Scheduled external pushes.
    pub push: Vec<PushSpec>,
}

/// `[sim.guided]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidedConfig {
    /// The stiffness each joint keeps towards the targets in guided mode (N·m/rad, >= 0).
    pub stiffness: f64,
    /// Its damping (N·m·s/rad, >= 0).
    pub damping: f64,
}

impl Default for GuidedConfig {
    fn default() -> Self {
        Self {
            stiffness: 0.3,
            damping: 0.05,
        }
    }
}

/// `[sim.network]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkConfig {
    /// The UDP address the simulator binds; targets and commands come here.
    pub listen: SocketAddr,
    /// The only sender whose targets are accepted. Port 0: any port of that IP address.
    pub peer: SocketAddr,
    /// Where states go: empty for automatic (the peer if its port is set, else the sender of
    /// the latest target), or an address.
    pub state_to: String,
    /// States sent per second of simulated time, 1–1000.
    pub state_rate_hz: u32,
    /// The networks commands are accepted from (`a.b.c.d/n`, `x::y/n` or an address); by
    /// default loopback only.
    pub control_allow: Vec<String>,
    /// Hex key (16–256 bytes) that commands must be signed with; empty: no authentication
    /// (unless `control_key_file` is set).
    pub control_key: String,
    /// A file holding the hex key (surrounding whitespace ignored); empty: none. At most one of
    /// `control_key` and `control_key_file` may be set.
    pub control_key_file: String,
    /// Accept unauthenticated commands from beyond loopback: without it, a `control_allow`
    /// beyond loopback needs a key.
    pub insecure: bool,
    /// At most this many datagrams are read per loop wake-up, 1–1024.
    pub max_datagrams_per_tick: u32,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            listen: SocketAddr::from(([127, 0, 0, 1], 7310)),
            peer: SocketAddr::from(([127, 0, 0, 1], 0)),
            // The daemon's `daemon.net.joint_state`: it sends no target before it has a state.
            state_to: "127.0.0.1:7302".to_owned(),
            state_rate_hz: 100,
            control_allow: vec!["127.0.0.0/8".to_owned(), "::1/128".to_owned()],
            control_key: String::new(),
            control_key_file: String::new(),
            insecure: false,
            max_datagrams_per_tick: 64,
        }
    }
}

/// `[sim.timing]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingConfig {
    /// Ticks fall this far after each whole millisecond of the monotonic clock (µs, 0–999).
    pub phase_offset_us: u32,
    /// Sleep until this long before a tick, then spin (µs, 0–999).
    pub spin_us: u32,
    /// After a late wake-up integrate at most this much missed time (ms, 1–10000); more is
    /// lost and latches CLOCK_SLIP.
    pub catch_up_cap_ms: u32,
    /// Try SCHED_FIFO and mlockall; without permission fall back to normal scheduling with
    /// 1 ns timer slack.
    pub realtime: bool,
    /// SCHED_FIFO priority, 1–99.
    pub fifo_priority: i32,
    /// Refuse to start when SCHED_FIFO is not granted (needs `realtime`).
    pub require_realtime: bool,
    /// Pin the loop thread to this CPU (absent: wherever the kernel places it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu: Option<usize>,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            phase_offset_us: 250,
            spin_us: 50,
            catch_up_cap_ms: 200,
            realtime: true,
            fifo_priority: 80,
            require_realtime: false,
            cpu: None,
        }
    }
}

/// `[sim.targets]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetConfig {
    /// The period at which targets are expected (ms, 1–1000).
    pub period_ms: u32,
    /// `"hermite"` or `"linear"`.
    pub interpolation: Interpolation,
    /// A target delayed more than this beyond the least-delayed one is late (ms).
    pub late_after_ms: u32,
    /// Where the joints start (rad, 8 values); empty: the rest configuration.
    pub initial_positions: Vec<f64>,
}

impl Default for TargetConfig {
    fn default() -> Self {
        Self {
            period_ms: 10,
            interpolation: Interpolation::Hermite,
            late_after_ms: 10,
            initial_positions: Vec::new(),
        }
    }
}

/// `[sim.watchdog]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WatchdogConfig {
    /// No target for this long: decelerate to a hold (ms).
    pub hold_after_ms: u32,
    /// No target for this long: latch the WATCHDOG fault (ms).
    pub fault_after_ms: u32,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        Self {
            hold_after_ms: 30,
            fault_after_ms: 500,
        }
    }
}

/// `[sim.hard_stops]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HardStopConfig {
    /// The stops lie this far beyond the position limits (rad, ≥ 0).
    pub margin_rad: f64,
    /// An impact at this speed or faster latches HARD_STOP (rad/s, ≥ 0).
    pub fault_speed: f64,
}

impl Default for HardStopConfig {
    fn default() -> Self {
        Self {
            margin_rad: 0.0,
            fault_speed: 0.5,
        }
    }
}

/// `[sim.faults]`: applied to received targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetFaultConfig {
    /// Seed of the fault stream.
    pub seed: u64,
    /// Probability that a target is lost.
    pub drop: f64,
    /// Probability that a target is delivered twice.
    pub duplicate: f64,
    /// Probability that a target is delivered after the next one.
    pub reorder: f64,
    /// Delay added to every target (ms).
    pub delay_ms: u32,
    /// Extra delay, uniform in [0, jitter_ms], added to every target (ms).
    pub jitter_ms: u32,
    /// The loop stops for this long (ms) ...
    pub pause_ms: u32,
    /// ... every this many ms of simulated time; 0 for never.
    pub pause_every_ms: u32,
}

impl Default for TargetFaultConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            drop: 0.0,
            duplicate: 0.0,
            reorder: 0.0,
            delay_ms: 0,
            jitter_ms: 0,
            pause_ms: 0,
            pause_every_ms: 0,
        }
    }
}

/// `[sim.state_faults]`: applied to sent states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StateFaultConfig {
    /// Seed of the fault stream.
    pub seed: u64,
    /// Probability that a state is lost.
    pub drop: f64,
    /// Probability that a state is sent twice.
    pub duplicate: f64,
    /// Probability that a state is sent after the next one.
    pub reorder: f64,
    /// Delay added to every state (ms).
    pub delay_ms: u32,
    /// Extra delay, uniform in [0, jitter_ms], added to every state (ms).
    pub jitter_ms: u32,
}

impl Default for StateFaultConfig {
    fn default() -> Self {
        Self {
            seed: 2,
            drop: 0.0,
            duplicate: 0.0,
            reorder: 0.0,
            delay_ms: 0,
            jitter_ms: 0,
        }
    }
}

fn ms(v: u32) -> Duration {
    Duration::from_millis(u64::from(v))
}

fn profile(
    seed: u64,
    drop: f64,
    duplicate: f64,
    reorder: f64,
    delay_ms: u32,
    jitter_ms: u32,
) -> FaultProfile {
    FaultProfile {
        seed,
        drop,
        duplicate,
        reorder,
        delay: ms(delay_ms),
        jitter: ms(jitter_ms),
    }
}

/// Checks that a direction's drop, duplicate and reorder ratios are probabilities in [0, 1];
/// `keys` name them in that order.
fn probabilities(keys: [&'static str; 3], faults: &FaultProfile) -> Result<(), ConfigError> {
    let ratios = [faults.drop, faults.duplicate, faults.reorder];
    match keys
        .into_iter()
        .zip(ratios)
        .find(|(_, x)| !(0.0..=1.0).contains(x))
    {
        Some((key, _)) => Err(ConfigError::Invalid {
            key,
            reason: "must be a probability in [0, 1]".to_owned(),
        }),
        None => Ok(()),
    }
}

/// Parses the value of a `--set`: a TOML value if it is one (`3`, `0.5`, `true`, `"x"`,
/// `[1, 2]`), else the text as a string (so `--set network.listen=127.0.0.1:7500` works).
fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_owned()))
}

fn apply_set(root: &mut toml::Table, set: &str) -> Result<(), ConfigError> {
    let fail = |reason: &str| ConfigError::Set {
        set: set.to_owned(),
        reason: reason.to_owned(),
    };
    let (key, value) = set
        .split_once('=')
        .ok_or_else(|| fail("expected KEY=VALUE"))?;
    let key = key.trim();
    let key = key.strip_prefix("sim.").unwrap_or(key);
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(fail("the key has an empty part"));
    }
    let sim = root
        .entry("sim")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let mut table = sim
        .as_table_mut()
        .ok_or_else(|| fail("`sim` in the file is not a table"))?;
    for part in &parts[..parts.len() - 1] {
        table = table
            .entry(*part)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| fail(&format!("`{part}` is not a table")))?;
    }
    table.insert(parts[parts.len() - 1].to_owned(), parse_value(value.trim()));
    Ok(())
}

/// Turns `a=1,b=x` into `--set` overrides `prefix.a=1`, `prefix.b=x` (for `--faults`).
pub fn sets_from_pairs(prefix: &str, pairs: &str) -> Vec<String> {
    pairs
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| format!("{prefix}.{p}"))
        .collect()
}

/// Parses a push given as `joint=J,torque=T,duration_ms=D,at_ms=A[,every_ms=E]` (for `--push`).
pub fn push_from_pairs(pairs: &str) -> Result<PushSpec, ConfigError> {
    let fail = |reason: String| ConfigError::Set {
        set: format!("push {pairs}"),
        reason,
    };
    let mut table = toml::Table::new();
    for pair in pairs.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (key, value) = pair
            .split_once('=')
            .ok_or_else(|| fail(format!("`{pair}` is not KEY=VALUE")))?;
        table.insert(key.trim().to_owned(), parse_value(value.trim()));
    }
    let push: PushSpec = table.try_into().map_err(|e| fail(e.message().to_owned()))?;
    let mut check = SimConfig::default();
    check.push.push(push);
    check.validate()?;
    Ok(push)
}

impl SimConfig {
    /// Parses and validates the text of `config/sim.toml`; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        Self::from_toml_with_sets(Some((text, origin)), &[])
    }

    /// The defaults, overlaid by the file `text` (if any; `origin` names it in errors), then by
    /// each `KEY=VALUE` in `sets` (keys below `sim`, with or without the `sim.` prefix), then
    /// validated.
    pub fn from_toml_with_sets(
        file: Option<(&str, &str)>,
        sets: &[String],
    ) -> Result<Self, ConfigError> {
        let mut root = match file {
            Some((text, origin)) => {
                // Parse once into the schema so that file errors carry the file's lines.
                let parse = |error| ConfigError::Parse {
                    origin: origin.to_owned(),
                    error,
                };
                toml::from_str::<SimConfigFile>(text).map_err(parse)?;
                toml::from_str::<toml::Table>(text).map_err(parse)?
            }
            None => toml::Table::new(),
        };
        for set in sets {
            // Each override alone first, so that an error names the override at fault.
            let mut alone = root.clone();
            apply_set(&mut alone, set)?;
            alone
                .try_into::<SimConfigFile>()
                .map_err(|e| ConfigError::Set {
                    set: set.clone(),
                    reason: e.message().to_owned(),
                })?;
            apply_set(&mut root, set)?;
        }
        let file: SimConfigFile = root.try_into().map_err(|e| ConfigError::Set {
            set: sets.join(" "),
            reason: e.message().to_owned(),
        })?;
        file.sim.validate()?;
        Ok(file.sim)
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let invalid = |key: &'static str, reason: &str| {
            Err(ConfigError::Invalid {
                key,
                reason: reason.to_owned(),
            })
        };
        let n = &self.network;
        self.state_to()?;
        let key = self.control_key()?;
        let allow = self.control_allow()?;
        if let Some(beyond) = allow.iter().position(|net| !net.is_loopback())
            && key.is_none()
            && !n.insecure
        {
            return Err(ConfigError::Invalid {
                key: "network.control_allow",
                reason: format!(
                    "admits `{}`, beyond loopback, but commands are not authenticated: set \
                     `network.control_key_file` (a file holding a hex key of 16-256 bytes) or \
                     `network.control_key`, or accept unauthenticated commands from there with \
                     `network.insecure = true`",
                    n.control_allow[beyond]
                ),
            });
        }
        if !(1..=1000).contains(&n.state_rate_hz) {
            return invalid("network.state_rate_hz", "must be in 1..=1000");
        }
        if !(1..=1024).contains(&n.max_datagrams_per_tick) {
            return invalid("network.max_datagrams_per_tick", "must be in 1..=1024");
        }
        let t = &self.timing;
        if t.phase_offset_us >= 1000 {
            return invalid("timing.phase_offset_us", "must be in 0..=999");
        }
        if t.spin_us >= 1000 {
            return invalid("timing.spin_us", "must be in 0..=999");
        }
        if !(1..=10_000).contains(&t.catch_up_cap_ms) {
            return invalid("timing.catch_up_cap_ms", "must be in 1..=10000");
        }
        if !(1..=99).contains(&t.fifo_priority) {
            return invalid("timing.fifo_priority", "must be in 1..=99");
        }
        if t.require_realtime && !t.realtime {
            return invalid(
                "timing.require_realtime",
                "needs timing.realtime = true (real time that is not asked for cannot be required)",
            );
        }
        let g = &self.targets;
        if !(1..=1000).contains(&g.period_ms) {
            return invalid("targets.period_ms", "must be in 1..=1000");
        }
        if !(g.initial_positions.is_empty() || g.initial_positions.len() == JOINT_COUNT) {
            return invalid(
                "targets.initial_positions",
                "must be empty or hold 8 values",
            );
        }
        if g.initial_positions.iter().any(|x| !x.is_finite()) {
            return invalid("targets.initial_positions", "must be finite");
        }
        let w = &self.watchdog;
        if w.hold_after_ms == 0 || w.hold_after_ms >= w.fault_after_ms {
            return invalid(
                "watchdog.hold_after_ms",
                "must be > 0 and < watchdog.fault_after_ms",
            );
        }
        let h = &self.hard_stops;
        if !(h.margin_rad.is_finite() && h.margin_rad >= 0.0) {
            return invalid("hard_stops.margin_rad", "must be finite and >= 0");
        }
        if !(h.fault_speed.is_finite() && h.fault_speed >= 0.0) {
            return invalid("hard_stops.fault_speed", "must be finite and >= 0");
        }
        let f = &self.faults;
        probabilities(
            ["faults.drop", "faults.duplicate", "faults.reorder"],
            &self.target_faults(),
        )?;
        if f.pause_ms > 10_000 {
            return invalid("faults.pause_ms", "must be at most 10000");
        }
        if f.pause_ms > 0 && f.pause_every_ms > 0 && f.pause_every_ms <= f.pause_ms {
            return invalid(
                "faults.pause_every_ms",
                "must be longer than faults.pause_ms",
            );
        }
        probabilities(
            [
                "state_faults.drop",
                "state_faults.duplicate",
                "state_faults.reorder",
            ],
            &self.state_faults(),
        )?;
        for p in &self.push {
            if usize::from(p.joint) >= JOINT_COUNT {
                return invalid("push.joint", "must be in 0..=7");
            }
            if !p.torque.is_finite() {
                return invalid("push.torque", "must be finite");
            }
            if !(1..=Push::MAX_DURATION_MS).contains(&p.duration_ms) {
                return invalid("push.duration_ms", "must be in 1..=10000");
            }
        }
        let g = &self.guided;
        for (key, x) in [
            ("guided.stiffness", g.stiffness),
            ("guided.damping", g.damping),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return invalid(key, "must be finite and >= 0");
            }
        }
        if let Err((key, reason)) = self.teacher.check() {
            let key = match key {
                "joints" => "teacher.joints",
                "centre" => "teacher.centre",
                "amplitude" => "teacher.amplitude",
                "phase" => "teacher.phase",
                "frequency_hz" => "teacher.frequency_hz",
                "wander" => "teacher.wander",
                "wander_period_s" => "teacher.wander_period_s",
                "stiffness" => "teacher.stiffness",
                "damping" => "teacher.damping",
                _ => "teacher.torque_max",
            };
            return invalid(key, &reason);
        }
        Ok(())
    }

    /// `network.state_to` as an address; `None` for automatic.
    pub fn state_to(&self) -> Result<Option<SocketAddr>, ConfigError> {
        let text = self.network.state_to.trim();
        if text.is_empty() {
            return Ok(None);
        }
        text.parse().map(Some).map_err(|_| ConfigError::Invalid {
            key: "network.state_to",
            reason: format!("`{text}` is not an IP:port address"),
        })
    }

    /// `network.control_key` or the key in `network.control_key_file`; `None` for no
    /// authentication.
    pub fn control_key(&self) -> Result<Option<ControlKey>, ConfigError> {
        let n = &self.network;
        let inline = n.control_key.trim();
        let file = n.control_key_file.trim();
        let (key, text) = match (inline.is_empty(), file.is_empty()) {
            (true, true) => return Ok(None),
            (false, true) => ("network.control_key", inline.to_owned()),
            (true, false) => (
                "network.control_key_file",
                std::fs::read_to_string(file).map_err(|e| ConfigError::Invalid {
                    key: "network.control_key_file",
                    reason: format!("cannot read `{file}`: {e}"),
                })?,
            ),
            (false, false) => {
                return Err(ConfigError::Invalid {
                    key: "network.control_key",
                    reason: "and network.control_key_file are both set; set one".to_owned(),
                });
            }
        };
        ControlKey::from_hex(&text)
            .map(Some)
            .map_err(|e| ConfigError::Invalid {
                key,
                reason: if key == "network.control_key_file" {
                    format!("`{file}`: {e}")
                } else {
                    e.to_string()
                },
            })
    }

    /// `network.control_allow`, parsed.
    pub fn control_allow(&self) -> Result<Vec<IpNet>, ConfigError> {
        let allow = &self.network.control_allow;
        if allow.is_empty() {
            return Err(ConfigError::Invalid {
                key: "network.control_allow",
                reason: "is empty: no one could command the simulator (loopback is \
                         [\"127.0.0.0/8\", \"::1/128\"])"
                    .to_owned(),
            });
        }
        allow
            .iter()
            .map(|a| {
                IpNet::parse(a).map_err(|reason| ConfigError::Invalid {
                    key: "network.control_allow",
                    reason,
                })
            })
            .collect()
    }

    /// The simulator core's parameters.
    pub fn sim_params(&self) -> SimParams {
        let p = &self.targets.initial_positions;
        SimParams {
            interpolation: self.targets.interpolation,
            target_period: ms(self.targets.period_ms),
            late_after: ms(self.targets.late_after_ms),
            hold_after: ms(self.watchdog.hold_after_ms),
            fault_after: ms(self.watchdog.fault_after_ms),
            hard_stop_margin: self.hard_stops.margin_rad,
            hard_stop_fault_speed: self.hard_stops.fault_speed,
            initial_positions: (p.len() == JOINT_COUNT).then(|| std::array::from_fn(|i| p[i])),
            guided: GuidedGains {
                stiffness: self.guided.stiffness,
                damping: self.guided.damping,
            },
            teacher: Teacher::new(&self.teacher),
        }
    }

    /// The faults on received targets.
    pub fn target_faults(&self) -> FaultProfile {
        let f = &self.faults;
        profile(
            f.seed,
            f.drop,
            f.duplicate,
            f.reorder,
            f.delay_ms,
            f.jitter_ms,
        )
    }

    /// The faults on sent states.
    pub fn state_faults(&self) -> FaultProfile {
        let f = &self.state_faults;
        profile(
            f.seed,
            f.drop,
            f.duplicate,
            f.reorder,
            f.delay_ms,
            f.jitter_ms,
        )
    }

    /// The loop pauses.
    pub fn pauses(&self) -> PauseSchedule {
        PauseSchedule::new(ms(self.faults.pause_ms), ms(self.faults.pause_every_ms))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHIPPED: &str = include_str!("../../config/sim.toml");

    fn sets(s: &[&str]) -> Vec<String> {
        s.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_shipped_file_is_the_defaults() {
        let parsed = SimConfig::from_toml_str(SHIPPED, "config/sim.toml").unwrap();
        assert_eq!(parsed, SimConfig::default());
        SimConfig::default().validate().unwrap();
    }

    #[test]
    fn the_shipped_file_comments_every_key() {
        let mut previous = "";
        let mut keys = 0;
        for line in SHIPPED.lines().map(str::trim) {
            let is_key = !line.is_empty() && !line.starts_with('#') && !line.starts_with('[');
            if is_key {
                keys += 1;
                assert!(
                    previous.starts_with('#'),
                    "key without a comment above it: {line}"
                );
            }
            if !line.is_empty() {
                previous = line;
            }
        }
        // Every key of the schema appears (push entries are examples in comments).
        let defaults = toml::Table::try_from(SimConfigFile::default()).unwrap();
        let schema_keys: usize = defaults["sim"]
            .as_table()
            .unwrap()
            .values()
            .filter_map(|v| v.as_table())
            .map(|t| t.len())
            .sum();
        assert_eq!(keys, schema_keys);
    }

    #[test]
    fn every_key_set_alone_to_its_documented_value_changes_nothing() {
        fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
            for (k, v) in t {
                match v {
                    toml::Value::Table(t) => leaves(&format!("{prefix}{k}."), t, out),
                    _ => out.push(format!("{prefix}{k}={v}")),
                }
            }
        }
        let mut documented = Vec::new();
        leaves("", &toml::from_str(SHIPPED).unwrap(), &mut documented);
        assert!(documented.len() >= 30, "{} keys", documented.len());
        let defaults = SimConfig::default();
        for set in documented {
            let c = SimConfig::from_toml_with_sets(None, std::slice::from_ref(&set))
                .unwrap_or_else(|e| panic!("--set {set}: {e}"));
            assert_eq!(c, defaults, "--set {set} changed the settings");
        }
    }

    #[test]
    fn sets_override_the_file() {
        let c = SimConfig::from_toml_with_sets(
            Some((SHIPPED, "sim.toml")),
            &sets(&[
                "watchdog.hold_after_ms=50",
                "sim.network.listen=127.0.0.1:7500",
                "targets.interpolation=\"linear\"",
                "faults.drop=0.25",
            ]),
        )
        .unwrap();
        assert_eq!(c.watchdog.hold_after_ms, 50);
        assert_eq!(c.network.listen, "127.0.0.1:7500".parse().unwrap());
        assert_eq!(c.targets.interpolation, Interpolation::Linear);
        assert_eq!(c.target_faults().drop, 0.25);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused_by_name() {
        let e = SimConfig::from_toml_with_sets(None, &sets(&["watchdog.hold_afterms=5"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("watchdog.hold_afterms") && e.contains("hold_afterms"),
            "{e}"
        );
        let e = SimConfig::from_toml_str("[sim.watchdog]\nhold_after = 3\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.toml") && e.contains("hold_after"), "{e}");
        let e = SimConfig::from_toml_with_sets(None, &sets(&["faults.drop=2"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("faults.drop"), "{e}");
        let e = SimConfig::from_toml_with_sets(None, &sets(&["watchdog.fault_after_ms=20"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("hold_after_ms"), "{e}");
        let e = SimConfig::from_toml_with_sets(None, &sets(&["network.state_to=nowhere"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("state_to"), "{e}");
        assert!(SimConfig::from_toml_with_sets(None, &sets(&["novalue"])).is_err());
    }

    #[test]
    fn flags_become_overrides_and_pushes() {
        assert_eq!(
            sets_from_pairs("faults", "drop=0.1, delay_ms=20,"),
            vec![
                "faults.drop=0.1".to_owned(),
                "faults.delay_ms=20".to_owned()
            ]
        );
        let p = push_from_pairs("joint=3,torque=-0.5,duration_ms=200,at_ms=1000,every_ms=5000")
            .unwrap();
        assert_eq!((p.joint, p.torque, p.every_ms), (3, -0.5, 5000));
        assert!(
            push_from_pairs("joint=3,torque=1").is_err(),
            "duration and start are required"
        );
        assert!(push_from_pairs("joint=9,torque=1,duration_ms=1,at_ms=0").is_err());
        assert!(push_from_pairs("joint=1,force=1,duration_ms=1,at_ms=0").is_err());
    }

    #[test]
    fn pushes_come_from_an_array_of_tables() {
        let text = "[[sim.push]]\njoint = 3\ntorque = -0.4\nduration_ms = 300\nat_ms = 2000\n";
        let c = SimConfig::from_toml_str(text, "t").unwrap();
        assert_eq!(c.push.len(), 1);
        assert_eq!(c.push[0].every_ms, 0);
        let bad = "[[sim.push]]\njoint = 8\ntorque = 1.0\nduration_ms = 3\nat_ms = 0\n";
        assert!(SimConfig::from_toml_str(bad, "t").is_err());
    }

    #[test]
    fn control_beyond_loopback_needs_a_key_or_an_explicit_opt_out() {
        let beyond = "network.control_allow=[\"127.0.0.0/8\", \"10.0.0.0/8\"]";
        let e = SimConfig::from_toml_with_sets(None, &sets(&[beyond]))
            .unwrap_err()
            .to_string();
        for needed in [
            "network.control_allow",
            "10.0.0.0/8",
            "network.control_key_file",
            "network.insecure = true",
        ] {
            assert!(e.contains(needed), "{needed} missing from: {e}");
        }
        let hex = "00112233445566778899aabbccddeeff";
        for ok in [
            vec![beyond, "network.insecure=true"],
            vec![beyond, &format!("network.control_key={hex}")],
        ] {
            SimConfig::from_toml_with_sets(None, &sets(&ok)).unwrap();
        }
        let e = SimConfig::from_toml_with_sets(None, &sets(&["network.control_allow=[]"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("network.control_allow"), "{e}");
        let e = SimConfig::from_toml_with_sets(None, &sets(&["network.control_allow=[\"x\"]"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("network.control_allow") && e.contains("`x`"),
            "{e}"
        );
    }

    #[test]
    fn the_key_comes_inline_or_from_a_file_in_hex_whitespace_ignored() {
        let dir = std::env::temp_dir().join(format!("rhythm-sim-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("key");
        let hex = "00112233445566778899aabbccddeeff";
        std::fs::write(&file, format!("  {hex}\n")).unwrap();
        let from_file = format!("network.control_key_file={}", file.display());
        let c = SimConfig::from_toml_with_sets(None, &sets(&[&from_file])).unwrap();
        assert!(c.control_key().unwrap().is_some());
        let e = SimConfig::from_toml_with_sets(
            None,
            &sets(&[&from_file, &format!("network.control_key={hex}")]),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("both set"), "{e}");
        std::fs::write(&file, "not hex").unwrap();
        let e = SimConfig::from_toml_with_sets(None, &sets(&[&from_file]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("network.control_key_file") && e.contains(&file.display().to_string()),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        let e = SimConfig::from_toml_with_sets(None, &sets(&[&from_file]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot read"), "{e}");
    }
}
