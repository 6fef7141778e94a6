//! Trace CSVs: a header and one row of numbers per tick, written atomically on commit.

use crate::atomic::AtomicFile;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

/// Writes a CSV of numbers that appears at its path only when committed.
#[derive(Debug)]
pub struct TraceWriter {
    file: AtomicFile,
    columns: usize,
    line: String,
    rows: usize,
}

impl TraceWriter {
    /// Starts a trace with the given column names.
    pub fn create(path: impl AsRef<Path>, header: &[String]) -> io::Result<Self> {
        let mut file = AtomicFile::create(path)?;
        writeln!(file, "{}", header.join(","))?;
        Ok(Self {
            file,
            columns: header.len(),
            line: String::with_capacity(16 * header.len()),
            rows: 0,
        })
    }

    /// Appends one row; it must have one value per column.
    pub fn row(&mut self, values: &[f64]) -> io::Result<()> {
        assert_eq!(values.len(), self.columns, "one value per trace column");
        self.line.clear();
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            // Shortest representation that parses back to the same double.
            write!(self.line, "{v}").expect("writing to a String cannot fail");
        }
        self.line.push('\n');
        self.rows += 1;
        self.file.write_all(self.line.as_bytes())
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Puts the trace in place.
    pub fn commit(self) -> io::Result<()> {
        self.file.commit()
    }

    /// The file being written, to commit together with others ([`crate::atomic::commit_all`]).
    pub fn into_file(self) -> AtomicFile {
        self.file
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        let mut w = TraceWriter::create(&path, &["t".into(), "y".into()]).unwrap();
        w.row(&[0.01, std::f64::consts::PI]).unwrap();
        w.row(&[0.02, -1e-300]).unwrap();
        assert!(!path.exists());
        w.commit().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "t,y");
        let y: f64 = lines[1].split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(y, std::f64::consts::PI);
        assert_eq!(lines.len(), 3);
    }
}
