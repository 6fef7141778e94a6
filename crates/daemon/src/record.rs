//! The recorder: every tick the loop offers, turned into the messages of [`crate::channels`] off
//! the real-time path, written to an MCAP file (zstd chunks by default, lz4 or none by
//! `[daemon.record] compression`) and sent to the live Foxglove server ([`crate::live`]).
//!
//! The file carries the URDF twice, as the attachment `hoap2.urdf` and as the first message on
//! `/robot_description`, and a metadata record `rhythm` with the DOF and joint names. The loop
//! never waits for the recorder: it offers ticks with `try_send` on a bounded channel and counts
//! the ones a full channel refuses. The file is complete (summary and index written) when the
//! loop's sender is dropped, at shutdown; the count returned is the ticks it holds.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crossbeam_channel::Receiver;

use crate::channels::{Channels, index};
use crate::config::Compression;
use crate::controller::TickRecord;
use crate::live::Live;

/// Why a recording failed, written or read back (one error for both: the file, the MCAP
/// layer, or a message).
pub use rhythm_io::recording::RecordingError as RecordError;

/// Where the ticks go: a file, the live server, or both.
#[derive(Debug, Default)]
pub struct Sinks {
    /// The MCAP file and its chunk compression.
    pub file: Option<(PathBuf, Compression)>,
    /// The live Foxglove server.
    pub live: Option<Live>,
}

/// Ticks between two `/robot_description` messages on the live server (a client that connects
/// later gets the URDF within a second).
const LIVE_DESCRIPTION_EVERY: u64 = 100;

struct McapFile {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: Vec<u16>,
}

impl McapFile {
    fn create(
        path: &Path,
        compression: Compression,
        channels: &Channels,
    ) -> Result<Self, RecordError> {
        let mc = |source| RecordError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut writer = mcap::WriteOptions::new()
            .compression(match compression {
                Compression::Zstd => Some(mcap::Compression::Zstd),
                Compression::Lz4 => Some(mcap::Compression::Lz4),
                Compression::None => None,
            })
            .profile("")
            .create(BufWriter::new(file))
            .map_err(mc)?;
        let mut ids = Vec::with_capacity(channels.list().len());
        for c in channels.list() {
            let schema = writer
                .add_schema(c.schema_name, "jsonschema", c.schema.as_bytes())
                .map_err(mc)?;
            ids.push(
                writer
                    .add_channel(schema, c.topic, "json", &BTreeMap::new())
                    .map_err(mc)?,
            );
        }
        let names = BTreeMap::from([
            ("dof_names".to_owned(), channels.dofs().join(",")),
            (
                "joint_names".to_owned(),
                rhythm_robot::JOINT_NAMES.join(","),
            ),
        ]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "rhythm".into(),
                metadata: names,
            })
            .map_err(mc)?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            channels: ids,
        })
    }

    fn write(
        &mut self,
        channel: usize,
        sequence: u32,
        time: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[channel],
            sequence,
            log_time: time,
            publish_time: time,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|source| RecordError::Mcap {
                path: self.path.clone(),
                source,
            })
    }

    fn finish(mut self, urdf: &str, time: u64) -> Result<(), RecordError> {
        let mc = |source| RecordError::Mcap {
            path: self.path.clone(),
            source,
        };
        let attachment = mcap::Attachment {
            log_time: time,
            create_time: time,
            name: "hoap2.urdf".into(),
            media_type: "application/xml".into(),
            data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
        };
        self.writer.attach(&attachment).map_err(mc)?;
        self.writer.finish().map_err(mc)?;
        Ok(())
    }
}

/// Writes the ticks from `ticks` to `sinks` until the sender is dropped; returns the number of
/// ticks written to the file (or served, without one). `monotonic_at` and `wall_at` are one
/// reading of both clocks, to timestamp the messages on the wall clock.
pub fn record(
    channels: &Channels,
    sinks: Sinks,
    ticks: Receiver<TickRecord>,
    monotonic_at: u64,
    wall_at: u64,
) -> Result<u64, RecordError> {
    let mut file = match &sinks.file {
        Some((path, compression)) => Some(McapFile::create(path, *compression, channels)?),
        None => None,
    };
    let live = sinks.live;
    let description = channels.robot_description();
    let mut written = 0u64;
    let mut first_time = None;
    for tick in ticks.iter() {
        let time = tick
            .time_ns
            .wrapping_sub(monotonic_at)
            .wrapping_add(wall_at);
        let sequence = written as u32;
        if first_time.is_none() {
            first_time = Some(time);
            if let Some(f) = file.as_mut() {
                f.write(index::ROBOT_DESCRIPTION, sequence, time, &description)?;
            }
        }
        let messages = channels.tick(&tick, time);
        if let Some(f) = file.as_mut() {
            for (i, data) in &messages {
                f.write(*i, sequence, time, data)?;
            }
        }
        if let Some(live) = &live {
            if written.is_multiple_of(LIVE_DESCRIPTION_EVERY) {
                live.log(index::ROBOT_DESCRIPTION, &description, time);
            }
            for (i, data) in &messages {
                live.log(*i, data, time);
            }
        }
        written += 1;
    }
    if let Some(f) = file {
        f.finish(channels.urdf(), first_time.unwrap_or(wall_at))?;
    }
    Ok(written)
}

