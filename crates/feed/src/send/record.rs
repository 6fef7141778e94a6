//! What a feed sent, as a demonstration CSV (`rhythm feed mouse --csv FILE`): one row per sent
//! sample, `t` the device time in seconds since the first one, for `rhythm learn` and
//! `rhythm plot`. The file appears whole when the feed ends, or not at all.
//!
//! A CSV has no way to say "no reading": a sample with an invalid channel (a Wii Remote's IR
//! point out of sight) is not written, and is counted.

use rhythm_io::TraceWriter;
use rhythm_wire::{InputSample, MAX_CHANNELS};
use std::io;
use std::path::Path;

/// A demonstration CSV being written from sent samples.
#[derive(Debug)]
pub struct CsvRecorder {
    trace: TraceWriter,
    channels: usize,
    first_ns: Option<u64>,
    skipped: u64,
    error: Option<io::Error>,
}

/// What a recording holds once committed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recorded {
    /// Rows written.
    pub rows: u64,
    /// Samples not written because a channel was invalid.
    pub skipped: u64,
}

impl CsvRecorder {
    /// Starts the CSV at `path` with a column per channel, named `names`.
    pub fn create(path: &Path, names: &[&str]) -> io::Result<Self> {
        assert!(names.len() <= MAX_CHANNELS, "at most 8 channels");
        let header: Vec<String> = std::iter::once("t")
            .chain(names.iter().copied())
            .map(String::from)
            .collect();
        Ok(Self {
            trace: TraceWriter::create(path, &header)?,
            channels: names.len(),
            first_ns: None,
            skipped: 0,
            error: None,
        })
    }

    /// Appends one sent sample (a write error is kept for [`CsvRecorder::commit`]).
    pub fn record(&mut self, sample: &InputSample) {
        let all = if self.channels == 8 {
            u8::MAX
        } else {
            (1u8 << self.channels) - 1
        };
        if usize::from(sample.channel_count) != self.channels || sample.valid_mask & all != all {
            self.skipped += 1;
            return;
        }
        if self.error.is_some() {
            return;
        }
        let first = *self.first_ns.get_or_insert(sample.time_ns);
        let mut row = [0.0; 1 + MAX_CHANNELS];
        row[0] = sample.time_ns.saturating_sub(first) as f64 / 1e9;
        row[1..=self.channels].copy_from_slice(&sample.channels[..self.channels]);
        if let Err(e) = self.trace.row(&row[..=self.channels]) {
            self.error = Some(e);
        }
    }

    /// Puts the CSV in place; refused (and nothing written) with fewer than two rows.
    pub fn commit(self) -> io::Result<Recorded> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let rows = self.trace.rows() as u64;
        if rows < 2 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "{rows} samples with every channel valid: a demonstration needs at least \
                     two; nothing written ({} samples with an invalid channel)",
                    self.skipped
                ),
            ));
        }
        self.trace.commit()?;
        Ok(Recorded {
            rows,
            skipped: self.skipped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sent_samples_become_a_demonstration_and_invalid_ones_are_counted() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec.csv");
        let mut r = CsvRecorder::create(&path, &["x", "y"]).unwrap();
        let t0 = 1_700_000_000_000_000_000u64;
        for k in 0..5u64 {
            let mut s =
                InputSample::new(1, k + 1, t0 + k * 10_000_000, &[k as f64, -(k as f64)]).unwrap();
            if k == 2 {
                s.valid_mask = 0b01;
            }
            r.record(&s);
        }
        assert!(!path.exists());
        assert_eq!(
            r.commit().unwrap(),
            Recorded {
                rows: 4,
                skipped: 1
            }
        );
        let demo = rhythm_io::Demo::read(&path).unwrap();
        assert_eq!(demo.names, ["x", "y"]);
        assert_eq!(demo.t, [0.0, 0.01, 0.03, 0.04]);
        assert_eq!(demo.rows[2], [3.0, -3.0]);
    }

    #[test]
    fn fewer_than_two_rows_write_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec.csv");
        let mut r = CsvRecorder::create(&path, &["x"]).unwrap();
        r.record(&InputSample::new(1, 1, 5, &[1.0]).unwrap());
        assert!(r.commit().is_err());
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
    }
}
