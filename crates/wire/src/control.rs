//! [`Control`]: a command from `rhythm ctl` to the daemon or the simulator.
//!
//! Every command shares one fixed payload layout; each command uses some of its fields and the
//! rest are zero. Decoding rebuilds the payload from the decoded command and rejects any
//! difference, which both checks the unused fields and guarantees one encoding per command.

use crate::codec::RawControl;
use crate::error::{Field, ValueError};
use crate::text::Name;
use crate::{JOINTS, NAME_CAPACITY, check};

/// A command with the counter that orders it; see [`CounterGuard`](crate::CounterGuard).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// Strictly increasing per sender: a receiver drops a counter that is not greater than the
    /// last it accepted, and its [`Reply`](crate::Reply) echoes it.
    pub counter: u64,
    /// What to do.
    pub command: Command,
}

/// What a [`Control`] asks for. The daemon serves all but `Push`; the simulator serves
/// `ResetFault`, `Push`, `Status` and `Shutdown`, and answers the rest with
/// [`ReplyCode::Unsupported`](crate::ReplyCode::Unsupported).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Switch the daemon's mode. Code 1.
    SetMode(Mode),
    /// Change the replayed movement's frequency, amplitude or anchor. Code 2.
    Modulate(Modulation),
    /// Store the learned primitive under a name. Code 3.
    Save(Name),
    /// Load a stored primitive for replay. Code 4.
    Load(Name),
    /// Compare the current primitive with the stored ones. Code 5.
    Recognize,
    /// Report status as JSON in the reply text. Code 6.
    Status,
    /// Clear latched faults. Code 7.
    ResetFault,
    /// Stop the receiving process cleanly. Code 8.
    Shutdown,
    /// Apply an external torque to a simulated joint. Code 9.
    Push(Push),
}

/// The daemon's operating mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Follow the demonstration and learn its frequency and shape. Code 1.
    Learn,
    /// Replay the learned movement with the learning switched off. Code 2.
    Replay,
    /// Hold the current position. Code 3.
    Hold,
    /// Kinesthetic teaching: learn from the robot's measured joints while a hand guides the arm
    /// (a joint server in guided mode). Sent to the simulator, it enters guided mode; any other
    /// mode leaves it. Code 4.
    Teach,
}

/// A word that names no [`Mode`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown mode `{0}` (learn, replay, hold or teach)")]
pub struct UnknownMode(pub String);

impl Mode {
    /// Every mode, in code order.
    pub const ALL: [Mode; 4] = [Mode::Learn, Mode::Replay, Mode::Hold, Mode::Teach];

    /// The mode's word, as the CLI, the status and the recordings write it.
    pub const fn as_str(self) -> &'static str {
        match self {
            Mode::Learn => "learn",
            Mode::Replay => "replay",
            Mode::Hold => "hold",
            Mode::Teach => "teach",
        }
    }

    const fn code(self) -> u8 {
        match self {
            Mode::Learn => 1,
            Mode::Replay => 2,
            Mode::Hold => 3,
            Mode::Teach => 4,
        }
    }

    const fn from_code(code: u8) -> Option<Self> {
        match code {
            1 => Some(Mode::Learn),
            2 => Some(Mode::Replay),
            3 => Some(Mode::Hold),
            4 => Some(Mode::Teach),
            _ => None,
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Mode {
    type Err = UnknownMode;

    /// The mode of a word (`learn`, `replay`, `hold`, `teach`), as [`Mode::as_str`] writes it.
    fn from_str(word: &str) -> Result<Self, UnknownMode> {
        Mode::ALL
            .into_iter()
            .find(|m| m.as_str() == word)
            .ok_or_else(|| UnknownMode(word.to_owned()))
    }
}

/// New values for the replay parameters (paper, Sect. 5.2); `None` leaves one unchanged. At
/// least one is set. They apply to every degree of freedom, smoothly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Modulation {
    /// The frequency Ω in rad/s; finite and > 0.
    pub omega: Option<f64>,
    /// The amplitude factor r (1 replays the learned amplitude); finite and ≥ 0.
    pub r: Option<f64>,
    /// The anchor point g (the centre of the oscillation) in rad; finite.
    pub g: Option<f64>,
}

/// An external push: a constant torque on one simulated joint for a while.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// The joint, `0..JOINTS`, in the order of [`JointTargets`](crate::JointTargets).
    pub joint: u8,
    /// The torque in N·m; finite.
    pub torque: f64,
    /// How long to push, in ms: `1..=Push::MAX_DURATION_MS`.
    pub duration_ms: u32,
}

