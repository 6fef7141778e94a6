//! The `synth` source: sends a [`Synth`] at a fixed rate on absolute deadlines, or writes it to a
//! demonstration CSV in the format of `rhythm learn`.

use crate::clock::Clock;
use crate::send::outlet::{Outlet, PushError};
use crate::source::pace::{RateError, Ticker, check_rate};
use rhythm_io::TraceWriter;
use rhythm_signals::Synth;
use rhythm_wire::MAX_CHANNELS;
use std::io;
use std::path::Path;

/// Default sampling rate of `synth`, Hz.
pub const DEFAULT_RATE: f64 = 100.0;

/// How many samples `seconds` at `rate` makes: k/rate for k = 0, 1, … while k/rate < seconds.
pub fn sample_count(rate: f64, seconds: f64) -> u64 {
    (seconds * rate - 1e-9).ceil().max(0.0) as u64
}

/// Sends `synth` sampled at k/rate, k = 0, 1, …, for `seconds` (forever with `None`) or until the
/// outlet says stop. A sample's time is k/rate in nanoseconds; ticks missed by more than a
/// period are skipped, not sent in a burst. A two-handed synth sends the right hand (channels
/// 0–1) as the outlet's device and the left (2–3) as the next device number.
pub fn run_synth<C: Clock>(
    synth: &Synth,
    rate: f64,
    seconds: Option<f64>,
    out: &mut Outlet<'_>,
    clock: &C,
) -> Result<(), SynthRunError> {
    let mut ticker = Ticker::new(rate, clock.now())?;
    let end = seconds.map(|s| sample_count(rate, s));
    let mut values = [0.0; MAX_CHANNELS];
    let mut left = (synth.devices() == 2).then(|| out.sibling(out.device().wrapping_add(1)));
    while !out.stopped() && end.is_none_or(|n| ticker.next_k() < n) {
        let tick = ticker.wait(clock);
        if let Some(n) = end
            && tick.k >= n
        {
            // The ticks skipped up to the end count as skipped; the one due now is past it.
            out.counters()
                .skipped_ticks(n.saturating_sub(tick.k - tick.skipped));
            break;
        }
        out.counters().skipped_ticks(tick.skipped);
        let n = synth.sample(tick.offset_ns as f64 / 1e9, &mut values);
        match &mut left {
            Some(second) => {
                out.push(tick.offset_ns, &values[..2], u8::MAX)?;
                second.push(tick.offset_ns, &values[2..n], u8::MAX)?;
            }
            None => {
                out.push(tick.offset_ns, &values[..n], u8::MAX)?;
            }
        }
    }
    Ok(())
}

/// Why `run_synth` stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthRunError {
    /// The rate is invalid.
    #[error(transparent)]
    Rate(#[from] RateError),
    /// The sample could not be queued.
    #[error(transparent)]
    Push(#[from] PushError),
}

/// Writes `seconds` of `synth` sampled at `rate` to `path` (header `t,<channels>`, t in seconds),
/// atomically; returns the number of rows.
pub fn write_csv(synth: &Synth, rate: f64, seconds: f64, path: &Path) -> io::Result<u64> {
    let rate = check_rate(rate).map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    let rows = sample_count(rate, seconds);
    if rows < 2 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{seconds} s at {rate} Hz is {rows} rows; a demonstration needs at least two"),
        ));
    }
    let header: Vec<String> = std::iter::once("t")
        .chain(synth.channel_names().iter().copied())
        .map(String::from)
        .collect();
    let mut trace = TraceWriter::create(path, &header)?;
    let ticker = Ticker::new(rate, std::time::Duration::ZERO).expect("the rate was checked");
    let mut row = [0.0; 1 + MAX_CHANNELS];
    for k in 0..rows {
        let t = ticker.offset_ns(k) as f64 / 1e9;
        row[0] = t;
        let n = synth.sample(t, &mut row[1..]);
        trace.row(&row[..1 + n])?;
    }
    trace.commit()?;
    Ok(rows)
}
