//! A demonstration array (one value per DOF, in `daemon.input.dofs` order) split into the
//! `InputSample` each configured device would have sent, so that the daemon learns it exactly as
//! it learns those devices.

use rhythm_daemon::config::DofSource;
use rhythm_wire::{InputSample, MAX_CHANNELS};

/// Why a demonstration array was refused (it changes nothing).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemoError {
    /// Not one value per DOF.
    #[error("{got} values, expected {expected} (one per daemon.input.dofs, in order)")]
    Length {
        /// Values given.
        got: usize,
        /// DOF configured.
        expected: usize,
    },
    /// A value is NaN or infinite.
    #[error("value {index} is {value}, not a finite number")]
    NotFinite {
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
}

#[derive(Debug, Clone)]
struct Device {
    id: u16,
    /// The DOF each channel carries.
    dof_of: [Option<usize>; MAX_CHANNELS],
    channel_count: u8,
    sequence: u64,
}

/// The split, with each device's sequence counter.
#[derive(Debug, Clone)]
pub struct Demux {
    devices: Vec<Device>,
    n_dof: usize,
}

impl Demux {
    /// A split for `dofs` (validated: channels `0..MAX_CHANNELS`, no channel twice).
    pub fn new(dofs: &[DofSource]) -> Self {
        let mut devices: Vec<Device> = Vec::new();
        for (i, d) in dofs.iter().enumerate() {
            let at = match devices.iter().position(|x| x.id == d.device) {
                Some(at) => at,
                None => {
                    devices.push(Device {
                        id: d.device,
                        dof_of: [None; MAX_CHANNELS],
                        channel_count: 0,
                        sequence: 0,
                    });
                    devices.len() - 1
                }
            };
            let device = &mut devices[at];
            let channel = usize::from(d.channel).min(MAX_CHANNELS - 1);
            device.dof_of[channel] = Some(i);
            device.channel_count = device.channel_count.max(d.channel.saturating_add(1));
        }
        Self {
            devices,
            n_dof: dofs.len(),
        }
    }

    /// The samples of `values` taken at `time_ns`, one per device, into `out` (cleared first).
    /// A refused array leaves `out` empty and the sequence counters as they were.
    pub fn split(
        &mut self,
        values: &[f64],
        time_ns: u64,
        out: &mut Vec<InputSample>,
    ) -> Result<(), DemoError> {
        out.clear();
        if values.len() != self.n_dof {
            return Err(DemoError::Length {
                got: values.len(),
                expected: self.n_dof,
            });
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(DemoError::NotFinite { index, value });
        }
        for device in &mut self.devices {
            device.sequence = device.sequence.wrapping_add(1).max(1);
            let mut channels = [0.0; MAX_CHANNELS];
            let mut valid_mask = 0u8;
            for (c, dof) in device.dof_of.iter().enumerate() {
                if let Some(i) = dof {
                    channels[c] = values[*i];
                    valid_mask |= 1 << c;
                }
            }
            out.push(InputSample {
                device: device.id,
                sequence: device.sequence,
                time_ns,
                channel_count: device.channel_count,
                valid_mask,
                channels,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhythm_wire::Message as _;

    fn dof(name: &str, device: u16, channel: u8) -> DofSource {
        DofSource {
            name: name.into(),
            device,
            channel,
            min: None,
            max: None,
        }
    }

    #[test]
    fn each_value_lands_on_its_device_and_channel() {
        let mut demux = Demux::new(&[dof("x", 1, 0), dof("y", 2, 3), dof("z", 1, 2)]);
        let mut out = Vec::new();
        demux.split(&[0.1, 0.2, 0.3], 55, &mut out).unwrap();
        assert_eq!(out.len(), 2);
        let (a, b) = (&out[0], &out[1]);
        assert_eq!((a.device, a.sequence, a.time_ns), (1, 1, 55));
        assert_eq!((a.channel_count, a.valid_mask), (3, 0b101));
        assert_eq!((a.channels[0], a.channels[2]), (0.1, 0.3));
        assert_eq!((b.device, b.channel_count, b.valid_mask), (2, 4, 0b1000));
        assert_eq!(b.channels[3], 0.2);
        // What a device sends, the wire accepts: encode and decode it.
        let mut buf = [0u8; rhythm_wire::MAX_DATAGRAM];
        for s in &out {
            let n = s.encode(&mut buf).unwrap();
            assert_eq!(&InputSample::decode(&buf[..n]).unwrap(), s);
        }
        demux.split(&[0.0; 3], 65, &mut out).unwrap();
        assert_eq!(out[0].sequence, 2);
    }

    #[test]
    fn a_bad_array_is_refused_and_changes_nothing() {
        let mut demux = Demux::new(&[dof("x", 1, 0), dof("y", 1, 1)]);
        let mut out = Vec::new();
        assert_eq!(
            demux.split(&[1.0], 0, &mut out),
            Err(DemoError::Length {
                got: 1,
                expected: 2
            })
        );
        assert!(matches!(
            demux.split(&[1.0, f64::NAN], 0, &mut out),
            Err(DemoError::NotFinite { index: 1, .. })
        ));
        assert!(out.is_empty());
        demux.split(&[1.0, 2.0], 0, &mut out).unwrap();
        assert_eq!(out[0].sequence, 1);
    }
}
