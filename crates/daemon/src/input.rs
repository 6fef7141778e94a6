//! Demonstration input: the recent samples of each device in fixed memory, their device clocks
//! mapped onto the daemon's, and the demonstration's value at any learner tick, interpolated
//! between the samples on either side or held from the newest.
//!
//! **Clocks.** A sample carries its device's clock (`time_ns`, any epoch). Its daemon time is
//! `time_ns + offset`, where the offset is the smallest `arrival − time_ns` seen in the last two
//! seconds (a block-minimum filter: eight blocks of 250 ms). The smallest offset belongs to the
//! sample that travelled fastest, so samples delayed in a socket buffer by a host pause, or by
//! jitter, keep their true place in time; a lasting change of latency or a clock step is followed
//! within two seconds.
//!
//! **Order.** Each device's samples are kept sorted by device time, whatever order they arrive
//! in, so after a pause the buffered samples are learned in the order they were taken.
//! Duplicates are dropped; a device whose clock goes back by more than a second has restarted
//! and its history is forgotten.
//!
//! **Value at a tick.** For each DOF: linear interpolation between the newest sample at or
//! before the tick and the oldest after it (channels marked invalid in a sample are skipped);
//! if none is after it, or the next is more than `stale` later (a pause, never bridged), the
//! newest is held while it is younger than `stale`; beyond that, or before a device's first
//! sample, there is no demonstration. Values stay in the device's units;
//! [`crate::range`] normalises them.

use std::collections::VecDeque;

use rhythm_wire::{InputSample, MAX_CHANNELS};

use crate::config::InputConfig;

const BLOCK_NS: u64 = 250_000_000;
const BLOCKS: usize = 8;
/// A device clock that goes back by more than this means the device restarted.
const RESTART_NS: u64 = 1_000_000_000;

/// The smallest `arrival − device time` over the last `BLOCKS` blocks of arrival time.
#[derive(Debug, Clone)]
struct OffsetFilter {
    blocks: [i64; BLOCKS],
    filled: usize,
    next: usize,
    current: i64,
    block_start: u64,
    started: bool,
}

impl OffsetFilter {
    fn new() -> Self {
        Self {
            blocks: [0; BLOCKS],
            filled: 0,
            next: 0,
            current: 0,
            block_start: 0,
            started: false,
        }
    }

    fn update(&mut self, arrival: u64, device: u64) {
        let offset = arrival.wrapping_sub(device) as i64;
        if !self.started {
            *self = Self::new();
            self.started = true;
            self.current = offset;
            self.block_start = arrival;
            return;
        }
        if arrival.saturating_sub(self.block_start) >= BLOCK_NS {
            self.blocks[self.next] = self.current;
            self.next = (self.next + 1) % BLOCKS;
            self.filled = (self.filled + 1).min(BLOCKS - 1);
            self.current = offset;
            self.block_start = arrival;
        } else {
            self.current = self.current.min(offset);
        }
    }

    fn offset(&self) -> i64 {
        // The last `filled` completed blocks, wherever the ring's write position is.
        (1..=self.filled)
            .map(|k| self.blocks[(self.next + BLOCKS - k) % BLOCKS])
            .fold(self.current, i64::min)
    }
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    device_ns: u64,
    sequence: u64,
    valid: u8,
    values: [f64; MAX_CHANNELS],
}

#[derive(Debug, Clone)]
struct Device {
    id: u16,
    ring: VecDeque<Entry>,
    capacity: usize,
    clock: OffsetFilter,
}

impl Device {
    fn to_daemon(&self, device_ns: u64) -> u64 {
        device_ns.wrapping_add(self.clock.offset() as u64)
    }

    fn to_device(&self, daemon_ns: u64) -> u64 {
        daemon_ns.wrapping_sub(self.clock.offset() as u64)
    }

    fn newest(&self) -> Option<&Entry> {
        self.ring.back()
    }
}

#[derive(Debug, Clone, Copy)]
struct DofRef {
    device: usize,
    channel: usize,
}

/// Counts of what happened to input samples that decoded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InputCounters {
    /// Samples taken into a device's buffer.
    pub accepted: u64,
    /// Samples of a device no DOF reads.
    pub unknown_device: u64,
    /// Samples already held (same sequence or same device time).
    pub duplicates: u64,
    /// Samples that arrived after the learner tick they belong to had run.
    pub late: u64,
    /// Devices that restarted (their clock went back by more than a second).
    pub restarts: u64,
    /// Learner ticks whose value was held from the newest sample rather than interpolated.
    pub held: u64,
}

