//! The node: a DDS participant (RustDDS) configured from `[daemon.ros2]`, a publishing thread fed
//! by the loop's tick records, and a subscribing thread that hands demonstrations to the loop.
//!
//! Neither thread is the loop's: the loop offers each tick with `try_send` and takes samples with
//! `try_recv` ([`rhythm_daemon::tap`]); a stalled or absent ROS graph fills a queue, and the loop
//! drops and counts, never waits. Nor does the loop ever wake the node: the publishing thread
//! never blocks on the queue (a blocked receiver would make each `try_send` a futex wake-up of
//! another CPU, which costs the loop's tick tens of µs on a virtual machine); it sleeps to
//! [`PICK_UP_NS`] after each tick's deadline and takes what the loop has offered.

use std::net::{IpAddr, Ipv4Addr};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::TrySendError;
use rhythm_daemon::TickRecord;
use rhythm_daemon::config::{DofSource, Reliability, Ros2Config};
use rhythm_daemon::tap::{Arrived, Command, Tap};
use rhythm_rt::time as rt;
use rhythm_wire::Modulation;
use ros2_client::dds::rustdds::{self, DomainParticipantBuilder};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, Name, NodeName, NodeOptions, Publisher, QosProfile, Subscription};

use crate::demux::Demux;
use crate::msg::{
    Float64MultiArray, Header, JointState, MultiArrayDimension, MultiArrayLayout, StringMsg, Time,
    float64_multi_array_type, joint_state_type, string_type,
};

/// The topics, relative to the node's namespace.
pub mod topic {
    /// Measured joints, `sensor_msgs/msg/JointState`.
    pub const JOINT_STATES: &str = "joint_states";
    /// Commanded joints, `sensor_msgs/msg/JointState`.
    pub const JOINT_TARGETS: &str = "rhythm/joint_targets";
    /// Ω, Φ and lock per clock, `std_msgs/msg/Float64MultiArray`.
    pub const CLOCKS: &str = "rhythm/clocks";
    /// The mode, `std_msgs/msg/String`.
    pub const MODE: &str = "rhythm/mode";
    /// Demonstration in, `std_msgs/msg/Float64MultiArray`, one value per DOF.
    pub const DEMONSTRATION: &str = "rhythm/demonstration";
    /// Mode switches in (with `daemon.ros2.control`), `std_msgs/msg/String`: `learn`, `replay`,
    /// `hold`, `teach`.
    pub const SET_MODE: &str = "rhythm/set_mode";
    /// Modulations of the replay in (with `daemon.ros2.control`), `std_msgs/msg/Float64MultiArray`:
    /// `[Ω rad/s, r, g rad]`, NaN for a value left as it is ([`super::modulation`]).
    pub const SET_MODULATION: &str = "rhythm/set_modulation";
}

/// Why a modulation array was refused (it changes nothing).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModulationError {
    /// Not three values.
    #[error("{0} values, expected 3: [omega rad/s, r, g rad], NaN for one left as it is")]
    Length(usize),
    /// A value is infinite.
    #[error("value {0} is infinite")]
    Infinite(usize),
    /// All three are NaN.
    #[error("nothing to change: all three values are NaN")]
    Empty,
}

/// The modulation of a `rhythm/set_modulation` array `[Ω, r, g]`: Ω in rad/s, r the factor of
/// the learned amplitude, g the anchor in rad; NaN leaves that value as it is. The loop checks
/// the values' ranges as it checks `rhythm ctl set`.
pub fn modulation(data: &[f64]) -> Result<Modulation, ModulationError> {
    let &[omega, r, g] = data else {
        return Err(ModulationError::Length(data.len()));
    };
    if let Some(i) = data.iter().position(|v| v.is_infinite()) {
        return Err(ModulationError::Infinite(i));
    }
    let given = |v: f64| (!v.is_nan()).then_some(v);
    let m = Modulation {
        omega: given(omega),
        r: given(r),
        g: given(g),
    };
    if m.omega.is_none() && m.r.is_none() && m.g.is_none() {
        return Err(ModulationError::Empty);
    }
    Ok(m)
}