impl Push {
    /// The longest push, 10 s.
    pub const MAX_DURATION_MS: u32 = 10_000;
}

const MODULATE_OMEGA: u8 = 1;
const MODULATE_R: u8 = 2;
const MODULATE_G: u8 = 4;

impl Command {
    /// The command code on the wire.
    pub const fn code(&self) -> u16 {
        match self {
            Command::SetMode(_) => 1,
            Command::Modulate(_) => 2,
            Command::Save(_) => 3,
            Command::Load(_) => 4,
            Command::Recognize => 5,
            Command::Status => 6,
            Command::ResetFault => 7,
            Command::Shutdown => 8,
            Command::Push(_) => 9,
        }
    }
}

impl Control {
    /// Checks the ranges of the command's values.
    pub fn validate(&self) -> Result<(), ValueError> {
        match &self.command {
            Command::Modulate(m) => m.validate(),
            Command::Push(p) => p.validate(),
            _ => Ok(()),
        }
    }

    pub(crate) fn to_raw(self) -> RawControl {
        let mut raw = RawControl {
            command: self.command.code(),
            mode: 0,
            modulate_mask: 0,
            counter: self.counter,
            omega: 0.0,
            r: 0.0,
            g: 0.0,
            push_torque: 0.0,
            push_duration_ms: 0,
            push_joint: 0,
            name_len: 0,
            name: [0; NAME_CAPACITY],
        };
        match self.command {
            Command::SetMode(mode) => raw.mode = mode.code(),
            Command::Modulate(m) => {
                for (value, bit, slot) in [
                    (m.omega, MODULATE_OMEGA, &mut raw.omega),
                    (m.r, MODULATE_R, &mut raw.r),
                    (m.g, MODULATE_G, &mut raw.g),
                ] {
                    if let Some(v) = value {
                        raw.modulate_mask |= bit;
                        *slot = v;
                    }
                }
            }
            Command::Save(name) | Command::Load(name) => {
                // A name is at most NAME_CAPACITY = 64 bytes.
                raw.name_len = name.len() as u8;
                raw.name = *name.field();
            }
            Command::Push(p) => {
                raw.push_joint = p.joint;
                raw.push_torque = p.torque;
                raw.push_duration_ms = p.duration_ms;
            }
            Command::Recognize | Command::Status | Command::ResetFault | Command::Shutdown => {}
        }
        raw
    }

    pub(crate) fn from_raw(raw: &RawControl) -> Result<Self, ValueError> {
        let name = || {
            Name::from_field(usize::from(raw.name_len), &raw.name).map_err(|error| {
                ValueError::Text {
                    field: Field::new("name"),
                    error,
                }
            })
        };
        let command = match raw.command {
            1 => Command::SetMode(Mode::from_code(raw.mode).ok_or(ValueError::UnknownCode {
                field: Field::new("mode"),
                code: u32::from(raw.mode),
            })?),
            2 => Command::Modulate(Modulation::from_raw(raw)?),
            3 => Command::Save(name()?),
            4 => Command::Load(name()?),
            5 => Command::Recognize,
            6 => Command::Status,
            7 => Command::ResetFault,
            8 => Command::Shutdown,
            9 => Command::Push(Push {
                joint: raw.push_joint,
                torque: raw.push_torque,
                duration_ms: raw.push_duration_ms,
            }),
            code => {
                return Err(ValueError::UnknownCode {
                    field: Field::new("command"),
                    code: u32::from(code),
                });
            }
        };
        let control = Self {
            counter: raw.counter,
            command,
        };
        control.validate()?;
        match first_difference(&control.to_raw(), raw) {
            Some(field) => Err(ValueError::UnusedNotZero {
                field: Field::new(field),
            }),
            None => Ok(control),
        }
    }
}

