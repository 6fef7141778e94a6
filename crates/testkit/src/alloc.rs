//! Counting what code allocates: install [`Counting`] as the test binary's global allocator,
//! check with [`assert_counting`] that it counts, then measure with [`allocations_in`].
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: rhythm_testkit::alloc::Counting = rhythm_testkit::alloc::Counting;
//! ```

pub use rhythm_rt::alloc::Counting;

/// Runs `f` on the calling thread and returns its result with the number of allocator calls
/// (allocations, reallocations and frees) it made; other threads are not counted.
pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, u64) {
    rhythm_rt::alloc::set_counting(true);
    let before = rhythm_rt::alloc::calls();
    let r = f();
    let after = rhythm_rt::alloc::calls();
    rhythm_rt::alloc::set_counting(false);
    (r, after.saturating_sub(before))
}

/// Panics unless the counter sees an allocation that certainly happens: a test that found no
/// allocation must not pass because nothing was counted.
pub fn assert_counting() {
    let ((), n) = allocations_in(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert!(
        n >= 2,
        "the counting allocator counted {n} calls for one allocation and its free: is \
         `#[global_allocator] static A: rhythm_testkit::alloc::Counting = Counting;` declared \
         in this test binary?"
    );
}
