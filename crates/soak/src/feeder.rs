//! The soak's input link: a hand-like figure-8 sampled on absolute deadlines and sent as
//! `InputSample` datagrams through a seeded [`FaultInjector`] — drop, duplicate, reorder,
//! jitter — which is what `rhythm sim --faults` does to the robot link, done to the input link.
//!
//! The feeder runs on its own thread at normal priority, as a device feeder would. It wakes every
//! millisecond to hand the injector's due datagrams to the socket (the jitter is up to a few ms),
//! and takes a sample at each sampling instant; a wake-up more than a period late (a host pause)
//! skips the instants it missed, counted, instead of sending a burst, as `rhythm feed synth`
//! does. A sample's `time_ns` is its sampling instant on CLOCK_MONOTONIC: the device clock.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use rhythm_rt::time as rt;
use rhythm_signals::HandMotion;
use rhythm_sim::faults::InjectorStats;
use rhythm_sim::{FaultInjector, FaultProfile, SimTime};
use rhythm_wire::{InputSample, MAX_DATAGRAM, Message};

/// Datagrams the injector can hold in flight.
const IN_FLIGHT: usize = 256;
/// A datagram held back for reordering goes anyway after this long without a successor (as in
/// the simulator's injectors).
const MAX_HOLD: Duration = Duration::from_millis(50);
/// How often the feeder wakes to send what the injector has released.
const POLL_NS: u64 = 1_000_000;

/// What to feed, where, and what to do to it on the way.
#[derive(Debug, Clone)]
pub struct FeedConfig {
    /// The daemon's input address.
    pub to: SocketAddr,
    /// The samples' `device`.
    pub device: u16,
    /// Samples per second.
    pub rate_hz: f64,
    /// The movement (two channels, px).
    pub motion: HandMotion,
    /// The faults of the link.
    pub faults: FaultProfile,
}

/// What the feeder did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct FeedCounts {
    /// Samples taken.
    pub generated: u64,
    /// Sampling instants skipped because the feeder woke more than a period late.
    pub skipped: u64,
    /// Datagrams sent, duplicates included.
    pub sent: u64,
    /// Sends that failed.
    pub send_errors: u64,
    /// What the injector did.
    pub injected: InjectorStats,
}

/// A running feeder.
#[derive(Debug)]
pub struct Feeder {
    stop: Arc<AtomicBool>,
    counts: Arc<Mutex<FeedCounts>>,
    thread: JoinHandle<std::io::Result<()>>,
}

