//! Parsing one line of `rhythm feed stdin`: numbers separated by spaces, tabs or commas, with an
//! optional leading timestamp in seconds. Pure: the reader supplies the line and its number.
//!
//! * Fields are separated by commas, spaces and tabs in any mix: `1 2 3`, `1,2,3`, `1, 2,3` and
//!   `1\t2 , 3` are the same three numbers. Nothing between two commas (`1,,3`) is an empty
//!   field: a missing channel.
//! * `nan` (any case) is a missing channel too: it is sent as 0.0 with its valid bit cleared.
//!   `inf` is an error.
//! * Blank lines and lines starting with `#` are not samples and not errors.
//! * The first sample fixes the channel count (1 to 8), unless it was given; a later line with
//!   another count is malformed.
//! * With timestamps, the first field is the device time in seconds, ≥ 0, never decreasing.

use rhythm_io::clip;
use rhythm_wire::MAX_CHANNELS;
use std::fmt;

/// The largest timestamp, s: u64 nanoseconds reach 1.8·10¹⁰ s; this leaves headroom.
pub const MAX_TIMESTAMP: f64 = 1.0e10;

/// How lines are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LineFormat {
    /// The first field is a timestamp in seconds.
    pub timestamps: bool,
    /// The channel count every line must have; `None`: the first sample's.
    pub channels: Option<usize>,
}

/// One parsed line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parsed {
    /// The timestamp, ns, when the format has them.
    pub time_ns: Option<u64>,
    /// The channel values; missing ones are NaN.
    pub values: [f64; MAX_CHANNELS],
    /// Channels on the line.
    pub count: usize,
    /// Bit `i` set: channel `i` is present.
    pub valid_mask: u8,
}

impl Parsed {
    /// The channel values on the line.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.count]
    }
}

/// What is wrong with a line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LineError {
    /// A field is not a number.
    #[error("field {field}: `{text}` is not a number")]
    NotANumber {
        /// 1-based field number.
        field: usize,
        /// The field.
        text: String,
    },
    /// A field is ±infinity.
    #[error("field {field}: `{text}` is not finite")]
    NotFinite {
        /// 1-based field number.
        field: usize,
        /// The field.
        text: String,
    },
    /// No channel values.
    #[error("no values")]
    NoValues,
    /// More than eight channels.
    #[error("{0} values: at most {MAX_CHANNELS} channels")]
    TooMany(usize),
    /// Not the stream's channel count.
    #[error("{found} values, but the stream has {expected} channels{}", match .set_by { Some(l) => format!(" (set by line {l})"), None => String::new() })]
    Count {
        /// Channels on this line.
        found: usize,
        /// The stream's count.
        expected: usize,
        /// The line that set it, if it was not given.
        set_by: Option<u64>,
    },
    /// The timestamp field is missing or empty.
    #[error("field 1: missing timestamp")]
    MissingTime,
    /// The timestamp is not a time.
    #[error("field 1: timestamp `{0}` is not a number of seconds in [0, 1e10]")]
    BadTime(String),
    /// The timestamp went back.
    #[error("field 1: timestamp {time} s is before the previous one, {previous} s")]
    TimeBackwards {
        /// This line's, s.
        time: f64,
        /// The previous sample's, s.
        previous: f64,
    },
    /// The line is longer than the reader accepts.
    #[error("line longer than {0} bytes")]
    TooLong(usize),
    /// The line is not UTF-8 text.
    #[error("not UTF-8 text")]
    NotUtf8,
}

/// Parses the lines of one stream, remembering its channel count and last timestamp.
#[derive(Debug, Clone)]
pub struct LineParser {
    format: LineFormat,
    channels: Option<(usize, Option<u64>)>,
    last_time_ns: Option<u64>,
}

impl LineParser {
    /// A parser for `format`; a given channel count must be 1 to 8.
    pub fn new(format: LineFormat) -> Result<Self, LineError> {
        let channels = match format.channels {
            Some(n) if n > MAX_CHANNELS => return Err(LineError::TooMany(n)),
            Some(0) => return Err(LineError::NoValues),
            Some(n) => Some((n, None)),
            None => None,
        };
        Ok(Self {
            format,
            channels,
            last_time_ns: None,
        })
    }

    /// The stream's channel count, once known.
    pub fn channels(&self) -> Option<usize> {
        self.channels.map(|(n, _)| n)
    }

