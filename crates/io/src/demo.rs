//! Demonstration CSVs: `t,<dof>,<dof>,...`, t in seconds and strictly increasing, any sample rate;
//! parsing with errors at file:line:column, and linear resampling onto the learner's tick.

use std::fmt;
use std::path::{Path, PathBuf};

/// A recorded demonstration: one row per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Names of the DOF, from the header (without `t`).
    pub names: Vec<String>,
    /// Sample times, s, strictly increasing.
    pub t: Vec<f64>,
    /// One row per sample, one value per DOF.
    pub rows: Vec<Vec<f64>>,
}

/// Why a file is not a demonstration; the location is 1-based.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct DemoError {
    /// The file.
    pub path: PathBuf,
    /// The line, if the problem is on one.
    pub line: Option<usize>,
    /// The column (1-based field number), if the problem is in one.
    pub column: Option<usize>,
    /// What was wrong.
    pub message: String,
}

impl fmt::Display for DemoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        write!(f, ": {}", self.message)
    }
}

/// Whether a header name can be a DOF name (it becomes part of trace column names).
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}

impl Demo {
    /// Reads and validates a demonstration file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, DemoError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| DemoError {
            path: path.to_path_buf(),
            line: None,
            column: None,
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates the text of a demonstration; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, DemoError> {
        let err = |line: Option<usize>, column: Option<usize>, message: String| DemoError {
            path: path.to_path_buf(),
            line,
            column,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
        let (header_line, header) = lines
            .by_ref()
            .find(|(_, l)| !l.trim().is_empty())
            .ok_or_else(|| {
                err(
                    None,
                    None,
                    "empty file: expected a header `t,<dof>,...`".into(),
                )
            })?;
        let fields: Vec<&str> = header.split(',').map(str::trim).collect();
        if fields[0] != "t" {
            return Err(err(
                Some(header_line),
                Some(1),
                format!("the first column must be `t`, found `{}`", fields[0]),
            ));
        }
        if fields.len() < 2 {
            return Err(err(
                Some(header_line),
                None,
                "no DOF columns after `t`".into(),
            ));
        }
        let mut names: Vec<String> = Vec::with_capacity(fields.len() - 1);
        for (k, name) in fields.iter().enumerate().skip(1) {
            if !valid_name(name) {
                return Err(err(
                    Some(header_line),
                    Some(k + 1),
                    format!(
                        "`{name}` is not a DOF name (letters, digits, `_`, `-`, `.`; at most 64)"
                    ),
                ));
            }
            if names.iter().any(|n| n == name) {
                return Err(err(
                    Some(header_line),
                    Some(k + 1),
                    format!("DOF `{name}` appears twice"),
                ));
            }
            names.push((*name).to_string());
        }
        let mut t = Vec::new();
        let mut rows = Vec::new();
        for (line, l) in lines {
            if l.trim().is_empty() {
                continue;
            }
            let values: Vec<&str> = l.split(',').map(str::trim).collect();
            if values.len() != fields.len() {
                return Err(err(
                    Some(line),
                    None,
                    format!(
                        "{} values, but the header has {} columns",
                        values.len(),
                        fields.len()
                    ),
                ));
            }
            let mut row = Vec::with_capacity(names.len());
            for (k, v) in values.iter().enumerate() {
                let column_name = fields[k];
                let x: f64 = if v.is_empty() {
                    return Err(err(
                        Some(line),
                        Some(k + 1),
                        format!("missing value for `{column_name}`"),
                    ));
                } else {
                    v.parse().map_err(|_| {
                        err(
                            Some(line),
                            Some(k + 1),
                            format!("`{v}` is not a number (column `{column_name}`)"),
                        )
                    })?
                };
                if !x.is_finite() {
                    return Err(err(
                        Some(line),
                        Some(k + 1),
                        format!("`{v}` is not a finite number (column `{column_name}`)"),
                    ));
                }
                if k == 0 {
                    if let Some(&prev) = t.last()
                        && x <= prev
                    {
                        return Err(err(
                            Some(line),
                            Some(1),
                            format!("t = {x} does not increase (previous row: {prev})"),
                        ));
                    }
                    t.push(x);
                } else {
                    row.push(x);
                }
            }
            rows.push(row);
        }
        if rows.len() < 2 {
            return Err(err(
                None,
                None,
                format!("{} data rows: at least two are needed", rows.len()),
            ));
        }
        Ok(Self { names, t, rows })
    }

    /// Number of DOF.
    pub fn n_dof(&self) -> usize {
        self.names.len()
    }

    /// Duration from the first to the last sample, s.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1] - self.t[0]
    }