impl Feeder {
    /// Binds a socket and starts feeding on a thread named `rhythm-soak-feed`.
    pub fn start(config: FeedConfig) -> std::io::Result<Feeder> {
        if !(config.rate_hz.is_finite() && (1.0..=1000.0).contains(&config.rate_hz)) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("feed rate {} Hz: expected 1 to 1000", config.rate_hz),
            ));
        }
        let local: SocketAddr = if config.to.ip().is_loopback() {
            ([127, 0, 0, 1], 0).into()
        } else {
            ([0, 0, 0, 0], 0).into()
        };
        let socket = UdpSocket::bind(local)?;
        let stop = Arc::new(AtomicBool::new(false));
        let counts = Arc::new(Mutex::new(FeedCounts::default()));
        let (flag, shared) = (stop.clone(), counts.clone());
        let thread = std::thread::Builder::new()
            .name("rhythm-soak-feed".into())
            .spawn(move || feed(&config, &socket, &flag, &shared))?;
        Ok(Feeder {
            stop,
            counts,
            thread,
        })
    }

    /// What it did so far.
    pub fn counts(&self) -> FeedCounts {
        *self.counts.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stops feeding; returns the final counts, or the socket error that stopped it.
    pub fn stop(self) -> std::io::Result<FeedCounts> {
        self.stop.store(true, Ordering::Relaxed);
        let outcome = self
            .thread
            .join()
            .unwrap_or_else(|_| Err(std::io::Error::other("the feeder panicked")));
        outcome.map(|()| *self.counts.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

/// The sampling instants of a feeder: absolute, on a fixed grid from its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sampler {
    start_ns: u64,
    period_ns: u64,
    next: u64,
}

impl Sampler {
    /// Instants every `period_ns` from `start_ns` (the first one period after it).
    pub fn new(start_ns: u64, period_ns: u64) -> Self {
        Self {
            start_ns,
            period_ns,
            next: 1,
        }
    }

    /// The sampling instant due at `now`, if any, and the instants skipped before it (a wake-up
    /// more than a period late takes only the latest due instant).
    pub fn due(&mut self, now: u64) -> Option<(u64, u64)> {
        let instant = self.start_ns + self.next * self.period_ns;
        if now < instant {
            return None;
        }
        let skipped = (now - instant) / self.period_ns;
        let taken = instant + skipped * self.period_ns;
        self.next += skipped + 1;
        Some((taken, skipped))
    }

    /// Seconds from the start to `instant`.
    pub fn seconds(&self, instant: u64) -> f64 {
        instant.saturating_sub(self.start_ns) as f64 * 1e-9
    }
}

fn feed(
    config: &FeedConfig,
    socket: &UdpSocket,
    stop: &AtomicBool,
    shared: &Mutex<FeedCounts>,
) -> std::io::Result<()> {
    // Only the timer slack: the feeder is an ordinary thread, as a device feeder is.
    let _ = rhythm_rt::sched::make_realtime(&rhythm_rt::Request::default());
    let mut injector: FaultInjector<InputSample> =
        FaultInjector::new(config.faults, IN_FLIGHT, MAX_HOLD);
    let start = rt::monotonic_ns();
    let period_ns = (1e9 / config.rate_hz).round() as u64;
    let mut sampler = Sampler::new(start, period_ns);
    let mut counts = FeedCounts::default();
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut sequence = 0u64;
    let mut wake = start;
    while !stop.load(Ordering::Relaxed) {
        wake += POLL_NS;
        rt::sleep_until(wake);
        let now = rt::monotonic_ns();
        // A late wake-up resumes on the grid after now.
        wake = wake.max(now - now % POLL_NS);
        let since_start = SimTime::from_nanos(now - start);
        if let Some((instant, skipped)) = sampler.due(now) {
            counts.skipped += skipped;
            sequence += 1;
            let xy = config.motion.sample(sampler.seconds(instant));
            let sample = InputSample::new(config.device, sequence, instant, &xy)
                .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
            counts.generated += 1;
            injector.push(sample, since_start);
        }
        while let Some((sample, _)) = injector.pop_due(since_start) {
            let len = sample
                .encode(&mut buf)
                .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
            match socket.send_to(&buf[..len], config.to) {
                Ok(_) => counts.sent += 1,
                Err(_) => counts.send_errors += 1,
            }
        }
        counts.injected = *injector.stats();
        *shared.lock().unwrap_or_else(|e| e.into_inner()) = counts;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn the_sampler_keeps_its_grid_and_skips_what_a_pause_missed() {
        let mut s = Sampler::new(1_000 * MS, 10 * MS);
        assert_eq!(s.due(1_009 * MS), None);
        assert_eq!(s.due(1_010 * MS), Some((1_010 * MS, 0)));
        assert_eq!(s.due(1_011 * MS), None);
        // A 45 ms pause: the instants at 1020..1050 are missed, 1050 is taken.
        assert_eq!(s.due(1_055 * MS), Some((1_050 * MS, 3)));
        assert_eq!(s.due(1_059 * MS), None);
        assert_eq!(s.due(1_060 * MS), Some((1_060 * MS, 0)));
        assert!((s.seconds(1_060 * MS) - 0.06).abs() < 1e-12);
    }

    #[test]
    fn samples_reach_the_socket_through_the_injector() {
        use rhythm_signals::{HandParams, Shape};
        let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
        rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let motion = HandMotion::new(Shape::Figure8, HandParams::default(), 1).unwrap();
        let feeder = Feeder::start(FeedConfig {
            to: rx.local_addr().unwrap(),
            device: 4,
            rate_hz: 200.0,
            motion,
            faults: FaultProfile::default(),
        })
        .unwrap();
        let mut buf = [0u8; MAX_DATAGRAM];
        let mut sequences = Vec::new();
        while sequences.len() < 3 {
            let (n, _) = rx.recv_from(&mut buf).unwrap();
            let s = InputSample::decode(&buf[..n]).unwrap();
            assert_eq!((s.device, s.channel_count), (4, 2));
            sequences.push(s.sequence);
        }
        let counts = feeder.stop().unwrap();
        // Without faults every sample goes out once, in order.
        assert_eq!(sequences[..2], [1, 2]);
        assert!(counts.sent >= 3 && counts.sent <= counts.generated);
        assert_eq!(counts.injected.dropped + counts.injected.duplicated, 0);
    }
}
