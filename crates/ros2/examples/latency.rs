//! Latency from the loop to a ROS 2 subscriber on loopback: subscribes `/joint_states` of a
//! running `rhythm daemon --ros2` for a while and prints the percentiles of reception time minus
//! the message's stamp (the tick's deadline on the wall clock), in µs.
//!
//! `cargo run --release -p rhythm-ros2 --example latency -- DOMAIN SECONDS`

use std::time::{Duration, Instant};

use rhythm_ros2::msg::{JointState, joint_state_type};
use rhythm_ros2::node::{context, topic, topic_name};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::{NodeName, NodeOptions, QosProfile};

fn main() {
    let mut args = std::env::args().skip(1);
    let domain: u16 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0);
    let seconds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(30);
    let ctx = context(domain, true).expect("a loopback participant");
    let mut node = ctx
        .new_node(
            NodeName::new("/", "rhythm_latency").expect("a node name"),
            NodeOptions::new().enable_rosout(false),
        )
        .expect("a node");
    let topic = node
        .create_topic(
            &topic_name("/", topic::JOINT_STATES).expect("a topic name"),
            joint_state_type(),
            &QosProfile::publisher_default(),
        )
        .expect("the topic");
    let mut states = node
        .create_subscription::<JointState>(&topic, None)
        .expect("a subscription");
    // Woken by the subscription itself, so the figure holds no polling delay.
    let mut poll = Poll::new().expect("a poll");
    poll.registry()
        .register(&mut states, Token(0), Interest::READABLE)
        .expect("the subscription registers");
    let mut events = Events::with_capacity(8);
    let mut latencies_us: Vec<f64> = Vec::new();
    let end = Instant::now() + Duration::from_secs(seconds);
    while Instant::now() < end {
        let _ = poll.poll(&mut events, Some(Duration::from_millis(100)));
        while let Ok(Some((msg, _))) = states.take() {
            let now = rhythm_rt::time::realtime_ns();
            let stamp = msg.header.stamp.to_ns();
            latencies_us.push(now.saturating_sub(stamp) as f64 / 1e3);
        }
    }
    latencies_us.sort_by(f64::total_cmp);
    let at = |q: f64| {
        let i = ((latencies_us.len() as f64 - 1.0) * q).round() as usize;
        latencies_us.get(i).copied().unwrap_or(f64::NAN)
    };
    println!(
        "{} messages; stamp → subscriber µs: p50 {:.0}, p90 {:.0}, p99 {:.0}, max {:.0}",
        latencies_us.len(),
        at(0.5),
        at(0.9),
        at(0.99),
        at(1.0)
    );
}
