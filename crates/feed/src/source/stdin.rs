//! The `stdin` source: reads lines from any [`BufRead`] (standard input, a pipe, a file), makes
//! one sample of each good line, in order, and reports malformed ones, rate-limited, by number.

use crate::clock::{Clock, as_nanos};
use crate::parse::line::{LineError, LineFormat, LineParser, Malformed};
use crate::send::outlet::{Outlet, PushError};
use rhythm_rt::LogLimit;
use std::io::{self, BufRead, Write};
use std::time::Duration;

/// The longest line accepted, bytes; a longer one is malformed and is skipped without being
/// held in memory.
pub const MAX_LINE: usize = 4096;

/// Malformed lines reported at once before the rate limit applies.
pub const REPORT_BURST: u32 = 10;
/// After the burst, at most one malformed line is reported per this interval.
pub const REPORT_INTERVAL: Duration = Duration::from_secs(1);

/// Why reading lines stopped early.
#[derive(Debug, thiserror::Error)]
pub enum LinesError {
    /// Reading the input failed.
    #[error("{input}: {source}")]
    Read {
        /// The input's name.
        input: String,
        /// The error.
        source: io::Error,
    },
    /// The channel count given is not 1 to 8.
    #[error("--channels: {0}")]
    Format(LineError),
    /// The sample could not be queued (the sender stopped).
    #[error(transparent)]
    Push(#[from] PushError),
}

/// Options of a line stream.
#[derive(Debug, Clone)]
pub struct LinesOptions {
    /// The input's name in diagnostics (`stdin`).
    pub input: String,
    /// How lines are read.
    pub format: LineFormat,
}

/// Reads `input` to its end (or until the outlet says stop), pushing one sample per good line.
///
/// The time of a sample is the line's timestamp with `format.timestamps`, otherwise the moment
/// the line was read on `clock`. Malformed lines are counted in the outlet's counters and
/// reported on
/// `diag` as `input:LINE: reason`: the first [`REPORT_BURST`] at once, then at most one per
/// [`REPORT_INTERVAL`], each saying how many were held back.
pub fn feed_lines<R: BufRead, C: Clock>(
    mut input: R,
    options: &LinesOptions,
    out: &mut Outlet<'_>,
    clock: &C,
    diag: &mut dyn Write,
) -> Result<(), LinesError> {
    let mut parser = LineParser::new(options.format).map_err(LinesError::Format)?;
    let mut reports = LogLimit::new(REPORT_INTERVAL).with_burst(REPORT_BURST);
    let mut buf = Vec::with_capacity(256);
    let mut line_no = 0u64;
    let read_error = |source| LinesError::Read {
        input: options.input.clone(),
        source,
    };
    while !out.stopped() {
        let Some(complete) =
            read_bounded_line(&mut input, &mut buf, MAX_LINE).map_err(read_error)?
        else {
            break;
        };
        line_no += 1;
        let parsed = if !complete {
            Err(LineError::TooLong(MAX_LINE))
        } else {
            match std::str::from_utf8(&buf) {
                Ok(text) => parser.parse(line_no, text),
                Err(_) => Err(LineError::NotUtf8),
            }
        };
        match parsed {
            Ok(None) => {}
            Ok(Some(p)) => {
                let time_ns = p.time_ns.unwrap_or_else(|| as_nanos(clock.now()));
                out.push(time_ns, p.values(), p.valid_mask)?;
            }
            Err(error) => {
                out.counters().malformed(line_no);
                if let Some(suppressed) = reports.allow(clock.now()) {
                    let m = Malformed {
                        input: &options.input,
                        line: line_no,
                        error: &error,
                    };
                    // Diagnostics are best effort: a closed stderr must not stop the stream.
                    let _ = if suppressed > 0 {
                        writeln!(diag, "{m} ({suppressed} more malformed lines not shown)")
                    } else {
                        writeln!(diag, "{m}")
                    };
                }
            }
        }
    }
    if reports.pending() > 0 {
        let _ = writeln!(
            diag,
            "{}: {} more malformed lines not shown",
            options.input,
            reports.pending()
        );
    }
    Ok(())
}

/// Reads one line into `buf` without its `\n` (and `\r`), keeping at most `max` bytes: `None`
/// at the end of the input, `Some(false)` if the line was longer (the rest is skipped).
pub fn read_bounded_line<R: BufRead>(
    input: &mut R,
    buf: &mut Vec<u8>,
    max: usize,
) -> io::Result<Option<bool>> {
    buf.clear();
    let mut complete = true;
    let mut read_any = false;
    loop {
        let available = match input.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if available.is_empty() {
            if !read_any {
                return Ok(None);
            }
            break;
        }
        read_any = true;
        let (chunk, used, end) = match available.iter().position(|&b| b == b'\n') {
            Some(i) => (&available[..i], i + 1, true),
            None => (available, available.len(), false),
        };
        if complete {
            let room = max - buf.len();
            if chunk.len() > room {
                complete = false;
                buf.clear();
            } else {
                buf.extend_from_slice(chunk);
            }
        }
        input.consume(used);
        if end {
            break;
        }
    }
    if buf.last() == Some(&b'\r') {
        buf.pop();
    }
    Ok(Some(complete))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(text: &[u8], max: usize) -> Vec<(Vec<u8>, bool)> {
        // A tiny buffer, so lines straddle refills.
        let mut r = io::BufReader::with_capacity(3, text);
        let mut buf = Vec::new();
        let mut out = Vec::new();
        while let Some(complete) = read_bounded_line(&mut r, &mut buf, max).unwrap() {
            out.push((buf.clone(), complete));
        }
        out
    }

    #[test]
    fn lines_split_at_newlines_with_crlf_and_a_last_line_without_one() {
        let got = lines(b"1 2\r\n\nabc\n3 4", 64);
        let want: Vec<(Vec<u8>, bool)> = vec![
            (b"1 2".to_vec(), true),
            (vec![], true),
            (b"abc".to_vec(), true),
            (b"3 4".to_vec(), true),
        ];
        assert_eq!(got, want);
    }

    #[test]
    fn an_overlong_line_is_flagged_and_not_kept() {
        let mut text = vec![b'7'; 10_000];
        text.extend_from_slice(b"\n1 2\n");
        let got = lines(&text, 16);
        assert_eq!(got, vec![(vec![], false), (b"1 2".to_vec(), true)]);
        // Exactly at the limit is fine.
        assert_eq!(lines(b"12345678\n", 8), vec![(b"12345678".to_vec(), true)]);
    }
}
