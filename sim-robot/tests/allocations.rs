//! The simulation core allocates nothing after construction: targets, steps, pushes, faults,
//! resets, reports and the Status JSON, under a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use rhythm_histogram::Histogram;
use rhythm_robot::RobotModel;
use rhythm_sim::{FaultInjector, FaultProfile, SimParams, Simulator};
use rhythm_wire::{JointState, JointTargets, MAX_DATAGRAM, Message};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Counts only on the thread under test: the test harness allocates on its own threads.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: defers to the system allocator and only counts calls.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn no_allocation_per_step_after_construction() {
    COUNTING.with(|c| c.set(true));
    let probe = ALLOCATIONS.load(Ordering::Relaxed);
    drop(std::hint::black_box(vec![1u8; 16]));
    assert!(
        ALLOCATIONS.load(Ordering::Relaxed) > probe,
        "the counting allocator counts nothing"
    );
    COUNTING.with(|c| c.set(false));

    let model = RobotModel::hoap2();
    let mut sim = Simulator::new(&model, SimParams::default()).unwrap();
    let faults = FaultProfile {
        seed: 5,
        drop: 0.1,
        duplicate: 0.1,
        reorder: 0.1,
        delay: Duration::from_millis(5),
        jitter: Duration::from_millis(5),
    };
    let mut link: FaultInjector<JointTargets> =
        FaultInjector::new(faults, 64, Duration::from_millis(50));
    let mut lateness = Histogram::new();
    let mut buf = [0u8; MAX_DATAGRAM];
    let rest = model.rest_configuration();

    COUNTING.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 1..=3000u64 {
        let mut q = rest;
        q[0] = 0.5 * (k as f64 * 0.01).sin();
        // Targets stop for a while every 10 s, to go through hold and fault.
        if k % 1000 < 900 {
            link.push(
                JointTargets {
                    sequence: k,
                    time_ns: k * 10_000_000,
                    positions: q,
                    velocities: None,
                },
                sim.time(),
            );
        }
        if k % 1000 == 999 {
            sim.reset_faults();
        }
        if k % 300 == 0 {
            sim.push(2, 0.5, Duration::from_millis(50), sim.time());
        }
        for _ in 0..10 {
            while let Some((t, due)) = link.pop_due(sim.time()) {
                sim.on_targets(&t, due);
            }
            sim.step_1ms();
            lateness.record(k * 7);
        }
        let state = sim.next_state();
        let len = state.encode(&mut buf).unwrap();
        assert_eq!(JointState::decode(&buf[..len]).unwrap().sequence, k);
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(false));
    assert_eq!(after - before, 0, "allocations in the loop");
    assert!(
        sim.stats().faults.watchdog > 0 && sim.stats().holds > 0,
        "{:?}",
        sim.stats()
    );
}