impl Modulation {
    fn validate(&self) -> Result<(), ValueError> {
        if self.omega.is_none() && self.r.is_none() && self.g.is_none() {
            return Err(ValueError::EmptyModulation);
        }
        if let Some(omega) = self.omega {
            at_least("omega", omega, false, "> 0 rad/s")?;
        }
        if let Some(r) = self.r {
            at_least("r", r, true, ">= 0")?;
        }
        if let Some(g) = self.g {
            check::finite("g", g)?;
        }
        Ok(())
    }

    fn from_raw(raw: &RawControl) -> Result<Self, ValueError> {
        let all = MODULATE_OMEGA | MODULATE_R | MODULATE_G;
        if raw.modulate_mask & !all != 0 {
            return Err(ValueError::UndefinedBits {
                field: Field::new("modulate_mask"),
                bits: u32::from(raw.modulate_mask & !all),
            });
        }
        let pick = |bit: u8, v: f64| (raw.modulate_mask & bit != 0).then_some(v);
        Ok(Self {
            omega: pick(MODULATE_OMEGA, raw.omega),
            r: pick(MODULATE_R, raw.r),
            g: pick(MODULATE_G, raw.g),
        })
    }
}

impl Push {
    fn validate(&self) -> Result<(), ValueError> {
        if usize::from(self.joint) >= JOINTS {
            return Err(ValueError::IntRange {
                field: Field::new("push_joint"),
                value: u64::from(self.joint),
                min: 0,
                max: JOINTS as u64 - 1,
            });
        }
        check::finite("push_torque", self.torque)?;
        if !(1..=Self::MAX_DURATION_MS).contains(&self.duration_ms) {
            return Err(ValueError::IntRange {
                field: Field::new("push_duration_ms"),
                value: u64::from(self.duration_ms),
                min: 1,
                max: u64::from(Self::MAX_DURATION_MS),
            });
        }
        Ok(())
    }
}

/// `value` is finite and above zero (or at least zero, with `or_zero`).
fn at_least(
    name: &'static str,
    value: f64,
    or_zero: bool,
    expected: &'static str,
) -> Result<(), ValueError> {
    let value = check::finite(name, value)?;
    if value > 0.0 || (or_zero && value == 0.0) {
        Ok(())
    } else {
        Err(ValueError::FloatRange {
            field: Field::new(name),
            value,
            expected,
        })
    }
}

/// The first field in which two payloads differ, comparing floats by their bits.
fn first_difference(a: &RawControl, b: &RawControl) -> Option<&'static str> {
    let floats = [
        ("omega", a.omega, b.omega),
        ("r", a.r, b.r),
        ("g", a.g, b.g),
        ("push_torque", a.push_torque, b.push_torque),
    ];
    let ints = [
        ("mode", u64::from(a.mode), u64::from(b.mode)),
        (
            "modulate_mask",
            u64::from(a.modulate_mask),
            u64::from(b.modulate_mask),
        ),
        (
            "push_duration_ms",
            u64::from(a.push_duration_ms),
            u64::from(b.push_duration_ms),
        ),
        (
            "push_joint",
            u64::from(a.push_joint),
            u64::from(b.push_joint),
        ),
        ("name_len", u64::from(a.name_len), u64::from(b.name_len)),
    ];
    ints.into_iter()
        .find(|&(_, x, y)| x != y)
        .map(|(name, ..)| name)
        .or_else(|| {
            floats
                .into_iter()
                .find(|&(_, x, y)| x.to_bits() != y.to_bits())
                .map(|(name, ..)| name)
        })
        .or_else(|| (a.name != b.name).then_some("name"))
}

#[cfg(test)]
mod mode_words {
    use super::*;

    #[test]
    fn every_mode_reads_back_from_the_word_it_prints_and_other_words_are_refused() {
        for mode in Mode::ALL {
            assert_eq!(mode.to_string().parse::<Mode>(), Ok(mode));
            assert_eq!(Mode::from_code(mode.code()), Some(mode));
        }
        let words: Vec<String> = Mode::ALL.iter().map(ToString::to_string).collect();
        assert_eq!(words, ["learn", "replay", "hold", "teach"]);
        for bad in ["", "Learn", "play", "hold "] {
            let e = bad.parse::<Mode>().unwrap_err();
            assert_eq!(e, UnknownMode(bad.to_owned()));
            assert!(
                e.to_string().contains("learn, replay, hold or teach"),
                "{e}"
            );
        }
    }
}
