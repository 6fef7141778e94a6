//! Building [`InputSample`]s: [`Stamper`] numbers a source's samples from 1, and [`sample`] makes
//! one with some channels missing (sent as 0.0 with their valid bit cleared, as the protocol says).

use rhythm_wire::{InputSample, MAX_CHANNELS, ValueError};

/// A sample of `values` with channel `i` valid when bit `i` of `valid_mask` is set. Invalid
/// channels are sent as `+0.0` whatever `values` holds there (it may be NaN); valid ones must be
/// finite.
pub fn sample(
    device: u16,
    sequence: u64,
    time_ns: u64,
    values: &[f64],
    valid_mask: u8,
) -> Result<InputSample, ValueError> {
    let mut sample = InputSample::new(device, sequence, time_ns, &[])?;
    let count = values.len();
    if count > MAX_CHANNELS {
        // Let the wire crate phrase the error.
        return InputSample::new(device, sequence, time_ns, values);
    }
    sample.channel_count = count as u8;
    sample.valid_mask = valid_mask & ((1u16 << count) - 1) as u8;
    for (i, &v) in values.iter().enumerate() {
        sample.channels[i] = if sample.valid_mask >> i & 1 == 1 {
            v
        } else {
            0.0
        };
    }
    sample.validate()?;
    Ok(sample)
}

/// Numbers the samples of one device: 1, 2, 3, … (the protocol's sequence; 0 means none yet).
#[derive(Debug, Clone)]
pub struct Stamper {
    device: u16,
    next: u64,
}

impl Stamper {
    /// Sequences for `device`, from 1.
    pub fn new(device: u16) -> Self {
        Self { device, next: 1 }
    }

    /// The device number stamped on every sample.
    pub fn device(&self) -> u16 {
        self.device
    }

    /// The sequence the next sample will get.
    pub fn next_sequence(&self) -> u64 {
        self.next
    }

    /// The next sample; the sequence advances only when it is valid.
    pub fn stamp(
        &mut self,
        time_ns: u64,
        values: &[f64],
        valid_mask: u8,
    ) -> Result<InputSample, ValueError> {
        let s = sample(self.device, self.next, time_ns, values, valid_mask)?;
        self.next += 1;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_channels_go_as_zero_without_their_bit() {
        let s = sample(2, 5, 7, &[1.5, f64::NAN, -3.0], 0b101).unwrap();
        assert_eq!(s.channels(), &[1.5, 0.0, -3.0]);
        assert_eq!((s.channel_count, s.valid_mask), (3, 0b101));
        assert_eq!(s.value(1), None);
        // Bits beyond the channel count are ignored rather than sent.
        assert_eq!(sample(0, 1, 0, &[1.0], 0xff).unwrap().valid_mask, 1);
        assert!(sample(0, 1, 0, &[f64::INFINITY], 1).is_err());
        assert!(sample(0, 1, 0, &[0.0; 9], 0xff).is_err());
    }

    #[test]
    fn sequences_start_at_one_and_skip_nothing() {
        let mut st = Stamper::new(9);
        assert!(st.stamp(0, &[f64::NAN], 1).is_err());
        let a = st.stamp(10, &[1.0], 1).unwrap();
        let b = st.stamp(20, &[2.0], 1).unwrap();
        assert_eq!((a.sequence, b.sequence, b.device), (1, 2, 9));
    }
}
