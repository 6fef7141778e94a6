//! The page's WebSocket messages (JSON text frames): what the browser may send, checked value by
//! value, and the device clock that places a demonstrator's pointer events in time.

use serde::Deserialize;

/// Pointer samples per message at most (the page sends a frame's coalesced events at once).
pub const MAX_SAMPLES: usize = 64;
/// Largest coordinate accepted, CSS px.
pub const MAX_COORD: f64 = 100_000.0;

/// A message from the page.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ClientMessage {
    /// Pointer samples `[time_ms, x, y]`: the event's time stamp (ms, the page's clock), and the
    /// position in CSS px from the drawing area's lower-left corner, y up.
    Pointer {
        /// The samples, oldest first.
        samples: Vec<[f64; 3]>,
    },
    /// The pointer went up (or was cancelled): the demonstration pauses.
    Up,
    /// Switch the daemon's mode: `learn`, `replay` or `hold`.
    Mode {
        /// The mode's name.
        mode: String,
    },
    /// Modulate the replay: Ω as a factor of the learned Ω, r, and the anchor g.
    Set {
        /// Ω ×0.5 to ×2 of the Ω the replay started at.
        omega: Option<f64>,
        /// r, ×0.5 to ×1.5 of the learned amplitude.
        r: Option<f64>,
        /// g, the anchor in normalised units, −1 to 1.
        g: Option<f64>,
    },
}

/// The slider ranges the page offers, and the server accepts.
pub const OMEGA_FACTOR: (f64, f64) = (0.5, 2.0);
/// r's slider range.
pub const R: (f64, f64) = (0.5, 1.5);
/// g's slider range.
pub const G: (f64, f64) = (-1.0, 1.0);

/// Why a message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MessageError {
    /// Not one of the messages.
    #[error("not a message of this page: {0}")]
    Malformed(String),
    /// Too many samples.
    #[error("{0} samples in one message; at most {MAX_SAMPLES}")]
    TooMany(usize),
    /// A sample's value is not finite or out of range.
    #[error("a pointer sample is not finite or out of range")]
    BadSample,
    /// An unknown mode.
    #[error("unknown mode `{0}`: learn, replay or hold")]
    Mode(String),
    /// A slider value outside its range.
    #[error("{key} = {value} is outside {lo} to {hi}")]
    Range {
        /// The slider.
        key: &'static str,
        /// The value sent.
        value: f64,
        /// The lowest allowed.
        lo: f64,
        /// The highest allowed.
        hi: f64,
    },
}

/// Parses and checks one text frame; a refused message changes nothing.
pub fn parse(text: &str) -> Result<ClientMessage, MessageError> {
    let m: ClientMessage =
        serde_json::from_str(text).map_err(|e| MessageError::Malformed(e.to_string()))?;
    match &m {
        ClientMessage::Pointer { samples } => {
            if samples.len() > MAX_SAMPLES {
                return Err(MessageError::TooMany(samples.len()));
            }
            let ok = |s: &[f64; 3]| {
                s.iter().all(|v| v.is_finite())
                    && (0.0..1e12).contains(&s[0])
                    && s[1].abs() <= MAX_COORD
                    && s[2].abs() <= MAX_COORD
            };
            if !samples.iter().all(ok) {
                return Err(MessageError::BadSample);
            }
        }
        ClientMessage::Up => {}
        ClientMessage::Mode { mode } => {
            if mode_of(mode).is_none() {
                return Err(MessageError::Mode(mode.chars().take(16).collect()));
            }
        }
        ClientMessage::Set { omega, r, g } => {
            for (key, value, (lo, hi)) in [("omega", omega, OMEGA_FACTOR), ("r", r, R), ("g", g, G)]
            {
                if let Some(v) = *value
                    && !(v.is_finite() && (lo..=hi).contains(&v))
                {
                    return Err(MessageError::Range {
                        key,
                        value: v,
                        lo,
                        hi,
                    });
                }
            }
        }
    }
    Ok(m)
}

/// The daemon's mode of a mode name.
pub fn mode_of(name: &str) -> Option<rhythm_wire::Mode> {
    match name {
        "learn" => Some(rhythm_wire::Mode::Learn),
        "replay" => Some(rhythm_wire::Mode::Replay),
        "hold" => Some(rhythm_wire::Mode::Hold),
        _ => None,
    }
}

