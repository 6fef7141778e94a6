//! The node against a second RustDDS participant on loopback, in one process: tick records
//! offered on the tap come out as the standard messages, a demonstration published comes out of
//! the tap as the samples a device would have sent, and the node stops when the loop's end goes.

use std::time::{Duration, Instant};

use rhythm_daemon::TickRecord;
use rhythm_daemon::config::{DofSource, Ros2Config};
use rhythm_daemon::tap::Command;
use rhythm_ros2::msg::{
    Float64MultiArray, JointState, StringMsg, float64_multi_array_type, joint_state_type,
    string_type,
};
use rhythm_ros2::node::{context, topic, topic_name};
use rhythm_ros2::{Settings, start};
use rhythm_wire::{Mode, Modulation};
use ros2_client::{NodeName, NodeOptions, QosProfile};

/// A domain of this test binary's own (tests in one binary run at once: each takes its own).
fn domain(offset: u16) -> u16 {
    180 + (std::process::id() % 20) as u16 * 2 + offset
}

fn settings(domain: u16, namespace: &str) -> Settings {
    let dof = |name: &str, channel| DofSource {
        name: name.into(),
        device: 1,
        channel,
        min: None,
        max: None,
    };
    Settings {
        config: Ros2Config {
            enabled: true,
            domain_id: Some(domain),
            namespace: namespace.into(),
            ..Ros2Config::default()
        },
        domain,
        dofs: vec![dof("x", 0), dof("y", 1)],
        joint_names: rhythm_robot::JOINT_NAMES.map(str::to_owned).to_vec(),
        period_ns: 10_000_000,
    }
}