    /// Parses line number `line_no`: `Ok(None)` for a blank or comment line.
    pub fn parse(&mut self, line_no: u64, text: &str) -> Result<Option<Parsed>, LineError> {
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            return Ok(None);
        }
        let mut fields = Fields::new(text);
        let mut field = 0;
        let time_ns = if self.format.timestamps {
            field += 1;
            let t = fields.next().map(str::trim).unwrap_or("");
            if t.is_empty() {
                return Err(LineError::MissingTime);
            }
            Some(parse_time(t)?)
        } else {
            None
        };
        let mut values = [f64::NAN; MAX_CHANNELS];
        let mut valid_mask = 0u8;
        let mut count = 0;
        for f in fields {
            field += 1;
            let f = f.trim();
            if count < MAX_CHANNELS {
                if let Some(v) = parse_value(f, field)? {
                    values[count] = v;
                    valid_mask |= 1 << count;
                }
            } else {
                parse_value(f, field)?;
            }
            count += 1;
        }
        if count == 0 {
            return Err(LineError::NoValues);
        }
        if count > MAX_CHANNELS {
            return Err(LineError::TooMany(count));
        }
        match self.channels {
            Some((expected, set_by)) if expected != count => {
                return Err(LineError::Count {
                    found: count,
                    expected,
                    set_by,
                });
            }
            Some(_) => {}
            None => self.channels = Some((count, Some(line_no))),
        }
        if let Some(t) = time_ns {
            if let Some(previous) = self.last_time_ns
                && t < previous
            {
                return Err(LineError::TimeBackwards {
                    time: t as f64 * 1e-9,
                    previous: previous as f64 * 1e-9,
                });
            }
            self.last_time_ns = Some(t);
        }
        Ok(Some(Parsed {
            time_ns,
            values,
            count,
            valid_mask,
        }))
    }
}

/// The fields of a line: separated by commas and runs of blanks, where a comma with only blanks
/// around it is one separator, and nothing (or only blanks) between two commas, or before the
/// first or after the last, is an empty field.
struct Fields<'a> {
    parts: std::str::Split<'a, char>,
    words: Option<std::str::SplitAsciiWhitespace<'a>>,
}

impl<'a> Fields<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            parts: text.split(','),
            words: None,
        }
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a str;
    fn next(&mut self) -> Option<&'a str> {
        loop {
            if let Some(word) = self.words.as_mut().and_then(Iterator::next) {
                return Some(word);
            }
            let part = self.parts.next()?;
            if part.trim_ascii().is_empty() {
                self.words = None;
                return Some("");
            }
            self.words = Some(part.split_ascii_whitespace());
        }
    }
}

/// A channel value: `None` when missing (empty or NaN).
fn parse_value(text: &str, field: usize) -> Result<Option<f64>, LineError> {
    if text.is_empty() {
        return Ok(None);
    }
    let v: f64 = text.parse().map_err(|_| LineError::NotANumber {
        field,
        text: clip(text),
    })?;
    if v.is_nan() {
        Ok(None)
    } else if v.is_infinite() {
        Err(LineError::NotFinite {
            field,
            text: clip(text),
        })
    } else {
        Ok(Some(v))
    }
}

/// Seconds to nanoseconds. A plain decimal (`1700000000.123456789`) is converted exactly, digit
/// by digit (an f64 would round an epoch time to 256 ns); other forms (`1e-3`) through f64.
fn parse_time(text: &str) -> Result<u64, LineError> {
    let bad = || LineError::BadTime(clip(text));
    let plain = text.strip_prefix('+').unwrap_or(text);
    let (whole, fraction) = plain.split_once('.').unwrap_or((plain, ""));
    let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    if digits(whole) && digits(fraction) && !(whole.is_empty() && fraction.is_empty()) {
        let seconds: u64 = if whole.is_empty() {
            0
        } else {
            whole.parse().map_err(|_| bad())?
        };
        if seconds as f64 > MAX_TIMESTAMP {
            return Err(bad());
        }
        let mut nanos = 0u64;
        for (i, b) in fraction
            .bytes()
            .chain(std::iter::repeat(b'0'))
            .take(10)
            .enumerate()
        {
            let d = u64::from(b - b'0');
            if i < 9 {
                nanos = nanos * 10 + d;
            } else if d >= 5 {
                nanos += 1; // round half up on the tenth digit
            }
        }
        let ns = seconds * 1_000_000_000 + nanos;
        return if ns as f64 <= MAX_TIMESTAMP * 1e9 {
            Ok(ns)
        } else {
            Err(bad())
        };
    }
    match text.parse::<f64>() {
        Ok(t) if (0.0..=MAX_TIMESTAMP).contains(&t) => Ok((t * 1e9).round() as u64),
        _ => Err(bad()),
    }
}

/// A line's diagnostic: `stdin:12: field 2: `x` is not a number`.
#[derive(Debug, Clone, PartialEq)]
pub struct Malformed<'a> {
    /// The input's name.
    pub input: &'a str,
    /// 1-based line number.
    pub line: u64,
    /// What is wrong.
    pub error: &'a LineError,
}

