//! The recorder: every tick the loop offers, written to an MCAP file off the real-time path, as
//! JSON messages on JSON-schema channels (which Foxglove opens and plots as they are).
//!
//! Topics, one message per tick each, timestamped with the tick's grid time on the wall clock:
//!
//! | topic | fields |
//! |---|---|
//! | `/rhythm/input` | `demo` (normalised, per DOF), `presence`, `age_ms` |
//! | `/rhythm/learner` | `mode`, `omega`, `phase`, `locked` (per clock), `y`, `ydot`, `measured` (ỹ) (per DOF) |
//! | `/rhythm/targets` | `positions`, `velocities` (rad, rad/s, 8 joints), `sent` |
//! | `/rhythm/joint_state` | `positions`, `velocities`, `link` |
//! | `/rhythm/loop` | `period_us`, `lateness_us`, `exec_us`, `missed`, `learner_steps` |
//!
//! The loop never waits for the recorder: it offers ticks with `try_send` on a bounded channel
//! and counts the ones a full channel refuses. The file is complete (summary and index written)
//! when the loop's sender is dropped, at shutdown.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crossbeam_channel::Receiver;
use serde_json::{Value, json};

use crate::controller::TickRecord;

/// Why a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("{path}: MCAP: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: mcap::McapError,
    },
}

const TOPICS: [(&str, &str); 5] = [
    ("/rhythm/input", "rhythm.Input"),
    ("/rhythm/learner", "rhythm.Learner"),
    ("/rhythm/targets", "rhythm.Targets"),
    ("/rhythm/joint_state", "rhythm.JointState"),
    ("/rhythm/loop", "rhythm.Loop"),
];

fn numbers() -> Value {
    json!({"type": "array", "items": {"type": ["number", "null"]}})
}

fn schema(topic: usize) -> Value {
    let props = match topic {
        0 => {
            json!({"demo": numbers(), "presence": {"type": "string"}, "age_ms": {"type": ["number", "null"]}})
        }
        1 => json!({
            "mode": {"type": "string"}, "omega": numbers(), "phase": numbers(),
            "locked": {"type": "array", "items": {"type": "boolean"}},
            "y": numbers(), "ydot": numbers(), "measured": numbers(),
        }),
        2 => json!({"positions": numbers(), "velocities": numbers(), "sent": {"type": "boolean"}}),
        3 => json!({"positions": numbers(), "velocities": numbers(), "link": {"type": "string"}}),
        _ => json!({
            "period_us": {"type": "number"}, "lateness_us": {"type": "number"},
            "exec_us": {"type": "number"}, "missed": {"type": "integer"},
            "learner_steps": {"type": "integer"},
        }),
    };
    json!({"type": "object", "properties": props})
}

fn finite(v: &[f64]) -> Vec<Value> {
    v.iter()
        .map(|&x| if x.is_finite() { json!(x) } else { Value::Null })
        .collect()
}

fn messages(r: &TickRecord) -> [Value; 5] {
    let (n, c) = (usize::from(r.n_dof), usize::from(r.n_clocks));
    let age = if r.input_age_ns == u64::MAX {
        Value::Null
    } else {
        json!(r.input_age_ns as f64 / 1e6)
    };
    let (q, qd) = r
        .joint_state
        .map_or((Vec::new(), Vec::new()), |(p, v)| (finite(&p), finite(&v)));
    [
        json!({"demo": finite(&r.demo[..n]), "presence": r.presence.as_str(), "age_ms": age}),
        json!({
            "mode": r.mode.as_str(), "omega": finite(&r.omega[..c]), "phase": finite(&r.phase[..c]),
            "locked": (0..c).map(|i| r.locked >> i & 1 == 1).collect::<Vec<_>>(),
            "y": finite(&r.y[..n]), "ydot": finite(&r.ydot[..n]), "measured": finite(&r.measured[..n]),
        }),
        json!({
            "positions": r.targets.map_or(Vec::new(), |t| finite(&t)),
            "velocities": finite(&r.target_velocities), "sent": r.targets.is_some(),
        }),
        json!({"positions": q, "velocities": qd, "link": r.link.as_str()}),
        json!({
            "period_us": r.period_ns as f64 / 1e3, "lateness_us": r.lateness_ns as f64 / 1e3,
            "exec_us": r.exec_ns as f64 / 1e3, "missed": r.missed, "learner_steps": r.learner_steps,
        }),
    ]
}