/// Waits up to 20 s for `f` to give something, polling every 2 ms.
fn within<T>(what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(t) = f() {
            return t;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no {what} within 20 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn record(seq: u64) -> TickRecord {
    let mut r = TickRecord {
        time_ns: rhythm_rt::time::monotonic_ns(),
        mode: Mode::Learn,
        n_dof: 2,
        n_clocks: 1,
        locked: 1,
        ..TickRecord::default()
    };
    r.omega[0] = 6.25;
    r.phase[0] = 0.5;
    let q = std::array::from_fn(|i| 0.01 * i as f64 + 1e-6 * seq as f64);
    r.joint_state = Some((q, [0.5; 8], [0.0; 8]));
    r.targets = Some([0.25; 8]);
    r.target_velocities = [-0.125; 8];
    r
}

#[test]
fn ticks_go_out_as_standard_messages_and_demonstrations_come_in_as_device_samples() {
    let domain = domain(0);
    let (tap, mut link) = rhythm_daemon::tap::channel(64);
    let node = start(settings(domain, "/lab"), tap).expect("the node starts");

    let ctx = context(domain, true).unwrap();
    let mut peer = ctx
        .new_node(
            NodeName::new("/", "peer").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let qos = QosProfile::publisher_default();
    let topic_of = |name, ty| {
        peer.create_topic(&topic_name("/lab", name).unwrap(), ty, &qos)
            .unwrap()
    };
    let t_states = topic_of(topic::JOINT_STATES, joint_state_type());
    let t_targets = topic_of(topic::JOINT_TARGETS, joint_state_type());
    let t_clocks = topic_of(topic::CLOCKS, float64_multi_array_type());
    let t_mode = topic_of(topic::MODE, string_type());
    let t_demo = topic_of(topic::DEMONSTRATION, float64_multi_array_type());
    let states = peer
        .create_subscription::<JointState>(&t_states, None)
        .unwrap();
    let targets = peer
        .create_subscription::<JointState>(&t_targets, None)
        .unwrap();
    let clocks = peer
        .create_subscription::<Float64MultiArray>(&t_clocks, None)
        .unwrap();
    let mode = peer
        .create_subscription::<StringMsg>(&t_mode, None)
        .unwrap();
    let demo = peer
        .create_publisher::<Float64MultiArray>(&t_demo, None)
        .unwrap();

    // Offer ticks, as the loop does, until the peer hears one (discovery takes a moment).
    let mut seq = 0;
    let state = within("joint state", || {
        seq += 1;
        link.offer(&record(seq));
        states.take().ok().flatten().map(|(m, _)| m)
    });
    assert_eq!(state.name, rhythm_robot::JOINT_NAMES);
    assert_eq!(state.position.len(), 8);
    assert_eq!(state.velocity, [0.5; 8]);
    assert!(
        (state.position[3] - 0.03).abs() < 1e-3,
        "{:?}",
        state.position
    );
    let wall = rhythm_rt::time::realtime_ns();
    let stamp = state.header.stamp.to_ns();
    assert!(
        wall.abs_diff(stamp) < 5_000_000_000,
        "stamp {stamp}, wall {wall}"
    );
    let target = within("joint target", || {
        link.offer(&record(seq));
        targets.take().ok().flatten().map(|(m, _)| m)
    });
    assert_eq!(
        (target.position, target.velocity),
        (vec![0.25; 8], vec![-0.125; 8])
    );
    let c = within("clocks", || {
        link.offer(&record(seq));
        clocks.take().ok().flatten().map(|(m, _)| m)
    });
    assert_eq!(c.data, [6.25, 0.5, 1.0]);
    let m = within("mode", || {
        link.offer(&record(seq));
        mode.take().ok().flatten().map(|(m, _)| m)
    });
    assert_eq!(m.data, "learn");

    // A demonstration comes out of the tap as device 1's samples, in order, stamped on arrival.
    let before = rhythm_rt::time::monotonic_ns();
    let mut sent = 0u64;
    let first = within("demonstration sample", || {
        sent += 1;
        let msg = Float64MultiArray {
            data: vec![sent as f64, -(sent as f64)],
            ..Float64MultiArray::default()
        };
        demo.publish(msg).unwrap();
        link.take()
    });
    assert_eq!(first.sample.device, 1);
    assert_eq!(first.sample.sequence, 1);
    assert_eq!(
        (first.sample.channel_count, first.sample.valid_mask),
        (2, 0b11)
    );
    let v = first.sample.channels[0];
    assert_eq!(first.sample.channels[1], -v);
    assert!(first.arrival_ns >= before && first.arrival_ns <= rhythm_rt::time::monotonic_ns());
    assert_eq!(first.sample.time_ns, first.arrival_ns);
    // A wrong length is refused and counted, and what follows still comes through.
    demo.publish(Float64MultiArray {
        data: vec![1.0],
        ..Float64MultiArray::default()
    })
    .unwrap();
    demo.publish(Float64MultiArray {
        data: vec![7.0, 8.0],
        ..Float64MultiArray::default()
    })
    .unwrap();
    let next = within("the sample after a refused array", || {
        link.take().filter(|a| a.sample.channels[0] == 7.0)
    });
    assert_eq!(next.sample.channels[1], 8.0);
    assert!(next.sample.sequence > first.sample.sequence);

    // The loop's end gone, the node stops and reports.
    drop(link);
    let stats = node.join();
    assert!(stats.ticks >= 4, "{stats:?}");
    assert_eq!(stats.refused, 1, "{stats:?}");
    assert!(stats.demonstrations >= 2, "{stats:?}");
}

#[test]
fn every_tick_the_queue_took_is_published_even_with_nobody_listening() {
    // No peer at all: a burst beyond the queue is refused by the full queue (counted by the
    // loop's end), and every tick it took is published.
    let (tap, mut link) = rhythm_daemon::tap::channel(256);
    let node = start(settings(domain(1), ""), tap).expect("the node starts");
    for seq in 0..2000 {
        link.offer(&record(seq));
    }
    let counters = link.counters();
    drop(link);
    let stats = node.join();
    assert_eq!(counters.sent + counters.dropped, 2000, "{counters:?}");
    assert!(counters.sent >= 256, "{counters:?}");
    assert_eq!(stats.ticks, counters.sent, "{stats:?} {counters:?}");
    assert_eq!(stats.publish_errors, 0, "{stats:?}");
}

#[test]
fn with_control_a_mode_word_and_a_modulation_reach_the_loop_and_bad_ones_are_refused() {
    let domain = domain(2);
    let (tap, mut link) = rhythm_daemon::tap::channel(64);
    let mut s = settings(domain, "");
    s.config.control = true;
    let node = start(s, tap).expect("the node starts");
    let ctx = context(domain, true).unwrap();
    let mut peer = ctx
        .new_node(
            NodeName::new("/", "operator").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let t = peer
        .create_topic(
            &topic_name("/", topic::SET_MODE).unwrap(),
            string_type(),
            &QosProfile::publisher_default(),
        )
        .unwrap();
    let set_mode = peer.create_publisher::<StringMsg>(&t, None).unwrap();
    let t = peer
        .create_topic(
            &topic_name("/", topic::SET_MODULATION).unwrap(),
            float64_multi_array_type(),
            &QosProfile::publisher_default(),
        )
        .unwrap();
    let set_modulation = peer
        .create_publisher::<Float64MultiArray>(&t, None)
        .unwrap();
    let word = |w: &str| StringMsg { data: w.to_owned() };
    let array = |data: &[f64]| Float64MultiArray {
        data: data.to_vec(),
        ..Float64MultiArray::default()
    };
    // Until discovery has matched them, messages may be lost: repeat a bad one, then a good one.
    let mode = within("a mode switch", || {
        set_mode.publish(word("dance")).unwrap();
        set_mode.publish(word(" hold ")).unwrap();
        link.take_command()
    });
    assert_eq!(mode, Command::Mode(Mode::Hold));
    let modulation = within("a modulation", || {
        set_modulation.publish(array(&[9.0, 1.0])).unwrap();
        set_modulation
            .publish(array(&[9.0, f64::NAN, -0.25]))
            .unwrap();
        link.take_command()
            .filter(|c| matches!(c, Command::Modulate(_)))
    });
    assert_eq!(
        modulation,
        Command::Modulate(Modulation {
            omega: Some(9.0),
            r: None,
            g: Some(-0.25),
        })
    );
    drop(link);
    let stats = node.join();
    assert!(stats.modes >= 1 && stats.modes_refused >= 1, "{stats:?}");
    assert!(
        stats.modulations >= 1 && stats.modulations_refused >= 1,
        "{stats:?}"
    );
}