impl fmt::Display for Malformed<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.input, self.line, self.error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parser(timestamps: bool) -> LineParser {
        LineParser::new(LineFormat {
            timestamps,
            channels: None,
        })
        .unwrap()
    }

    #[test]
    fn spaces_tabs_and_commas_all_separate() {
        for text in [
            "1 -2.5 3e2",
            "1\t-2.5\t3e2",
            "1,-2.5,3e2",
            " 1 , -2.5,3e2 ",
            "1  \t -2.5 3e2\r",
        ] {
            let p = parser(false).parse(1, text).unwrap().unwrap();
            assert_eq!(p.values(), &[1.0, -2.5, 300.0], "{text:?}");
            assert_eq!((p.valid_mask, p.time_ns), (0b111, None));
        }
    }

    #[test]
    fn blank_and_comment_lines_are_not_samples() {
        let mut p = parser(false);
        for text in ["", "   ", "\t", "# header", "  # note"] {
            assert_eq!(p.parse(1, text), Ok(None), "{text:?}");
        }
        assert_eq!(p.channels(), None);
    }

    #[test]
    fn missing_channels_clear_their_bit() {
        let p = parser(false).parse(1, "1,,3").unwrap().unwrap();
        assert_eq!((p.count, p.valid_mask), (3, 0b101));
        let p = parser(false).parse(1, ",2 , ,4,").unwrap().unwrap();
        assert_eq!((p.count, p.valid_mask), (5, 0b01010));
        let p = parser(false).parse(1, "NaN 2 nan").unwrap().unwrap();
        assert_eq!((p.count, p.valid_mask), (3, 0b010));
    }

    #[test]
    fn timestamps_are_seconds_and_never_decrease() {
        let mut p = parser(true);
        let a = p.parse(1, "0.5 1 2").unwrap().unwrap();
        assert_eq!(
            (a.time_ns, a.values()),
            (Some(500_000_000), &[1.0, 2.0][..])
        );
        assert_eq!(
            p.parse(2, "0.5 3 4").unwrap().unwrap().time_ns,
            Some(500_000_000)
        );
        assert_eq!(
            p.parse(3, "0.25 3 4"),
            Err(LineError::TimeBackwards {
                time: 0.25,
                previous: 0.5
            })
        );
        assert_eq!(
            p.parse(4, "1700000000.25 1 2").unwrap().unwrap().time_ns,
            Some(1_700_000_000_250_000_000)
        );
        let exact = |text: &str| parse_time(text).unwrap();
        assert_eq!(exact("1700000000.123456789"), 1_700_000_000_123_456_789);
        assert_eq!(exact("2.0000000015"), 2_000_000_002);
        assert_eq!(
            (exact(".5"), exact("3."), exact("+1"), exact("1e-3")),
            (500_000_000, 3_000_000_000, 1_000_000_000, 1_000_000)
        );
        assert!(
            parse_time(".").is_err() && parse_time("1.2.3").is_err() && parse_time("1e11").is_err()
        );
        for (text, error) in [
            ("-1 1 2", LineError::BadTime("-1".into())),
            ("x 1 2", LineError::BadTime("x".into())),
            ("nan 1 2", LineError::BadTime("nan".into())),
            ("2e10 1 2", LineError::BadTime("2e10".into())),
            (",1,2", LineError::MissingTime),
            ("5", LineError::NoValues),
        ] {
            assert_eq!(p.parse(5, text), Err(error), "{text:?}");
        }
    }

    #[test]
    fn the_first_sample_fixes_the_channel_count() {
        let mut p = parser(false);
        p.parse(3, "1 2").unwrap();
        assert_eq!(
            p.parse(4, "1 2 3"),
            Err(LineError::Count {
                found: 3,
                expected: 2,
                set_by: Some(3)
            })
        );
        assert_eq!(
            p.parse(4, "1 2 3").unwrap_err().to_string(),
            "3 values, but the stream has 2 channels (set by line 3)"
        );
        let mut given = LineParser::new(LineFormat {
            timestamps: false,
            channels: Some(1),
        })
        .unwrap();
        assert_eq!(
            given.parse(1, "1 2").unwrap_err().to_string(),
            "2 values, but the stream has 1 channels"
        );
        assert!(
            LineParser::new(LineFormat {
                timestamps: false,
                channels: Some(9)
            })
            .is_err()
        );
    }

    #[test]
    fn every_malformed_field_is_named() {
        let mut p = parser(false);
        let cases = [
            ("1 abc", "field 2: `abc` is not a number"),
            ("1,inf", "field 2: `inf` is not finite"),
            ("1 2 3 4 5 6 7 8 9", "9 values: at most 8 channels"),
            ("1 2 3 4 5 6 7 8 x", "field 9: `x` is not a number"),
            ("t,x,y", "field 1: `t` is not a number"),
        ];
        for (text, message) in cases {
            assert_eq!(
                p.parse(1, text).unwrap_err().to_string(),
                message,
                "{text:?}"
            );
        }
        let long = "y".repeat(50_000_000);
        assert!(p.parse(1, &long).unwrap_err().to_string().len() < 150);
    }

    #[test]
    fn a_diagnostic_names_the_input_and_line() {
        let error = LineError::NoValues;
        let m = Malformed {
            input: "stdin",
            line: 12,
            error: &error,
        };
        assert_eq!(m.to_string(), "stdin:12: no values");
    }
}