/// Why the node could not start.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// The DDS participant could not be created.
    #[error("ROS 2 (DDS domain {domain}): cannot create the participant: {message}")]
    Participant {
        /// The domain.
        domain: u16,
        /// What the library said.
        message: String,
    },
    /// A node, topic, publisher or subscription could not be created.
    #[error("ROS 2: cannot create {what}: {message}")]
    Create {
        /// What.
        what: String,
        /// What the library said.
        message: String,
    },
    /// A thread could not be started.
    #[error("ROS 2: cannot start a thread: {0}")]
    Thread(String),
}

fn create(what: impl Into<String>) -> impl FnOnce(String) -> Ros2Error {
    let what = what.into();
    move |message| Ros2Error::Create { what, message }
}

/// A DDS participant as `[daemon.ros2]` sets it: with `loopback_only`, it joins no multicast
/// group, announces and sends discovery only to 127.0.0.1 and advertises only 127.0.0.1.
pub fn context(domain: u16, loopback_only: bool) -> Result<Context, Ros2Error> {
    let mut builder = DomainParticipantBuilder::new(domain);
    if loopback_only {
        // Only interfaces with these addresses are used for multicast joins, multicast sends and
        // the locators advertised; the loopback interface carries no multicast on Linux, so none
        // is sent, and discovery goes to the unicast localhost peers (127.0.0.1, the well-known
        // ports of participants 0–119).
        builder = builder
            .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
            .same_host_loopback(true);
    }
    let participant = builder.build().map_err(|e| Ros2Error::Participant {
        domain,
        message: e.to_string(),
    })?;
    Context::from_domain_participant(participant).map_err(|e| Ros2Error::Participant {
        domain,
        message: e.to_string(),
    })
}

/// The QoS of every topic: `reliability`, keep last `depth`, volatile.
pub fn qos(config: &Ros2Config) -> QosProfile {
    let profile = QosProfile::publisher_default()
        .history(History::KeepLast {
            depth: config.depth,
        })
        .durability(Durability::Volatile);
    match config.reliability {
        Reliability::Reliable => {
            profile.reliability_reliable(WhenFull::Wait(Duration::from_millis(10)))
        }
        Reliability::BestEffort => profile.reliability_best_effort(),
    }
}

/// `namespace` as ros2-client wants it: `/` for none, else absolute without a trailing slash.
pub fn namespace(config: &Ros2Config) -> String {
    let ns = config.namespace.trim_matches('/');
    format!("/{ns}")
}

/// A topic name under `ns` (`rhythm/clocks` → namespace `ns/rhythm`, base `clocks`).
pub fn topic_name(ns: &str, topic: &str) -> Result<Name, Ros2Error> {
    let (dir, base) = topic.rsplit_once('/').unwrap_or(("", topic));
    let full_ns = match (ns.trim_end_matches('/'), dir) {
        ("", "") => "/".to_owned(),
        (n, "") => n.to_owned(),
        (n, d) => format!("{n}/{d}"),
    };
    Name::new(&full_ns, base).map_err(|e| Ros2Error::Create {
        what: format!("topic {topic} in {ns}"),
        message: format!("{e:?}"),
    })
}

/// How long after a tick's deadline the publishing thread looks for its record: the loop's tick
/// has normally finished by then (its work is 0.1–0.3 ms).
pub const PICK_UP_NS: u64 = 500_000;

/// What the node is started with.
#[derive(Debug, Clone)]
pub struct Settings {
    /// `[daemon.ros2]`.
    pub config: Ros2Config,
    /// The DDS domain (resolved from the key, `ROS_DOMAIN_ID` or 0).
    pub domain: u16,
    /// `daemon.input.dofs`, the order of a demonstration's values.
    pub dofs: Vec<DofSource>,
    /// The robot's joint names, by joint index.
    pub joint_names: Vec<String>,
    /// The loop's period (ns): when to look for the next tick.
    pub period_ns: u64,
}

