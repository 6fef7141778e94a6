//! Fault injection on the simulated link: drop, delay, duplicate and reorder datagrams, on a
//! seeded random stream, in simulated time; and the schedules of loop pauses and external pushes.
//!
//! [`FaultInjector`] sits between the socket and the simulator (for targets) or between the
//! simulator and the socket (for states). Every datagram goes in with its arrival time and comes
//! out when it is due; with every fault off it comes out at once, unchanged, in order. It is
//! pure: no clock and no I/O, the same seed gives the same faults, and it never allocates after
//! construction (its queue has a fixed capacity; a datagram that finds it full is dropped and
//! counted as an overflow).

use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::time::SimTime;

/// What to do to the datagrams of one direction. Ratios are probabilities per datagram.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FaultProfile {
    /// Seed of the random stream.
    pub seed: u64,
    /// Probability that a datagram is lost.
    pub drop: f64,
    /// Probability that a datagram is delivered twice.
    pub duplicate: f64,
    /// Probability that a datagram is held back and delivered right after the next one.
    pub reorder: f64,
    /// Fixed delay added to every datagram.
    pub delay: Duration,
    /// Extra delay, uniform in `[0, jitter]`, added to every datagram (which reorders datagrams
    /// whose delays differ by more than their spacing).
    pub jitter: Duration,
}

impl FaultProfile {
    /// Whether this profile changes anything.
    pub fn is_active(&self) -> bool {
        self.drop > 0.0
            || self.duplicate > 0.0
            || self.reorder > 0.0
            || !self.delay.is_zero()
            || !self.jitter.is_zero()
    }
}

/// What a [`FaultInjector`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct InjectorStats {
    /// Datagrams put in.
    pub offered: u64,
    /// Datagrams dropped on purpose.
    pub dropped: u64,
    /// Extra copies delivered.
    pub duplicated: u64,
    /// Datagrams held back behind the next one.
    pub reordered: u64,
    /// Datagrams lost because the queue was full.
    pub overflow: u64,
}

#[derive(Debug, Clone, Copy)]
struct Entry<T> {
    due: SimTime,
    order: u64,
    item: T,
}

/// A datagram held back to be delivered after the next one.
#[derive(Debug, Clone, Copy)]
struct Held<T> {
    item: T,
    due: SimTime,
    since: SimTime,
}

/// The delay, duplicate, drop and reorder stage of one direction; see the module documentation.
#[derive(Debug, Clone)]
pub struct FaultInjector<T> {
    profile: FaultProfile,
    rng: ChaCha8Rng,
    queue: Vec<Entry<T>>,
    capacity: usize,
    next_order: u64,
    held: Option<Held<T>>,
    /// How long a held-back datagram waits for a successor before it goes anyway.
    max_hold: Duration,
    stats: InjectorStats,
}

impl<T: Copy> FaultInjector<T> {
    /// An injector with room for `capacity` datagrams in flight. A datagram held back for
    /// reordering goes anyway once it has waited `max_hold` without a successor.
    pub fn new(profile: FaultProfile, capacity: usize, max_hold: Duration) -> Self {
        Self {
            profile,
            rng: ChaCha8Rng::seed_from_u64(profile.seed),
            queue: Vec::with_capacity(capacity),
            capacity,
            next_order: 0,
            held: None,
            max_hold,
            stats: InjectorStats::default(),
        }
    }

    /// The profile in force.
    pub fn profile(&self) -> &FaultProfile {
        &self.profile
    }

    /// What it did so far.
    pub fn stats(&self) -> &InjectorStats {
        &self.stats
    }

    /// Datagrams waiting, including one held back.
    pub fn pending(&self) -> usize {
        self.queue.len() + usize::from(self.held.is_some())
    }

    fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.rng.random::<f64>() < p
    }

    fn enqueue(&mut self, item: T, due: SimTime) {
        if self.queue.len() == self.capacity {
            self.stats.overflow += 1;
            return;
        }
        let order = self.next_order;
        self.next_order += 1;
        self.queue.push(Entry { due, order, item });
    }

    /// Puts in a datagram that arrived at `now`.
    pub fn push(&mut self, item: T, now: SimTime) {
        self.stats.offered += 1;
        if !self.profile.is_active() {
            self.enqueue(item, now);
            return;
        }
        if self.chance(self.profile.drop) {
            self.stats.dropped += 1;
            return;
        }
        let jitter = if self.profile.jitter.is_zero() {
            Duration::ZERO
        } else {
            let ns = u64::try_from(self.profile.jitter.as_nanos()).unwrap_or(u64::MAX);
            Duration::from_nanos(self.rng.random_range(0..=ns))
        };
        let due = now + self.profile.delay + jitter;
        // A datagram is held back or duplicated, not both, so that each fault has one effect.
        if self.held.is_none() && self.chance(self.profile.reorder) {
            self.stats.reordered += 1;
            self.held = Some(Held {
                item,
                due,
                since: now,
            });
            return;
        }
        let copies = if self.chance(self.profile.duplicate) {
            self.stats.duplicated += 1;
            2
        } else {
            1
        };
        for _ in 0..copies {
            self.enqueue(item, due);
        }
        if let Some(held) = self.held.take() {
            // Right after this one: never earlier than it.
            self.enqueue(held.item, held.due.max(due));
        }
    }

    /// The next datagram due at `now`, if any, with the time it fell due: the earliest due
    /// first, in arrival order among equals.
    pub fn pop_due(&mut self, now: SimTime) -> Option<(T, SimTime)> {
        if let Some(held) = self.held
            && now.saturating_since(held.since) >= self.max_hold
        {
            self.held = None;
            self.enqueue(held.item, held.due.max(held.since + self.max_hold));
        }
        let (index, _) = self
            .queue
            .iter()
            .enumerate()
            .filter(|(_, e)| e.due <= now)
            .min_by_key(|(_, e)| (e.due, e.order))?;
        let entry = self.queue.swap_remove(index);
        Some((entry.item, entry.due))
    }
}

/// Stops the loop for a while at a fixed interval, as a virtual machine's host does, to
/// exercise the catch-up: `duration` every `every`, the first after one interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PauseSchedule {
    duration: Duration,
    every: Duration,
    next: SimTime,
}

impl PauseSchedule {
    /// `duration` every `every`; never if either is zero.
    pub fn new(duration: Duration, every: Duration) -> Self {
        Self {
            duration,
            every,
            next: SimTime::ZERO + every,
        }
    }

    /// Whether pauses are scheduled at all.
    pub fn is_active(&self) -> bool {
        !self.duration.is_zero() && !self.every.is_zero()
    }

    /// If a pause is due at `now`, how long it lasts; the next one is one interval later.
    pub fn due(&mut self, now: SimTime) -> Option<Duration> {
        if !self.is_active() || now < self.next {
            return None;
        }
        while self.next <= now {
            self.next += self.every;
        }
        Some(self.duration)
    }
}

/// One external push: a constant torque on one joint for a while.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushSpec {
    /// The joint, 0–7 (0–3 right arm, 4–7 left; shoulder pitch, roll, upper-arm yaw, elbow).
    pub joint: u8,
    /// The torque (N·m).
    pub torque: f64,
    /// How long it lasts (ms), 1–10000 like the `Push` command.
    pub duration_ms: u32,
    /// When it first starts, simulated time since start (ms).
    pub at_ms: u64,
    /// Repeats every this many ms after `at_ms`; 0 for once.
    #[serde(default)]
    pub every_ms: u64,
}

/// The configured pushes, fired in simulated time.
#[derive(Debug, Clone, PartialEq)]
pub struct PushSchedule {
    /// Each spec with the time it next fires (None: done).
    entries: Vec<(PushSpec, Option<SimTime>)>,
}

impl PushSchedule {
    /// A schedule of `specs`.
    pub fn new(specs: &[PushSpec]) -> Self {
        Self {
            entries: specs
                .iter()
                .map(|s| (*s, Some(SimTime::from_millis(s.at_ms))))
                .collect(),
        }
    }