/// Whether there is a demonstration at a tick, and why not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presence {
    /// Every DOF has a value, interpolated between samples.
    Interpolated,
    /// Every DOF has a value, some held from the newest sample.
    Held,
    /// A device's newest sample is older than `stale`.
    Stale,
    /// A device has not sent a sample yet (or not one before this tick).
    NoData,
}

impl Presence {
    /// Whether the learner gets a demonstration.
    pub fn present(self) -> bool {
        matches!(self, Presence::Interpolated | Presence::Held)
    }

    /// A short word for status and recordings.
    pub fn as_str(self) -> &'static str {
        match self {
            Presence::Interpolated => "interpolated",
            Presence::Held => "held",
            Presence::Stale => "stale",
            Presence::NoData => "none",
        }
    }
}

/// The demonstration input of every device the DOF read.
#[derive(Debug, Clone)]
pub struct Inputs {
    devices: Vec<Device>,
    dofs: Vec<DofRef>,
    stale_ns: u64,
    consumed: Option<u64>,
    /// What happened to the samples.
    pub counters: InputCounters,
}

impl Inputs {
    /// Buffers for the devices `config.dofs` read. All memory is allocated here.
    pub fn new(config: &InputConfig) -> Self {
        let mut devices: Vec<Device> = Vec::new();
        let mut dofs = Vec::with_capacity(config.dofs.len());
        for d in &config.dofs {
            let index = match devices.iter().position(|x| x.id == d.device) {
                Some(i) => i,
                None => {
                    devices.push(Device {
                        id: d.device,
                        ring: VecDeque::with_capacity(config.buffer),
                        capacity: config.buffer,
                        clock: OffsetFilter::new(),
                    });
                    devices.len() - 1
                }
            };
            dofs.push(DofRef {
                device: index,
                channel: usize::from(d.channel),
            });
        }
        Self {
            devices,
            dofs,
            stale_ns: (config.stale_ms * 1e6) as u64,
            consumed: None,
            counters: InputCounters::default(),
        }
    }

    /// Number of DOF.
    pub fn n_dof(&self) -> usize {
        self.dofs.len()
    }

    /// Takes a decoded sample that arrived at daemon time `arrival`. Never allocates.
    pub fn push(&mut self, arrival: u64, sample: &InputSample) {
        let Some(device) = self.devices.iter_mut().find(|d| d.id == sample.device) else {
            self.counters.unknown_device += 1;
            return;
        };
        if let Some(newest) = device.newest()
            && newest.device_ns.saturating_sub(sample.time_ns) > RESTART_NS
        {
            device.ring.clear();
            device.clock.started = false;
            self.counters.restarts += 1;
        }
        // Sorted by device time: find the place from the newest end (the usual place).
        let position = device
            .ring
            .iter()
            .rposition(|e| e.device_ns <= sample.time_ns)
            .map_or(0, |i| i + 1);
        let duplicate = |e: Option<&Entry>| {
            e.is_some_and(|e| e.sequence == sample.sequence || e.device_ns == sample.time_ns)
        };
        if duplicate(position.checked_sub(1).and_then(|i| device.ring.get(i)))
            || duplicate(device.ring.get(position))
        {
            self.counters.duplicates += 1;
            return;
        }
        device.clock.update(arrival, sample.time_ns);
        let count = usize::from(sample.channel_count).min(MAX_CHANNELS);
        let entry = Entry {
            device_ns: sample.time_ns,
            sequence: sample.sequence,
            valid: sample.valid_mask & (((1u16 << count) - 1) as u8),
            values: sample.channels,
        };
        if device.ring.len() == device.capacity {
            if position == 0 {
                // Older than everything kept, in a full buffer: nothing to learn from it.
                self.counters.late += 1;
                return;
            }
            device.ring.pop_front();
            device.ring.insert(position - 1, entry);
        } else {
            device.ring.insert(position, entry);
        }
        if let Some(consumed) = self.consumed
            && device.to_daemon(sample.time_ns) < consumed
        {
            self.counters.late += 1;
        }
        self.counters.accepted += 1;
    }