/// What the node did, when it has stopped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Tick records published.
    pub ticks: u64,
    /// Publications that failed.
    pub publish_errors: u64,
    /// CPU time of the publishing thread (ns).
    pub publish_cpu_ns: u64,
    /// Demonstration arrays taken.
    pub demonstrations: u64,
    /// Arrays refused (wrong length, not finite, undecodable).
    pub refused: u64,
    /// Samples a full queue to the loop refused.
    pub dropped: u64,
    /// Mode switches passed to the loop.
    pub modes: u64,
    /// Mode words refused (not `learn`, `replay`, `hold` or `teach`) or dropped by a full queue.
    pub modes_refused: u64,
    /// Modulations passed to the loop.
    pub modulations: u64,
    /// Modulation arrays refused ([`ModulationError`]) or dropped by a full queue.
    pub modulations_refused: u64,
}

/// A running node.
#[derive(Debug)]
pub struct RunningNode {
    publisher: JoinHandle<Stats>,
    subscriber: JoinHandle<Stats>,
    stop: Arc<AtomicBool>,
}

impl RunningNode {
    /// Waits until the loop has stopped (its tick queue closes) and returns what the node did.
    pub fn join(self) -> Stats {
        let published = self.publisher.join().unwrap_or_default();
        self.stop.store(true, Ordering::Relaxed);
        let subscribed = self.subscriber.join().unwrap_or_default();
        Stats {
            demonstrations: subscribed.demonstrations,
            refused: subscribed.refused,
            dropped: subscribed.dropped,
            modes: subscribed.modes,
            modes_refused: subscribed.modes_refused,
            modulations: subscribed.modulations,
            modulations_refused: subscribed.modulations_refused,
            ..published
        }
    }
}

struct Publishers {
    joint_states: Publisher<JointState>,
    joint_targets: Publisher<JointState>,
    clocks: Publisher<Float64MultiArray>,
    mode: Publisher<StringMsg>,
}