/// One device clock for every demonstrator: each stroke session's page clock is placed on the
/// server's clock at its first sample, and times only ever increase, so a new tab (with a page
/// clock of its own) continues the device's clock rather than restarting it.
#[derive(Debug, Clone, Default)]
pub struct DeviceClock {
    /// Server ns minus page ns of the current session.
    offset: Option<i128>,
    last_ns: u64,
}

/// How far ahead of the server's clock a sample may claim to be.
const AHEAD_NS: i128 = 1_000_000_000;

impl DeviceClock {
    /// A clock that has placed nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// A new demonstrator (another page clock): the next sample sets the offset afresh.
    pub fn new_session(&mut self) {
        self.offset = None;
    }

    /// The device time of a sample stamped `page_ms` by the page, at server time `now_ns`;
    /// `None` (dropped) if it is not later than the previous sample or claims to be more than a
    /// second ahead of the server.
    pub fn place(&mut self, page_ms: f64, now_ns: u64) -> Option<u64> {
        let page_ns = (page_ms * 1e6) as i128;
        let offset = *self
            .offset
            .get_or_insert(i128::from(now_ns).saturating_sub(page_ns));
        let t = page_ns.saturating_add(offset);
        if t > i128::from(now_ns).saturating_add(AHEAD_NS) || t <= i128::from(self.last_ns) {
            return None;
        }
        let t = u64::try_from(t).ok()?;
        self.last_ns = t;
        Some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_checked_value_by_value() {
        assert_eq!(
            parse(r#"{"type":"pointer","samples":[[12.5,10,20]]}"#),
            Ok(ClientMessage::Pointer {
                samples: vec![[12.5, 10.0, 20.0]]
            })
        );
        assert_eq!(parse(r#"{"type":"up"}"#), Ok(ClientMessage::Up));
        assert!(parse(r#"{"type":"mode","mode":"replay"}"#).is_ok());
        assert_eq!(
            parse(r#"{"type":"mode","mode":"fly"}"#),
            Err(MessageError::Mode("fly".into()))
        );
        assert!(parse(r#"{"type":"set","omega":2.0,"r":0.5,"g":-1}"#).is_ok());
        assert!(matches!(
            parse(r#"{"type":"set","omega":2.5}"#),
            Err(MessageError::Range { key: "omega", .. })
        ));
        assert!(matches!(
            parse(r#"{"type":"set","r":0.4}"#),
            Err(MessageError::Range { key: "r", .. })
        ));
        assert_eq!(
            parse(r#"{"type":"pointer","samples":[[1,1e6,0]]}"#),
            Err(MessageError::BadSample)
        );
        assert_eq!(
            parse(r#"{"type":"pointer","samples":[[-1,0,0]]}"#),
            Err(MessageError::BadSample)
        );
        let many = format!(
            r#"{{"type":"pointer","samples":[{}]}}"#,
            vec!["[1,2,3]"; MAX_SAMPLES + 1].join(",")
        );
        assert_eq!(parse(&many), Err(MessageError::TooMany(MAX_SAMPLES + 1)));
        for bad in [
            "",
            "{}",
            r#"{"type":"key","key":"secret"}"#,
            r#"{"type":"pointer","samples":[],"x":1}"#,
        ] {
            assert!(
                matches!(parse(bad), Err(MessageError::Malformed(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn the_device_clock_continues_across_pages_and_only_increases() {
        let ms = 1_000_000u64;
        let mut clock = DeviceClock::new();
        // The first page: its clock at 5 s is the server's 100 s.
        assert_eq!(clock.place(5000.0, 100_000 * ms), Some(100_000 * ms));
        assert_eq!(clock.place(5010.0, 100_011 * ms), Some(100_010 * ms));
        // Not later than the previous: dropped.
        assert_eq!(clock.place(5010.0, 100_012 * ms), None);
        // More than a second ahead of the server: dropped.
        assert_eq!(clock.place(7000.0, 100_020 * ms), None);
        // A new page whose clock starts at 0, two seconds later: placed at the server's time.
        clock.new_session();
        assert_eq!(clock.place(3.0, 102_000 * ms), Some(102_000 * ms));
        assert_eq!(clock.place(13.0, 102_010 * ms), Some(102_010 * ms));
    }
}