    /// The demonstration at daemon time `t`, in the devices' units, into `out[..n_dof]`; marks
    /// `t` as consumed (later samples before it count as late). Never allocates.
    pub fn sample_at(&mut self, t: u64, out: &mut [f64]) -> Presence {
        self.consumed = Some(t);
        let mut presence = Presence::Interpolated;
        for (k, dof) in self.dofs.iter().enumerate() {
            let device = &self.devices[dof.device];
            let tau = device.to_device(t);
            let bit = 1u8 << dof.channel;
            let mut after: Option<&Entry> = None;
            let mut before: Option<&Entry> = None;
            for e in device.ring.iter().rev() {
                if e.valid & bit == 0 {
                    continue;
                }
                if e.device_ns > tau {
                    after = Some(e);
                } else {
                    before = Some(e);
                    break;
                }
            }
            let raw = match (before, after) {
                // A gap longer than `stale` is a pause (a lifted pen, a lost device), never
                // bridged: the newest sample before it is held, then the DOF is stale.
                (Some(a), Some(b)) if b.device_ns - a.device_ns > self.stale_ns => {
                    if tau - a.device_ns <= self.stale_ns {
                        presence = Presence::Held;
                        a.values[dof.channel]
                    } else {
                        return Presence::Stale;
                    }
                }
                (Some(a), Some(b)) => {
                    let span = (b.device_ns - a.device_ns) as f64;
                    let s = (tau - a.device_ns) as f64 / span;
                    let (va, vb) = (a.values[dof.channel], b.values[dof.channel]);
                    va + (vb - va) * s
                }
                (Some(a), None) if tau - a.device_ns <= self.stale_ns => {
                    presence = Presence::Held;
                    a.values[dof.channel]
                }
                (Some(_), None) => return Presence::Stale,
                (None, _) => return Presence::NoData,
            };
            out[k] = raw;
        }
        if presence == Presence::Held {
            self.counters.held += 1;
        }
        presence
    }

