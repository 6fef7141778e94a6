//! Demonstration CSVs: `t,<dof>,<dof>,...`, t in seconds and never decreasing, any sample rate;
//! parsing with errors at file:line:column, and linear resampling onto the learner's tick.
//!
//! Real loggers stamp samples in bursts, so a time stamp may repeat: the rows of one stamp are
//! spread evenly over the interval up to the next stamp (after the last stamp, at the mean
//! interval of the rows before it), and counted in [`Demo::repeated`]. A stamp smaller than the
//! one before is an error naming its line. A UTF-8 byte-order mark before the header is ignored.

use crate::clip::clip;
use std::fmt;
use std::path::{Path, PathBuf};

/// A recorded demonstration: one row per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Names of the DOF, from the header (without `t`).
    pub names: Vec<String>,
    /// Sample times, s, strictly increasing (repeated stamps already spread).
    pub t: Vec<f64>,
    /// One row per sample, one value per DOF.
    pub rows: Vec<Vec<f64>>,
    /// Rows whose time stamp repeated the previous row's, and which were given a time by
    /// spreading their stamp's rows evenly to the next stamp.
    pub repeated: usize,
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
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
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
                format!("the first column must be `t`, found `{}`", clip(fields[0])),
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
                        "`{}` is not a DOF name (letters, digits, `_`, `-`, `.`; at most 64)",
                        clip(name)
                    ),
                ));
            }
            if names.iter().any(|n| n == name) {
                return Err(err(
                    Some(header_line),
                    Some(k + 1),
                    format!("DOF `{}` appears twice", clip(name)),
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
                            format!("`{}` is not a number (column `{column_name}`)", clip(v)),
                        )
                    })?
                };
                if !x.is_finite() {
                    return Err(err(
                        Some(line),
                        Some(k + 1),
                        format!(
                            "`{}` is not a finite number (column `{column_name}`)",
                            clip(v)
                        ),
                    ));
                }
                if k == 0 {
                    if let Some(&prev) = t.last()
                        && x < prev
                    {
                        return Err(err(
                            Some(line),
                            Some(1),
                            format!(
                                "t = {x} decreases (previous row: {prev}); time stamps may \
                                 repeat but never go back"
                            ),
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
        let repeated = spread_repeated(&mut t).map_err(|m| err(None, None, m))?;
        Ok(Self {
            names,
            t,
            rows,
            repeated,
        })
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

/// Gives the rows of a repeated stamp times spread evenly up to the next stamp (after the last
/// stamp, at the mean interval of the rows before it); `t` never decreases on entry and strictly
/// increases on return. Returns the number of rows re-timed.
fn spread_repeated(t: &mut [f64]) -> Result<usize, String> {
    let mut repeated = 0;
    let mut i = 0;
    while i < t.len() {
        let stamp = t[i];
        let mut j = i + 1;
        while j < t.len() && t[j] == stamp {
            j += 1;
        }
        let k = j - i;
        if k > 1 {
            let step = if j < t.len() {
                (t[j] - stamp) / k as f64
            } else if i > 0 {
                (stamp - t[0]) / i as f64
            } else {
                return Err(format!("every row has the time stamp t = {stamp}"));
            };
            for m in 1..k {
                t[i + m] = stamp + m as f64 * step;
            }
            repeated += k - 1;
        }
        i = j;
    }
    if let Some(w) = t.windows(2).find(|w| w[1] <= w[0]) {
        return Err(format!(
            "time stamps {} and {} are too close to spread the rows between them",
            w[0], w[1]
        ));
    }
    Ok(repeated)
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
            (
                "t,x\n0,1\n0,2\n",
                "demo.csv:",
                "every row has the time stamp",
            ),
            ("t,x\n0.2,1\n0.1,2\n", "demo.csv:3:1:", "decreases"),
            ("t,x\n0,1\n1,1\n1,2\n0.5,3\n", "demo.csv:5:1:", "decreases"),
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

    /// A signal with harmonics, as an exact function of time.
    fn f(t: f64) -> f64 {
        use std::f64::consts::TAU;
        (TAU * 1.3 * t).sin() + 0.4 * (TAU * 2.6 * t + 0.7).cos()
    }

    fn csv(rows: impl Iterator<Item = (f64, f64)>) -> String {
        let mut text = String::from("t,x\n");
        for (stamp, value) in rows {
            text.push_str(&format!("{stamp},{value}\n"));
        }
        text
    }

    #[test]
    fn bursts_of_repeated_stamps_are_spread_to_the_next_stamp() {
        // Sampled every 10 ms; a third of the rows carry the previous row's stamp.
        let n = 600;
        let stamp = |k: usize| if k % 3 == 1 { k - 1 } else { k } as f64 * 0.01;
        let d = parse(&csv((0..n).map(|k| (stamp(k), f(k as f64 * 0.01))))).unwrap();
        assert_eq!(d.repeated, n / 3);
        for (k, t) in d.t.iter().enumerate() {
            assert!((t - k as f64 * 0.01).abs() < 1e-12, "row {k}: t = {t}");
        }
        let worst = d
            .resample(0.01)
            .map(|(t, y)| (y[0] - f(t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "worst error {worst}");
    }

    #[test]
    fn a_coarse_logger_clock_is_spread_within_its_resolution() {
        // Sampled every 10 ms, stamped by a 16 ms clock: runs of one or two rows per stamp.
        let n = 1000;
        let true_t = |k: usize| k as f64 * 0.01;
        let stamp = |k: usize| (true_t(k) / 0.016).floor() * 0.016;
        let d = parse(&csv((0..n).map(|k| (stamp(k), f(true_t(k)))))).unwrap();
        assert!(d.repeated > n / 5, "{} repeated", d.repeated);
        // Every row is re-timed within the clock's resolution of when it was sampled, and the
        // resampled signal is within that much time of the exact function (|f'| < 14 /s).
        for (k, t) in d.t.iter().enumerate().take(n - 2) {
            assert!((t - true_t(k)).abs() <= 0.016, "row {k}: {t}");
        }
        let slope = std::f64::consts::TAU * (1.3 + 0.4 * 2.6);
        let worst = d
            .resample(0.01)
            .filter(|(t, _)| *t < true_t(n - 3))
            .map(|(t, y)| (y[0] - f(t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < slope * 0.016, "worst error {worst}");
        // Without spreading (one row per stamp) the rows would be refused; with it the learner
        // sees the whole signal.
        assert_eq!(d.rows.len(), n);
    }

    #[test]
    fn a_repeated_last_stamp_takes_the_mean_interval() {
        let d = parse("t,x\n0,0\n0.1,1\n0.2,2\n0.2,3\n0.2,4\n").unwrap();
        assert_eq!(d.repeated, 2);
        let want = [0.0, 0.1, 0.2, 0.3, 0.4];
        for (t, w) in d.t.iter().zip(want) {
            assert!((t - w).abs() < 1e-12, "{:?}", d.t);
        }
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_header() {
        let d = parse("\u{feff}t,x\r\n0,1\r\n1,2\r\n").unwrap();
        assert_eq!(d.names, ["x"]);
    }

    #[test]
    fn a_huge_bad_value_is_quoted_short() {
        let huge = "9".repeat(50_000_000) + "x";
        let e = parse(&format!("t,x\n0,1\n0.1,{huge}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("demo.csv:3:2:") && e.len() < 300,
            "{} bytes",
            e.len()
        );
        let e = parse(&format!("t,{huge}\n0,1\n1,2\n"))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 300, "{} bytes", e.len());
    }

    #[test]
    fn blank_lines_and_crlf_are_accepted() {
        let d = parse("t,x\r\n\r\n0,1\r\n1,2\r\n\r\n").unwrap();
        assert_eq!(d.rows, vec![vec![1.0], vec![2.0]]);
    }
}
