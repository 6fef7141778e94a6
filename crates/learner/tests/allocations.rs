//! The learner allocates nothing after construction: 10 000 ticks of learning, pausing, replay,
//! mode switches and modulation under a counting global allocator.

use rhythm_learner::signals::Signal;
use rhythm_learner::{Learner, LearnerParams, Mode};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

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
fn no_allocation_per_tick_after_construction() {
    // The counter must see an allocation when there is one.
    COUNTING.with(|c| c.set(true));
    let probe = ALLOCATIONS.load(Ordering::Relaxed);
    drop(std::hint::black_box(vec![1u8; 16]));
    assert!(
        ALLOCATIONS.load(Ordering::Relaxed) > probe,
        "the counting allocator counts nothing"
    );
    COUNTING.with(|c| c.set(false));
    for params in [LearnerParams::default(), LearnerParams::paper()] {
        let mut learner = Learner::new(&params, 3).unwrap();
        let mut sample = [0.0; 3];
        COUNTING.with(|c| c.set(true));
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for k in 0..10_000usize {
            let t = k as f64 * params.dt;
            for (d, s) in sample.iter_mut().enumerate() {
                *s = Signal::Fig8.value(t + d as f64 * 0.1);
            }
            match k % 2500 {
                1000 => learner.set_mode(Mode::Replay),
                1500 => {
                    learner.set_omega(0, 9.0).unwrap();
                    learner.set_goal(1, 0.5).unwrap();
                    learner.set_amplitude(2, 1.5).unwrap();
                }
                2000 => learner.set_mode(Mode::Learn),
                _ => {}
            }
            let demo = if k % 2500 > 2300 {
                None
            } else {
                Some(&sample[..])
            };
            learner.step(demo).unwrap();
            assert!(learner.step(Some(&[f64::NAN, 0.0, 0.0])).is_err());
        }
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        COUNTING.with(|c| c.set(false));
        assert_eq!(
            after - before,
            0,
            "{} allocations in 10 000 ticks",
            after - before
        );
    }
}