    /// How old the stalest device's newest sample is at daemon time `now` (ns); `None` before
    /// every device has sent one.
    pub fn age(&self, now: u64) -> Option<u64> {
        self.devices
            .iter()
            .map(|d| {
                d.newest()
                    .map(|e| now.saturating_sub(d.to_daemon(e.device_ns)))
            })
            .try_fold(0u64, |acc, a| a.map(|a| acc.max(a)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DofSource;

    const MS: u64 = 1_000_000;

    fn config() -> InputConfig {
        InputConfig {
            dofs: vec![
                DofSource {
                    name: "x".into(),
                    device: 3,
                    channel: 0,
                    min: None,
                    max: None,
                },
                DofSource {
                    name: "y".into(),
                    device: 3,
                    channel: 1,
                    min: None,
                    max: None,
                },
            ],
            buffer: 8,
            ..InputConfig::default()
        }
    }

    fn sample(seq: u64, t: u64, x: f64, y: f64) -> InputSample {
        InputSample::new(3, seq, t, &[x, y]).unwrap()
    }

    #[test]
    fn interpolates_between_samples_in_device_time_order() {
        let mut inputs = Inputs::new(&config());
        let epoch = 5_000 * MS; // the device's clock is 5 s behind the daemon's
        // Arrive out of order, one of them late: their device times order them.
        inputs.push(epoch + 10 * MS + 100, &sample(1, 10 * MS, 0.0, 0.0));
        inputs.push(epoch + 31 * MS, &sample(3, 30 * MS, 100.0, 1.0));
        inputs.push(epoch + 45 * MS, &sample(2, 20 * MS, 50.0, 0.5));
        let mut out = [0.0; 2];
        // Offset = 5 s + 100 ns: daemon 5.025 s + 100 ns is device 25 ms.
        assert_eq!(
            inputs.sample_at(epoch + 25 * MS + 100, &mut out),
            Presence::Interpolated
        );
        assert!(
            (out[0] - 75.0).abs() < 1e-12 && (out[1] - 0.75).abs() < 1e-12,
            "{out:?}"
        );
        // After the newest: held while younger than stale (200 ms), then stale.
        assert_eq!(inputs.sample_at(epoch + 130 * MS, &mut out), Presence::Held);
        assert_eq!(out, [100.0, 1.0]);
        assert_eq!(
            inputs.sample_at(epoch + 231 * MS, &mut out),
            Presence::Stale
        );
        // Before the first sample: no demonstration.
        assert_eq!(inputs.sample_at(epoch + 5 * MS, &mut out), Presence::NoData);
        assert_eq!(inputs.counters.accepted, 3);
        assert_eq!(inputs.age(epoch + 60 * MS), Some(30 * MS - 100));
    }

    #[test]
    fn duplicates_unknown_devices_and_restarts_are_counted() {
        let mut inputs = Inputs::new(&config());
        inputs.push(10 * MS, &sample(1, 10 * MS, 1.0, 0.0));
        inputs.push(11 * MS, &sample(1, 10 * MS, 1.0, 0.0));
        inputs.push(11 * MS, &InputSample::new(9, 1, 0, &[1.0]).unwrap());
        assert_eq!(inputs.counters.duplicates, 1);
        assert_eq!(inputs.counters.unknown_device, 1);
        inputs.push(3000 * MS, &sample(2, 2000 * MS, 1.0, 0.0));
        inputs.push(3001 * MS, &sample(1, 5 * MS, 1.0, 0.0));
        assert_eq!(inputs.counters.restarts, 1);
        assert_eq!(inputs.age(3001 * MS), Some(0));
    }

    #[test]
    fn a_gap_longer_than_stale_is_a_pause_not_a_ramp() {
        let mut inputs = Inputs::new(&config());
        // A pen lifted at (0, 0) after 10 ms and put down at (100, 1) 500 ms later.
        inputs.push(0, &sample(1, 0, 0.0, 0.0));
        inputs.push(10 * MS, &sample(2, 10 * MS, 0.0, 0.0));
        inputs.push(510 * MS, &sample(3, 510 * MS, 100.0, 1.0));
        inputs.push(520 * MS, &sample(4, 520 * MS, 100.0, 1.0));
        let mut out = [7.0; 2];
        // Held from the lift while younger than stale, then stale, never between the two.
        assert_eq!(inputs.sample_at(150 * MS, &mut out), Presence::Held);
        assert_eq!(out, [0.0, 0.0]);
        assert_eq!(inputs.sample_at(505 * MS, &mut out), Presence::Stale);
        assert_eq!(out, [0.0, 0.0]);
        // Within a stroke, interpolated as ever.
        assert_eq!(inputs.sample_at(515 * MS, &mut out), Presence::Interpolated);
        assert_eq!(out, [100.0, 1.0]);
    }

    #[test]
    fn invalid_channels_are_skipped_and_the_buffer_is_bounded() {
        let mut inputs = Inputs::new(&config());
        let capacity = inputs.devices[0].ring.capacity();
        inputs.push(0, &sample(1, 0, 0.0, -1.0));
        let mut lost = sample(2, 10 * MS, 100.0, 1.0);
        lost.valid_mask = 0b01; // y lost by the tracker
        inputs.push(10 * MS, &lost);
        inputs.push(20 * MS, &sample(3, 20 * MS, 100.0, 1.0));
        let mut out = [0.0; 2];
        inputs.sample_at(10 * MS, &mut out);
        assert_eq!(out, [100.0, 0.0]); // y interpolated between 0 and 20 ms
        for k in 4..40 {
            inputs.push(k * 10 * MS, &sample(k, k * 10 * MS, 0.0, 0.0));
        }
        assert_eq!(inputs.devices[0].ring.len(), 8);
        assert_eq!(
            inputs.devices[0].ring.capacity(),
            capacity,
            "the buffer never grows"
        );
    }

    #[test]
    fn the_clock_offset_is_the_fastest_recent_transit() {
        let mut f = OffsetFilter::new();
        f.update(1_000 * MS, 0);
        f.update(1_010 * MS, 15 * MS); // a faster transit: the offset shrinks at once
        assert_eq!(f.offset(), 995 * MS as i64);
        f.update(1_020 * MS, 20 * MS); // a slower one changes nothing
        assert_eq!(f.offset(), 995 * MS as i64);
        // A lasting extra 100 ms of latency is adopted once the old blocks have left the window.
        for k in 1..=40u64 {
            f.update(1_010 * MS + k * 100 * MS, 15 * MS + k * 100 * MS - 100 * MS);
        }
        assert_eq!(f.offset(), 1_095 * MS as i64);
    }
}
