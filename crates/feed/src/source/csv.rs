//! The `csv` source: plays back a demonstration recording (the CSV format of `rhythm learn`, read
//! by `rhythm-io`) in real time, each row at its own absolute deadline, optionally looped and
//! at another speed.
//!
//! A row's time is its playback time: (t − t₀)/speed, plus one loop length per completed loop, in
//! nanoseconds. At speed 1 without looping it is the file's t − t₀. A loop is the file's span
//! plus its mean row interval, so the first row of the next pass follows the last row by one
//! typical step. A playback that falls behind (a full queue) catches up at the sending rate; it
//! never skips a row.

use crate::clock::Clock;
use crate::send::outlet::{Outlet, PushError};
use rhythm_io::Demo;
use rhythm_wire::MAX_CHANNELS;
use std::time::Duration;

/// Why a recording cannot be played back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlaybackError {
    /// More DOF than an InputSample carries.
    #[error("{0} DOF: an InputSample carries at most {MAX_CHANNELS} channels")]
    TooManyChannels(usize),
    /// The speed is not a positive finite factor.
    #[error("speed {0} is not a positive factor")]
    Speed(f64),
}

/// A recording ready to play back.
#[derive(Debug, Clone)]
pub struct Playback {
    demo: Demo,
    speed: f64,
    looping: bool,
    loop_span: f64,
}

impl Playback {
    /// Replays `demo` at `speed` (2: twice as fast), forever if `looping`.
    pub fn new(demo: Demo, speed: f64, looping: bool) -> Result<Self, PlaybackError> {
        if demo.n_dof() > MAX_CHANNELS {
            return Err(PlaybackError::TooManyChannels(demo.n_dof()));
        }
        if !(speed.is_finite() && speed > 0.0) {
            return Err(PlaybackError::Speed(speed));
        }
        let rows = demo.t.len();
        let loop_span = demo.duration() * rows as f64 / (rows - 1) as f64;
        Ok(Self {
            demo,
            speed,
            looping,
            loop_span,
        })
    }

    /// The recording.
    pub fn demo(&self) -> &Demo {
        &self.demo
    }

    /// The rows per second the playback sends, on average.
    pub fn row_rate(&self) -> f64 {
        (self.demo.t.len() - 1) as f64 / self.demo.duration() * self.speed
    }

    /// Every row in order with its playback time, ns; endless when looping.
    pub fn rows(&self) -> impl Iterator<Item = (u64, &[f64])> + '_ {
        let passes = if self.looping { u64::MAX } else { 1 };
        let t0 = self.demo.t[0];
        (0..passes).flat_map(move |pass| {
            self.demo
                .t
                .iter()
                .zip(&self.demo.rows)
                .map(move |(t, row)| {
                    let file_offset = pass as f64 * self.loop_span + (t - t0);
                    (
                        (file_offset / self.speed * 1e9).round() as u64,
                        row.as_slice(),
                    )
                })
        })
    }
}

/// Sends the rows at start + their playback time on `clock`, until the end (or the outlet says
/// stop, checked before every row).
pub fn run_playback<C: Clock>(
    playback: &Playback,
    out: &mut Outlet<'_>,
    clock: &C,
) -> Result<(), PushError> {
    let start = clock.now();
    let all_valid = u8::MAX;
    for (time_ns, row) in playback.rows() {
        if out.stopped() {
            break;
        }
        clock.sleep_until(start + Duration::from_nanos(time_ns));
        out.push(time_ns, row, all_valid)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn demo() -> Demo {
        Demo::parse("t,x,y\n2,0,10\n2.25,1,11\n2.5,2,12\n", Path::new("d.csv")).unwrap()
    }

    #[test]
    fn times_are_relative_to_the_first_row_and_scaled_by_speed() {
        let r = Playback::new(demo(), 2.0, false).unwrap();
        let rows: Vec<(u64, Vec<f64>)> = r.rows().map(|(t, v)| (t, v.to_vec())).collect();
        assert_eq!(
            rows,
            vec![
                (0, vec![0.0, 10.0]),
                (125_000_000, vec![1.0, 11.0]),
                (250_000_000, vec![2.0, 12.0])
            ]
        );
        assert!((r.row_rate() - 8.0).abs() < 1e-12);
    }

    #[test]
    fn a_loop_follows_the_last_row_by_the_mean_step() {
        let r = Playback::new(demo(), 1.0, true).unwrap();
        let times: Vec<u64> = r.rows().take(7).map(|(t, _)| t).collect();
        let ms = 1_000_000;
        assert_eq!(times, [0, 250, 500, 750, 1000, 1250, 1500].map(|x| x * ms));
    }

    #[test]
    fn bad_replays_are_refused() {
        assert_eq!(
            Playback::new(demo(), 0.0, false).unwrap_err(),
            PlaybackError::Speed(0.0)
        );
        let wide = Demo::parse(
            "t,a,b,c,d,e,f,g,h,i\n0,1,1,1,1,1,1,1,1,1\n1,1,1,1,1,1,1,1,1,1\n",
            Path::new("w.csv"),
        )
        .unwrap();
        assert_eq!(
            Playback::new(wide, 1.0, false).unwrap_err(),
            PlaybackError::TooManyChannels(9)
        );
    }
}