pub use rhythm_io::recording::{Recorded, parse};

/// Reads a recording back, one [`Recorded`] per tick, in order.
pub fn read(path: &Path) -> Result<Vec<Recorded>, RecordError> {
    rhythm_io::recording::read(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhythm_robot::RobotModel;
    use serde_json::Value;

    fn channels() -> Channels {
        Channels::new(vec!["x".into(), "y".into()], RobotModel::hoap2())
    }

    fn ticks(n: u64) -> Receiver<TickRecord> {
        let (tx, rx) = crossbeam_channel::bounded(16);
        for k in 0..n {
            let mut r = TickRecord {
                time_ns: 1_000 + k * 10_000_000,
                n_dof: 2,
                n_clocks: 2,
                ..TickRecord::default()
            };
            r.y[0] = k as f64;
            r.targets = Some([0.25; 8]);
            if k > 0 {
                r.joint_state = Some(([0.1; 8], [0.0; 8], [0.5; 8]));
            }
            tx.send(r).unwrap();
        }
        rx
    }

    #[test]
    fn a_recording_reads_back_with_its_schemas_names_and_urdf() {
        for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("r.mcap");
            let sinks = Sinks {
                file: Some((path.clone(), compression)),
                live: None,
            };
            assert_eq!(record(&channels(), sinks, ticks(3), 0, 5_000).unwrap(), 3);
            let bytes = std::fs::read(&path).unwrap();
            let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
            let chunk = &summary.chunk_indexes[0];
            let expected = match compression {
                Compression::Zstd => "zstd",
                Compression::Lz4 => "lz4",
                Compression::None => "",
            };
            assert_eq!(chunk.compression, expected);
            let mut count = BTreeMap::new();
            let mut last_y = None;
            for m in mcap::MessageStream::new(&bytes).unwrap() {
                let m = m.unwrap();
                assert_eq!(m.channel.message_encoding, "json");
                let schema = m.channel.schema.as_ref().unwrap();
                assert_eq!(schema.encoding, "jsonschema");
                let v: Value = serde_json::from_slice(&m.data).unwrap();
                match m.channel.topic.as_str() {
                    "/rhythm/learner" => {
                        last_y = v["y"][0].as_f64();
                        assert_eq!(v["measured"][0], Value::Null);
                        assert_eq!(v["dof"], serde_json::json!(["x", "y"]));
                    }
                    "/rhythm/joint_states" => {
                        assert_eq!(schema.name, "sensor_msgs/msg/JointState");
                        assert_eq!(v["name"][7], "left_elbow");
                        if m.sequence > 0 {
                            assert_eq!(v["effort"][3], 0.5);
                        }
                    }
                    "/robot_description" => {
                        assert!(
                            v["data"]
                                .as_str()
                                .unwrap()
                                .contains("<robot name=\"HOAP-2\">")
                        );
                    }
                    _ => {}
                }
                *count.entry(m.channel.topic.clone()).or_insert(0) += 1;
            }
            assert_eq!(count["/rhythm/learner"], 3);
            assert_eq!(count["/rhythm/joint_commands"], 3);
            assert_eq!(
                count["/tf"], 2,
                "no transforms before the first joint state"
            );
            assert_eq!(count["/robot_description"], 1);
            assert_eq!(last_y, Some(2.0));
            let attachments = &summary.attachment_indexes;
            assert_eq!(attachments.len(), 1);
            assert_eq!(attachments[0].name, "hoap2.urdf");
            let ticks = read(&path).unwrap();
            assert_eq!(ticks.len(), 3);
            assert_eq!(ticks[2].y[0], 2.0);
            assert_eq!(ticks[1].targets.as_deref(), Some(&[0.25; 8][..]));
            assert_eq!(ticks[0].time_ns, 1_000 + 5_000);
            assert!(ticks[0].measured[0].is_nan() && ticks[0].joint_positions.is_none());
            assert_eq!(ticks[1].joint_positions.as_deref(), Some(&[0.1; 8][..]));
        }
    }
}
