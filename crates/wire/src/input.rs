//! [`InputSample`]: one reading of a demonstration input device (mouse, Wiimote, file, stdin).

use crate::MAX_CHANNELS;
use crate::check;
use crate::codec::RawInputSample;
use crate::error::{Field, ValueError};

/// One reading of up to [`MAX_CHANNELS`] input channels, feeder → daemon.
///
/// Channels `0..channel_count` carry values; bit `i` of `valid_mask` says whether channel `i` has
/// a reading this time (a tracker may lose one). Slots from `channel_count` on, and mask bits
/// from `channel_count` on, are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputSample {
    /// Which device sent the sample; the daemon maps devices to degrees of freedom.
    pub device: u16,
    /// Increments by one per sample from a device, starting at 1; gaps mean lost datagrams.
    pub sequence: u64,
    /// The device's clock when it took the reading, in nanoseconds since an epoch of its own.
    pub time_ns: u64,
    /// How many channels are in use, `0..=MAX_CHANNELS`.
    pub channel_count: u8,
    /// Bit `i` set: channel `i` holds a reading.
    pub valid_mask: u8,
    /// The readings, in the device's units; finite.
    pub channels: [f64; MAX_CHANNELS],
}

impl InputSample {
    /// A sample whose channels are all `values`, all valid.
    pub fn new(
        device: u16,
        sequence: u64,
        time_ns: u64,
        values: &[f64],
    ) -> Result<Self, ValueError> {
        let slots = values.len();
        if slots > MAX_CHANNELS {
            return Err(count_error(slots));
        }
        let mut channels = [0.0; MAX_CHANNELS];
        channels[..slots].copy_from_slice(values);
        let sample = Self {
            device,
            sequence,
            time_ns,
            channel_count: slots as u8,
            valid_mask: used_bits(slots),
            channels,
        };
        sample.validate()?;
        Ok(sample)
    }

    /// The channels in use, valid or not.
    pub fn channels(&self) -> &[f64] {
        &self.channels[..usize::from(self.channel_count).min(MAX_CHANNELS)]
    }

    /// Channel `i`'s reading, if it is in use and valid.
    pub fn value(&self, i: usize) -> Option<f64> {
        let valid = i < usize::from(self.channel_count) && self.valid_mask >> i & 1 == 1;
        valid.then(|| self.channels[i])
    }

    /// Checks the rules of the type's documentation.
    pub fn validate(&self) -> Result<(), ValueError> {
        let count = usize::from(self.channel_count);
        if count > MAX_CHANNELS {
            return Err(count_error(count));
        }
        let stray = self.valid_mask & !used_bits(count);
        if stray != 0 {
            return Err(ValueError::UndefinedBits {
                field: Field::new("valid_mask"),
                bits: u32::from(stray),
            });
        }
        check::finite_all("channels", &self.channels[..count])?;
        check::zero_from("channels", &self.channels, count)
    }

    pub(crate) fn to_raw(self) -> RawInputSample {
        RawInputSample {
            device: self.device,
            channel_count: self.channel_count,
            valid_mask: self.valid_mask,
            sequence: self.sequence,
            time_ns: self.time_ns,
            channels: self.channels,
        }
    }

    pub(crate) fn from_raw(raw: RawInputSample) -> Self {
        Self {
            device: raw.device,
            sequence: raw.sequence,
            time_ns: raw.time_ns,
            channel_count: raw.channel_count,
            valid_mask: raw.valid_mask,
            channels: raw.channels,
        }
    }
}

/// The mask with the low `count` bits set, `count <= 8`.
const fn used_bits(count: usize) -> u8 {
    ((1u16 << count) - 1) as u8
}

fn count_error(count: usize) -> ValueError {
    ValueError::IntRange {
        field: Field::new("channel_count"),
        value: count as u64,
        min: 0,
        max: MAX_CHANNELS as u64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_marks_every_channel_valid() {
        let s = InputSample::new(3, 7, 11, &[1.0, -2.5]).unwrap();
        assert_eq!((s.channel_count, s.valid_mask), (2, 0b11));
        assert_eq!(s.channels(), &[1.0, -2.5]);
        assert_eq!((s.value(1), s.value(2)), (Some(-2.5), None));
        assert_eq!(
            InputSample::new(0, 0, 0, &[0.0; 8]).unwrap().valid_mask,
            0xff
        );
    }

    #[test]
    fn invalid_channels_have_no_value() {
        let mut s = InputSample::new(0, 1, 0, &[1.0, 2.0, 3.0]).unwrap();
        s.valid_mask = 0b101;
        assert_eq!(s.validate(), Ok(()));
        assert_eq!(
            [s.value(0), s.value(1), s.value(2)],
            [Some(1.0), None, Some(3.0)]
        );
    }

    #[test]
    fn each_rule_is_enforced() {
        let ok = InputSample::new(0, 1, 0, &[1.0, 2.0]).unwrap();
        let count = |c: usize| ValueError::IntRange {
            field: Field::new("channel_count"),
            value: c as u64,
            min: 0,
            max: 8,
        };
        assert_eq!(InputSample::new(0, 0, 0, &[0.0; 9]), Err(count(9)));
        type Spoil = fn(&mut InputSample);
        let cases: [(Spoil, ValueError); 5] = [
            (|s| s.channel_count = 9, count(9)),
            (
                |s| s.valid_mask = 0b100,
                ValueError::UndefinedBits {
                    field: Field::new("valid_mask"),
                    bits: 0b100,
                },
            ),
            (
                |s| s.channels[1] = f64::NAN,
                ValueError::NonFinite {
                    field: Field::at("channels", 1),
                },
            ),
            (
                |s| s.channels[0] = f64::NEG_INFINITY,
                ValueError::NonFinite {
                    field: Field::at("channels", 0),
                },
            ),
            (
                |s| s.channels[7] = -0.0,
                ValueError::UnusedNotZero {
                    field: Field::at("channels", 7),
                },
            ),
        ];
        for (spoil, error) in cases {
            let mut s = ok;
            spoil(&mut s);
            assert_eq!(s.validate(), Err(error));
        }
    }
}