/// Starts the node on `tap`; it runs until the loop drops its end.
pub fn start(settings: Settings, tap: Tap) -> Result<RunningNode, Ros2Error> {
    settings
        .config
        .validate()
        .map_err(|e| create("the node")(e.to_string()))?;
    let context = context(settings.domain, settings.config.loopback_only)?;
    let ns = namespace(&settings.config);
    let node_name = NodeName::new(&ns, &settings.config.node_name)
        .map_err(|e| create("the node name")(format!("{e:?}")))?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| create("the node")(format!("{e:?}")))?;
    let qos = qos(&settings.config);
    let topic = |name: &str, ty| -> Result<_, Ros2Error> {
        node.create_topic(&topic_name(&ns, name)?, ty, &qos)
            .map_err(|e| create(format!("topic {name}"))(e.to_string()))
    };
    let t_states = topic(topic::JOINT_STATES, joint_state_type())?;
    let t_targets = topic(topic::JOINT_TARGETS, joint_state_type())?;
    let t_clocks = topic(topic::CLOCKS, float64_multi_array_type())?;
    let t_mode = topic(topic::MODE, string_type())?;
    let t_demo = topic(topic::DEMONSTRATION, float64_multi_array_type())?;
    let t_control = if settings.config.control {
        Some((
            topic(topic::SET_MODE, string_type())?,
            topic(topic::SET_MODULATION, float64_multi_array_type())?,
        ))
    } else {
        None
    };
    let publishers = Publishers {
        joint_states: node
            .create_publisher(&t_states, None)
            .map_err(|e| create("the joint_states publisher")(e.to_string()))?,
        joint_targets: node
            .create_publisher(&t_targets, None)
            .map_err(|e| create("the joint_targets publisher")(e.to_string()))?,
        clocks: node
            .create_publisher(&t_clocks, None)
            .map_err(|e| create("the clocks publisher")(e.to_string()))?,
        mode: node
            .create_publisher(&t_mode, None)
            .map_err(|e| create("the mode publisher")(e.to_string()))?,
    };
    let demo: Subscription<Float64MultiArray> = node
        .create_subscription(&t_demo, None)
        .map_err(|e| create("the demonstration subscription")(e.to_string()))?;
    let control = match &t_control {
        Some((t_mode, t_modulation)) => Some(Control {
            set_mode: node
                .create_subscription(t_mode, None)
                .map_err(|e| create("the set_mode subscription")(e.to_string()))?,
            set_modulation: node
                .create_subscription(t_modulation, None)
                .map_err(|e| create("the set_modulation subscription")(e.to_string()))?,
        }),
        None => None,
    };
    tracing::info!(
        domain = settings.domain, namespace = %ns, loopback_only = settings.config.loopback_only,
        "ROS 2 node running"
    );

    let stop = Arc::new(AtomicBool::new(false));
    let Tap {
        ticks,
        samples,
        commands,
    } = tap;
    let joint_names = settings.joint_names.clone();
    let period_ns = settings.period_ns.max(1_000_000);
    let stop_pub = stop.clone();
    let publisher = std::thread::Builder::new()
        .name("rhythm-ros2-pub".into())
        .spawn(move || {
            // The node and its context live as long as the publishers.
            let _node = node;
            let _context = context;
            // Tick times are on the monotonic clock; stamps are on the wall clock.
            let wall_minus_mono = rt::realtime_ns().wrapping_sub(rt::monotonic_ns());
            let cpu0 = rt::thread_cpu_ns();
            let mut stats = Stats::default();
            // When to look next, and how long to wait when the record is not there yet (doubling
            // up to a period while the loop is silent).
            let mut next = rt::monotonic_ns();
            let mut wait = period_ns / 8;
            loop {
                let record = match ticks.try_recv() {
                    Ok(record) => record,
                    Err(crossbeam_channel::TryRecvError::Empty) => {
                        rt::sleep_until(next);
                        next = rt::monotonic_ns().saturating_add(wait);
                        wait = wait.saturating_mul(2).min(period_ns);
                        continue;
                    }
                    Err(crossbeam_channel::TryRecvError::Disconnected) => break,
                };
                next = record
                    .time_ns
                    .saturating_add(period_ns)
                    .saturating_add(PICK_UP_NS);
                wait = period_ns / 8;
                let stamp = Time::from_ns(record.time_ns.wrapping_add(wall_minus_mono));
                let errors = publish(&publishers, &record, stamp, &joint_names);
                stats.ticks += 1;
                if errors > 0 {
                    if stats.publish_errors == 0 {
                        tracing::warn!("ROS 2: a publication failed (counted from now on)");
                    }
                    stats.publish_errors += errors;
                }
            }
            stats.publish_cpu_ns = rt::thread_cpu_ns().saturating_sub(cpu0);
            stop_pub.store(true, Ordering::Relaxed);
            stats
        })
        .map_err(|e| Ros2Error::Thread(e.to_string()))?;
    let stop_sub = stop.clone();
    let dofs = settings.dofs.clone();
    let subscriber = std::thread::Builder::new()
        .name("rhythm-ros2-sub".into())
        .spawn(move || subscribe(demo, control, &dofs, &samples, &commands, &stop_sub))
        .map_err(|e| Ros2Error::Thread(e.to_string()))?;
    Ok(RunningNode {
        publisher,
        subscriber,
        stop,
    })
}

fn joint_state(stamp: Time, names: &[String], q: &[f64], qd: &[f64], effort: &[f64]) -> JointState {
    JointState {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        name: names.to_vec(),
        position: q.to_vec(),
        velocity: qd.to_vec(),
        effort: effort.to_vec(),
    }
}