    /// The next push due at `now`, with the time it was due; call until `None`.
    pub fn due(&mut self, now: SimTime) -> Option<(PushSpec, SimTime)> {
        for (spec, next) in &mut self.entries {
            if let Some(at) = *next
                && at <= now
            {
                *next = (spec.every_ms > 0).then(|| {
                    let mut t = at;
                    while t <= now {
                        t += Duration::from_millis(spec.every_ms);
                    }
                    t
                });
                return Some((*spec, at));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    fn drain(inj: &mut FaultInjector<u32>, now: SimTime) -> Vec<u32> {
        std::iter::from_fn(|| inj.pop_due(now).map(|(item, _)| item)).collect()
    }

    #[test]
    fn with_no_fault_everything_passes_at_once_in_order() {
        let mut inj = FaultInjector::new(FaultProfile::default(), 8, 50 * MS);
        for i in 0..5 {
            inj.push(i, SimTime::from_millis(3));
        }
        assert_eq!(
            drain(&mut inj, SimTime::from_millis(3)),
            vec![0, 1, 2, 3, 4]
        );
        assert_eq!(inj.stats().offered, 5);
    }

    #[test]
    fn delay_holds_datagrams_until_due() {
        let profile = FaultProfile {
            delay: 20 * MS,
            ..FaultProfile::default()
        };
        let mut inj = FaultInjector::new(profile, 8, 50 * MS);
        inj.push(7, SimTime::from_millis(0));
        assert_eq!(inj.pop_due(SimTime::from_millis(19)), None);
        assert_eq!(
            inj.pop_due(SimTime::from_millis(25)),
            Some((7, SimTime::from_millis(20)))
        );
    }

    #[test]
    fn ratios_are_honoured_and_reproducible() {
        let profile = FaultProfile {
            seed: 42,
            drop: 0.1,
            duplicate: 0.05,
            reorder: 0.05,
            ..FaultProfile::default()
        };
        let run = || {
            let mut inj = FaultInjector::new(profile, 64, 50 * MS);
            let mut out = Vec::new();
            for i in 0..10_000u32 {
                let now = SimTime::from_millis(10 * u64::from(i));
                inj.push(i, now);
                out.extend(drain(&mut inj, now));
            }
            (out, *inj.stats())
        };
        let (out, stats) = run();
        assert_eq!(run().0, out, "same seed, same faults");
        let ratio = |n: u64| n as f64 / 10_000.0;
        assert!((ratio(stats.dropped) - 0.1).abs() < 0.015, "{stats:?}");
        assert!(
            (ratio(stats.duplicated) - 0.9 * 0.95 * 0.05).abs() < 0.01,
            "{stats:?}"
        );
        assert!(
            (ratio(stats.reordered) - 0.9 * 0.05).abs() < 0.01,
            "{stats:?}"
        );
        let swapped = out.windows(2).filter(|w| w[1] < w[0]).count() as u64;
        assert_eq!(
            swapped, stats.reordered,
            "each held datagram comes after its successor"
        );
        let dups = out.windows(2).filter(|w| w[1] == w[0]).count() as u64;
        assert_eq!(dups, stats.duplicated);
        assert_eq!(out.len() as u64, 10_000 - stats.dropped + stats.duplicated);
    }

    #[test]
    fn a_held_datagram_goes_after_max_hold_without_a_successor() {
        let profile = FaultProfile {
            reorder: 1.0,
            ..FaultProfile::default()
        };
        let mut inj = FaultInjector::new(profile, 8, 30 * MS);
        inj.push(1, SimTime::ZERO);
        assert_eq!(inj.pop_due(SimTime::from_millis(29)), None);
        assert_eq!(inj.pending(), 1);
        assert_eq!(
            inj.pop_due(SimTime::from_millis(30)),
            Some((1, SimTime::from_millis(30)))
        );
    }

    #[test]
    fn a_full_queue_drops_and_counts() {
        let profile = FaultProfile {
            delay: 100 * MS,
            ..FaultProfile::default()
        };
        let mut inj = FaultInjector::new(profile, 2, 50 * MS);
        for i in 0..5 {
            inj.push(i, SimTime::ZERO);
        }
        assert_eq!(inj.stats().overflow, 3);
        assert_eq!(drain(&mut inj, SimTime::from_millis(100)), vec![0, 1]);
    }

    #[test]
    fn pauses_come_at_their_interval() {
        let mut p = PauseSchedule::new(50 * MS, 1000 * MS);
        assert_eq!(p.due(SimTime::from_millis(999)), None);
        assert_eq!(p.due(SimTime::from_millis(1000)), Some(50 * MS));
        assert_eq!(p.due(SimTime::from_millis(1001)), None);
        assert_eq!(p.due(SimTime::from_millis(3500)), Some(50 * MS));
        assert_eq!(p.due(SimTime::from_millis(3999)), None);
        assert!(!PauseSchedule::new(Duration::ZERO, MS).is_active());
    }

    #[test]
    fn pushes_fire_once_or_repeat() {
        let once = PushSpec {
            joint: 3,
            torque: 0.5,
            duration_ms: 100,
            at_ms: 10,
            every_ms: 0,
        };
        let repeat = PushSpec {
            joint: 0,
            every_ms: 100,
            at_ms: 50,
            ..once
        };
        let mut s = PushSchedule::new(&[once, repeat]);
        assert_eq!(s.due(SimTime::from_millis(9)), None);
        assert_eq!(s.due(SimTime::from_millis(10)).map(|p| p.0.joint), Some(3));
        assert_eq!(s.due(SimTime::from_millis(10)), None);
        let fired: Vec<_> = (0..400)
            .filter_map(|ms| s.due(SimTime::from_millis(ms)).map(|(_, at)| at))
            .collect();
        assert_eq!(
            fired,
            vec![50, 150, 250, 350]
                .into_iter()
                .map(SimTime::from_millis)
                .collect::<Vec<_>>()
        );
    }
}