    /// Number of learner ticks at `dt` covering the demonstration: t₀ + k·dt ≤ t_last.
    pub fn ticks(&self, dt: f64) -> usize {
        (self.duration() / dt + 1e-9).floor() as usize + 1
    }

    /// The samples linearly interpolated at the ticks t₀ + k·dt, k = 0..[`Demo::ticks`].
    pub fn resample(&self, dt: f64) -> Resampled<'_> {
        Resampled {
            demo: self,
            dt,
            k: 0,
            segment: 0,
            ticks: self.ticks(dt),
        }
    }
}

/// An iterator over a demonstration resampled onto ticks: (t, one value per DOF).
#[derive(Debug, Clone)]
pub struct Resampled<'a> {
    demo: &'a Demo,
    dt: f64,
    k: usize,
    segment: usize,
    ticks: usize,
}

impl Iterator for Resampled<'_> {
    type Item = (f64, Vec<f64>);

    fn next(&mut self) -> Option<Self::Item> {
        if self.k >= self.ticks {
            return None;
        }
        let d = self.demo;
        let t = d.t[0] + self.k as f64 * self.dt;
        self.k += 1;
        while self.segment + 2 < d.t.len() && d.t[self.segment + 1] <= t {
            self.segment += 1;
        }
        let (t0, t1) = (d.t[self.segment], d.t[self.segment + 1]);
        let a = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let (r0, r1) = (&d.rows[self.segment], &d.rows[self.segment + 1]);
        Some((
            t,
            r0.iter()
                .zip(r1)
                .map(|(y0, y1)| y0 + a * (y1 - y0))
                .collect(),
        ))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.ticks - self.k;
        (left, Some(left))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Demo, DemoError> {
        Demo::parse(text, Path::new("demo.csv"))
    }

    #[test]
    fn parses_and_resamples_linearly() {
        let d = parse("t,x,y\n0,0,10\n0.1,1,10\n0.3,3,-10\n").unwrap();
        assert_eq!(d.names, ["x", "y"]);
        let s: Vec<(f64, Vec<f64>)> = d.resample(0.05).collect();
        assert_eq!(s.len(), 7);
        assert!((s[1].1[0] - 0.5).abs() < 1e-12);
        assert!((s[3].1[0] - 1.5).abs() < 1e-12 && (s[3].1[1] - 5.0).abs() < 1e-12);
        assert!((s[6].0 - 0.3).abs() < 1e-12 && (s[6].1[1] + 10.0).abs() < 1e-12);
    }

    #[test]
    fn every_bad_input_names_file_line_and_column() {
        let cases = [
            ("t,x\n0,1\n0.1,abc\n", "demo.csv:3:2:", "not a number"),
            ("t,x\n0,1\n0.1,NaN\n", "demo.csv:3:2:", "not a finite"),
            ("t,x\n0,1\n0.1,inf\n", "demo.csv:3:2:", "not a finite"),
            ("t,x\n0,1\n0.1,\n", "demo.csv:3:2:", "missing value"),
            ("t,x\n0,1\n0.1\n", "demo.csv:3:", "1 values"),
            ("t,x\n0,1\n0,2\n", "demo.csv:3:1:", "does not increase"),
            ("t,x\n0.2,1\n0.1,2\n", "demo.csv:3:1:", "does not increase"),
            ("t,x\n0,1\n", "demo.csv:", "at least two"),
            ("time,x\n0,1\n1,2\n", "demo.csv:1:1:", "must be `t`"),
            ("t,x,x\n0,1,1\n1,2,2\n", "demo.csv:1:3:", "twice"),
            ("t,x y\n0,1\n1,2\n", "demo.csv:1:2:", "not a DOF name"),
            ("", "demo.csv:", "empty file"),
        ];
        for (text, location, message) in cases {
            let e = parse(text).unwrap_err().to_string();
            assert!(
                e.starts_with(location) && e.contains(message),
                "{text:?}: {e}"
            );
        }
    }

    #[test]
    fn blank_lines_and_crlf_are_accepted() {
        let d = parse("t,x\r\n\r\n0,1\r\n1,2\r\n\r\n").unwrap();
        assert_eq!(d.rows, vec![vec![1.0], vec![2.0]]);
    }
}
