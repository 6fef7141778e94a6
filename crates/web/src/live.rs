//! The live view: each tick's record from the daemon's tap turned into what the page draws (the
//! demonstration and y in normalised units, Ω and lock, the right arm's shoulder, elbow and hand
//! from forward kinematics of the measured joints, and the hand of the targets), batched into
//! one message per 50 ms for every page.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError};
use rhythm_daemon::TickRecord;
use rhythm_robot::nalgebra::{Point3, Vector4};
use rhythm_robot::{Arm, RobotModel};
use serde_json::{Value, json};
use tokio::sync::broadcast;

/// How often a batch goes out.
pub const BATCH: Duration = Duration::from_millis(50);

/// The demonstration is drawn while its newest sample is at most this old.
pub const DEMO_AGE_NS: u64 = 500_000_000;

fn rounded(x: f64, digits: i32) -> Value {
    let s = 10f64.powi(digits);
    let r = (x * s).round() / s;
    if r.is_finite() { json!(r) } else { Value::Null }
}

fn point(p: Point3<f64>) -> Value {
    json!([rounded(p.x, 4), rounded(p.y, 4), rounded(p.z, 4)])
}

/// The right arm's joints 0–3 of a joint vector.
fn right_arm(q: &[f64]) -> Option<Vector4<f64>> {
    let q = Vector4::new(*q.first()?, *q.get(1)?, *q.get(2)?, *q.get(3)?);
    q.iter().all(|v| v.is_finite()).then_some(q)
}

/// What the page draws of one tick: `t` (s), `mode`, `omega` and `locked` of clock 0, `demo` and
/// `y` (the first two DOF, normalised; `demo` null without a demonstration or when its newest
/// sample is older than [`DEMO_AGE_NS`]), `arm` (shoulder,
/// elbow, hand of the measured joints, m, torso frame; null before a joint state) and `target`
/// (the hand of the targets sent; null without).
pub fn view(record: &TickRecord, model: &RobotModel) -> Value {
    let n = usize::from(record.n_dof).min(2);
    let arm = model.arm(Arm::Right);
    // The demonstration while it arrives (a replay leaves the last one in the record).
    let fresh = record.input_age_ns <= DEMO_AGE_NS;
    let demo = (record.presence.present() && fresh).then(|| {
        record.demo[..n]
            .iter()
            .map(|&v| rounded(v, 4))
            .collect::<Vec<_>>()
    });
    let measured = record
        .joint_state
        .and_then(|(q, _, _)| right_arm(&q))
        .map(|q| {
            let p = arm.points(&q);
            json!([point(p.shoulder), point(p.elbow), point(p.hand)])
        });
    let target = record
        .targets
        .and_then(|q| right_arm(&q))
        .map(|q| point(arm.hand_position(&q)));
    json!({
        "t": rounded(record.time_ns as f64 * 1e-9, 3),
        "mode": record.mode.as_str(),
        "omega": rounded(record.omega[0], 4),
        "locked": record.n_clocks > 0 && record.locked & 1 == 1,
        "demo": demo,
        "y": record.y[..n].iter().map(|&v| rounded(v, 4)).collect::<Vec<_>>(),
        "arm": measured,
        "target": target,
    })
}

/// Reads the tap until `stop`, and sends every page a `{"type":"live","ticks":[…]}` batch each
/// [`BATCH`] (nothing while no tick came). Runs on its own thread; a page that is behind misses
/// batches (the broadcast drops its oldest), and nobody waits for anyone.
pub fn run(
    tap: Receiver<TickRecord>,
    model: RobotModel,
    out: broadcast::Sender<Arc<str>>,
    stop: Arc<AtomicBool>,
) {
    let mut batch: Vec<Value> = Vec::with_capacity(16);
    let mut sent_at = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        match tap.recv_timeout(BATCH) {
            Ok(record) => batch.push(view(&record, &model)),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if sent_at.elapsed() >= BATCH && !batch.is_empty() {
            let text = json!({ "type": "live", "ticks": batch }).to_string();
            // No page listening is not an error.
            let _ = out.send(Arc::from(text));
            batch.clear();
            sent_at = Instant::now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhythm_daemon::input::Presence;

    #[test]
    fn a_tick_is_drawn_from_forward_kinematics_of_its_joints() {
        let model = RobotModel::hoap2();
        let arm = model.arm(Arm::Right);
        let q = arm.configuration_at_fractions(&Vector4::new(0.3, 0.6, 0.5, 0.4));
        let mut joints = [0.0; rhythm_robot::JOINT_COUNT];
        joints[..4].copy_from_slice(q.as_slice());
        let mut record = TickRecord {
            time_ns: 2_500_000_000,
            mode: rhythm_wire::Mode::Learn,
            n_dof: 2,
            n_clocks: 1,
            presence: Presence::Interpolated,
            demo: [0.0; rhythm_daemon::config::MAX_DOF],
            input_age_ns: 0,
            omega: [5.0; rhythm_daemon::config::MAX_DOF],
            phase: [0.0; rhythm_daemon::config::MAX_DOF],
            locked: 1,
            y: [0.0; rhythm_daemon::config::MAX_DOF],
            ydot: [0.0; rhythm_daemon::config::MAX_DOF],
            measured: [0.0; rhythm_daemon::config::MAX_DOF],
            targets: Some(joints),
            target_velocities: [0.0; rhythm_robot::JOINT_COUNT],
            joint_state: Some((
                joints,
                [0.0; rhythm_robot::JOINT_COUNT],
                [0.0; rhythm_robot::JOINT_COUNT],
            )),
            link: rhythm_daemon::controller::LinkState::Up,
            learner_steps: 1,
            missed: 0,
            lateness_ns: 0,
            period_ns: 0,
            exec_ns: 0,
        };
        record.demo[..2].copy_from_slice(&[0.25, -0.5]);
        record.y[..2].copy_from_slice(&[0.2, -0.4]);
        let v = view(&record, &model);
        assert_eq!(v["t"], 2.5);
        assert_eq!(
            (v["mode"].as_str(), v["locked"].as_bool()),
            (Some("learn"), Some(true))
        );
        assert_eq!(v["demo"], json!([0.25, -0.5]));
        assert_eq!(v["y"], json!([0.2, -0.4]));
        // The hand is the upper arm plus the forearm away from the shoulder at most, and the
        // elbow is the upper arm's length from the shoulder whatever the pose.
        let p = |v: &Value| {
            let a: Vec<f64> = v
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            Point3::new(a[0], a[1], a[2])
        };
        let (s, e, h) = (p(&v["arm"][0]), p(&v["arm"][1]), p(&v["arm"][2]));
        assert!((s - arm.shoulder()).norm() < 1e-4);
        let upper = (arm.elbow_position(&Vector4::zeros()) - arm.shoulder()).norm();
        assert!(((e - s).norm() - upper).abs() < 1e-3, "{v}");
        assert!((h - s).norm() <= arm.reach() + 1e-3);
        assert!((p(&v["target"]) - h).norm() < 1e-3);
        // A demonstration that stopped arriving is not drawn.
        record.input_age_ns = 600_000_000;
        assert!(view(&record, &model)["demo"].is_null());
        // No demonstration, no joint state: nulls, not zeros.
        record.presence = Presence::Stale;
        record.joint_state = None;
        record.targets = None;
        let v = view(&record, &model);
        assert!(v["demo"].is_null() && v["arm"].is_null() && v["target"].is_null());
    }
}