/// The `rhythm/clocks` array: per clock, Ω (rad/s), Φ (rad) and locked (1 or 0).
pub fn clocks(record: &TickRecord) -> Float64MultiArray {
    let c = usize::from(record.n_clocks).min(record.omega.len());
    let data: Vec<f64> = (0..c)
        .flat_map(|i| {
            let locked = if record.locked >> i & 1 == 1 {
                1.0
            } else {
                0.0
            };
            [record.omega[i], record.phase[i], locked]
        })
        .collect();
    let n = c as u32;
    Float64MultiArray {
        layout: MultiArrayLayout {
            dim: vec![
                MultiArrayDimension {
                    label: "clock".into(),
                    size: n,
                    stride: 3 * n,
                },
                MultiArrayDimension {
                    label: "omega,phi,locked".into(),
                    size: 3,
                    stride: 3,
                },
            ],
            data_offset: 0,
        },
        data,
    }
}

/// Publishes one tick; returns the number of failed publications.
fn publish(p: &Publishers, record: &TickRecord, stamp: Time, names: &[String]) -> u64 {
    let mut errors = 0;
    let mut count = |ok: bool| errors += u64::from(!ok);
    if let Some((q, qd, effort)) = &record.joint_state {
        count(
            p.joint_states
                .publish(joint_state(stamp, names, q, qd, effort))
                .is_ok(),
        );
    }
    if let Some(targets) = &record.targets {
        let msg = joint_state(stamp, names, targets, &record.target_velocities, &[]);
        count(p.joint_targets.publish(msg).is_ok());
    }
    count(p.clocks.publish(clocks(record)).is_ok());
    let mode = StringMsg {
        data: record.mode.as_str().to_owned(),
    };
    count(p.mode.publish(mode).is_ok());
    errors
}

/// The subscriptions of `daemon.ros2.control`.
struct Control {
    set_mode: Subscription<StringMsg>,
    set_modulation: Subscription<Float64MultiArray>,
}

/// Hands a control message's command to the loop, counting it as passed or refused (ill formed,
/// or dropped by a full queue); returns what became of it, for the log.
fn forward<E: std::fmt::Display>(
    parsed: Result<Command, E>,
    commands: &crossbeam_channel::Sender<Command>,
    (passed, refused): (&mut u64, &mut u64),
) -> String {
    let what = match parsed {
        Ok(command) if commands.try_send(command).is_ok() => {
            *passed += 1;
            return "passed to the loop".to_owned();
        }
        Ok(_) => "dropped: commands arrive faster than one a tick".to_owned(),
        Err(e) => format!("refused: {e}"),
    };
    *refused += 1;
    what
}

