//! The soak's CPU load (`rhythm soak --load`): a separate process whose busy threads, at normal
//! priority, keep every core occupied with arithmetic and memory traffic, so that the daemon and
//! the joint server are shown to hold their deadlines on a machine that has no idle time.
//!
//! The worker is the `rhythm` binary itself (`rhythm soak --load-worker`), started by the soak; it
//! stops at its deadline, or as soon as its parent is gone, so it never outlives a soak.

use std::hint::black_box;
use std::time::{Duration, Instant};

/// Bytes each busy thread walks through, to compete for the caches as well as the cores.
const WORKING_SET: usize = 4 << 20;

/// Runs `threads` busy threads until `duration` has passed or the parent process has exited.
pub fn burn(threads: usize, duration: Duration) {
    let parent = std::os::unix::process::parent_id();
    let until = Instant::now() + duration;
    let workers: Vec<_> = (0..threads.max(1))
        .map(|i| {
            std::thread::Builder::new()
                .name(format!("rhythm-load-{i}"))
                .spawn(move || busy(until, parent))
        })
        .collect();
    for w in workers.into_iter().flatten() {
        let _ = w.join();
    }
}

fn busy(until: Instant, parent: u32) {
    let mut memory = vec![0u64; WORKING_SET / 8];
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut i = 0usize;
    while Instant::now() < until && std::os::unix::process::parent_id() == parent {
        // About a millisecond of work between checks.
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // A cache line further each step, wrapping round the working set.
            i = (i + 8) % memory.len();
            memory[i] = memory[i].wrapping_add(x);
        }
        black_box(&memory);
    }
}

/// How many busy threads keep every core of this machine occupied.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burn_ends_at_its_deadline() {
        let start = Instant::now();
        burn(1, Duration::from_millis(20));
        assert!(start.elapsed() >= Duration::from_millis(20));
        assert!(cores() >= 1);
    }
}