/// Writes the ticks from `ticks` to `path` until the sender is dropped; returns the number of
/// ticks written. `monotonic_at` and `wall_at` are one reading of both clocks, to timestamp the
/// messages on the wall clock.
pub fn record(
    path: &Path,
    ticks: Receiver<TickRecord>,
    monotonic_at: u64,
    wall_at: u64,
) -> Result<u64, RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mc = |source| RecordError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(io)?;
    let mut writer = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(mc)?;
    let mut channels = [0u16; 5];
    for (i, (topic, name)) in TOPICS.iter().enumerate() {
        let schema = writer
            .add_schema(name, "jsonschema", schema(i).to_string().as_bytes())
            .map_err(mc)?;
        channels[i] = writer
            .add_channel(schema, topic, "json", &BTreeMap::new())
            .map_err(mc)?;
    }
    let mut written = 0u64;
    for tick in ticks.iter() {
        let time = tick
            .time_ns
            .wrapping_sub(monotonic_at)
            .wrapping_add(wall_at);
        for (i, message) in messages(&tick).iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: channels[i],
                sequence: written as u32,
                log_time: time,
                publish_time: time,
            };
            writer
                .write_to_known_channel(&header, message.to_string().as_bytes())
                .map_err(mc)?;
        }
        written += 1;
    }
    writer.finish().map_err(mc)?;
    Ok(written)
}

/// One tick read back from a recording (the fields the analyses use).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recorded {
    /// Wall-clock time of the tick (ns since the UNIX epoch).
    pub time_ns: u64,
    /// Mode word.
    pub mode: String,
    /// Ω per clock.
    pub omega: Vec<f64>,
    /// y per DOF.
    pub y: Vec<f64>,
    /// ỹ per DOF (NaN without a joint state).
    pub measured: Vec<f64>,
    /// The targets sent, if any.
    pub targets: Option<Vec<f64>>,
    /// Their velocities.
    pub target_velocities: Vec<f64>,
    /// Measured joint positions, if any.
    pub joint_positions: Option<Vec<f64>>,
    /// Deadlines skipped before the tick.
    pub missed: u64,
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

/// Reads a recording back, one [`Recorded`] per tick, in order.
pub fn read(path: &Path) -> Result<Vec<Recorded>, RecordError> {
    let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mc = |source| RecordError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let mut ticks: Vec<Recorded> = Vec::new();
    for message in mcap::MessageStream::new(&bytes).map_err(mc)? {
        let message = message.map_err(mc)?;
        let index = message.sequence as usize;
        if ticks.len() <= index {
            ticks.resize(index + 1, Recorded::default());
        }
        let tick = &mut ticks[index];
        tick.time_ns = message.log_time;
        let Ok(v) = serde_json::from_slice::<Value>(&message.data) else {
            continue;
        };
        match message.channel.topic.as_str() {
            "/rhythm/learner" => {
                tick.mode = v["mode"].as_str().unwrap_or_default().to_owned();
                tick.omega = floats(&v["omega"]);
                tick.y = floats(&v["y"]);
                tick.measured = floats(&v["measured"]);
            }
            "/rhythm/targets" => {
                if v["sent"].as_bool() == Some(true) {
                    tick.targets = Some(floats(&v["positions"]));
                }
                tick.target_velocities = floats(&v["velocities"]);
            }
            "/rhythm/joint_state" => {
                let q = floats(&v["positions"]);
                tick.joint_positions = (!q.is_empty()).then_some(q);
            }
            "/rhythm/loop" => tick.missed = v["missed"].as_u64().unwrap_or(0),
            _ => {}
        }
    }
    Ok(ticks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_reads_back_with_its_schemas() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        let (tx, rx) = crossbeam_channel::bounded(16);
        for k in 0..3u64 {
            let mut r = TickRecord {
                time_ns: 1_000 + k * 10_000_000,
                n_dof: 2,
                n_clocks: 2,
                ..TickRecord::default()
            };
            r.y[0] = k as f64;
            r.targets = Some([0.25; 8]);
            tx.send(r).unwrap();
        }
        drop(tx);
        assert_eq!(record(&path, rx, 0, 5_000).unwrap(), 3);
        let bytes = std::fs::read(&path).unwrap();
        let mut count = 0;
        let mut last_y = None;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert_eq!(m.channel.message_encoding, "json");
            let schema = m.channel.schema.as_ref().unwrap();
            assert_eq!(schema.encoding, "jsonschema");
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            if m.channel.topic == "/rhythm/learner" {
                last_y = v["y"][0].as_f64();
                assert_eq!(v["measured"][0], Value::Null);
            }
            if m.channel.topic == "/rhythm/targets" {
                assert_eq!(v["positions"].as_array().unwrap().len(), 8);
            }
            count += 1;
        }
        assert_eq!(count, 15);
        assert_eq!(last_y, Some(2.0));
        let ticks = read(&path).unwrap();
        assert_eq!(ticks.len(), 3);
        assert_eq!(ticks[2].y[0], 2.0);
        assert_eq!(ticks[1].targets.as_deref(), Some(&[0.25; 8][..]));
        assert_eq!(ticks[0].time_ns, 1_000 + 5_000);
        assert!(ticks[0].measured[0].is_nan() && ticks[0].joint_positions.is_none());
    }
}