fn subscribe(
    mut demo: Subscription<Float64MultiArray>,
    mut control: Option<Control>,
    dofs: &[DofSource],
    samples: &crossbeam_channel::Sender<Arrived>,
    commands: &crossbeam_channel::Sender<Command>,
    stop: &AtomicBool,
) -> Stats {
    use rustdds::mio1::{Events, Interest, Poll, Token};
    let mut stats = Stats::default();
    let mut demux = Demux::new(dofs);
    let mut out = Vec::new();
    let poll = Poll::new().and_then(|poll| {
        poll.registry()
            .register(&mut demo, Token(0), Interest::READABLE)?;
        if let Some(c) = &mut control {
            poll.registry()
                .register(&mut c.set_mode, Token(1), Interest::READABLE)?;
            poll.registry()
                .register(&mut c.set_modulation, Token(2), Interest::READABLE)?;
        }
        Ok(poll)
    });
    let mut poll = match poll {
        Ok(poll) => poll,
        Err(e) => {
            tracing::error!("ROS 2: cannot wait for demonstrations: {e}");
            return stats;
        }
    };
    let mut events = Events::with_capacity(8);
    let mut control_log = rhythm_rt::LogLimit::new(Duration::from_secs(1));
    while !stop.load(Ordering::Relaxed) {
        if poll
            .poll(&mut events, Some(Duration::from_millis(100)))
            .is_err()
        {
            continue;
        }
        // Edge-triggered: take everything that has arrived, whatever woke the poll.
        loop {
            match demo.take() {
                Ok(Some((msg, _info))) => {
                    let arrival_ns = rt::monotonic_ns();
                    match demux.split(&msg.data, arrival_ns, &mut out) {
                        Ok(()) => {
                            stats.demonstrations += 1;
                            for sample in out.drain(..) {
                                match samples.try_send(Arrived { arrival_ns, sample }) {
                                    Ok(()) => {}
                                    Err(TrySendError::Full(_)) => stats.dropped += 1,
                                    Err(TrySendError::Disconnected(_)) => return stats,
                                }
                            }
                        }
                        Err(e) => {
                            if stats.refused == 0 {
                                tracing::warn!(
                                    "ROS 2: {}: {e} (refused; later refusals are counted)",
                                    topic::DEMONSTRATION
                                );
                            }
                            stats.refused += 1;
                        }
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    stats.refused += 1;
                    break;
                }
            }
        }
        let Some(c) = &control else {
            continue;
        };
        while let Ok(Some((msg, _info))) = c.set_mode.take() {
            let word = msg.data.trim();
            let what = forward(
                word.parse::<rhythm_wire::Mode>().map(Command::Mode),
                commands,
                (&mut stats.modes, &mut stats.modes_refused),
            );
            if let Some(held) = control_log.allow(std::time::Instant::now()) {
                tracing::info!(
                    "ROS 2: {} `{}` {what} ({held} more held back from the log)",
                    topic::SET_MODE,
                    word.escape_debug()
                );
            }
        }
        while let Ok(Some((msg, _info))) = c.set_modulation.take() {
            let what = forward(
                modulation(&msg.data).map(Command::Modulate),
                commands,
                (&mut stats.modulations, &mut stats.modulations_refused),
            );
            if let Some(held) = control_log.allow(std::time::Instant::now()) {
                tracing::info!(
                    "ROS 2: {} {:?} {what} ({held} more held back from the log)",
                    topic::SET_MODULATION,
                    msg.data
                );
            }
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_modulation_array_is_omega_r_g_with_nan_for_unchanged_and_anything_else_is_refused() {
        assert_eq!(
            modulation(&[9.0, f64::NAN, -0.1]),
            Ok(Modulation {
                omega: Some(9.0),
                r: None,
                g: Some(-0.1),
            })
        );
        assert_eq!(
            modulation(&[f64::NAN, 1.3, f64::NAN]).map(|m| (m.omega, m.r, m.g)),
            Ok((None, Some(1.3), None))
        );
        assert_eq!(modulation(&[9.0, 1.0]), Err(ModulationError::Length(2)));
        assert_eq!(modulation(&[]), Err(ModulationError::Length(0)));
        assert_eq!(
            modulation(&[9.0, f64::INFINITY, 0.0]),
            Err(ModulationError::Infinite(1))
        );
        assert_eq!(modulation(&[f64::NAN; 3]), Err(ModulationError::Empty));
    }

    #[test]
    fn topic_names_sit_under_the_namespace() {
        let full = |ns, t| {
            topic_name(ns, t)
                .unwrap()
                .to_dds_name("rt", &NodeName::new("/", "n").unwrap(), "")
        };
        assert_eq!(full("/", topic::JOINT_STATES), "rt/joint_states");
        assert_eq!(full("/", topic::CLOCKS), "rt/rhythm/clocks");
        assert_eq!(
            full("/lab/arm", topic::JOINT_STATES),
            "rt/lab/arm/joint_states"
        );
        assert_eq!(
            full("/lab", topic::DEMONSTRATION),
            "rt/lab/rhythm/demonstration"
        );
    }

    #[test]
    fn the_clocks_array_holds_omega_phi_and_lock_per_clock() {
        let mut r = TickRecord {
            n_clocks: 2,
            locked: 0b10,
            ..TickRecord::default()
        };
        r.omega[..2].copy_from_slice(&[6.0, 3.0]);
        r.phase[..2].copy_from_slice(&[1.0, 2.0]);
        let m = clocks(&r);
        assert_eq!(m.data, [6.0, 1.0, 0.0, 3.0, 2.0, 1.0]);
        assert_eq!((m.layout.dim[0].size, m.layout.dim[0].stride), (2, 6));
    }
}
