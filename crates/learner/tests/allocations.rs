//! The learner allocates nothing after construction: 10 000 ticks of learning, pausing, replay,
//! mode switches and modulation under a counting global allocator.

use rhythm_learner::signals::Signal;
use rhythm_learner::{Learner, LearnerMode, LearnerParams};
use rhythm_testkit::alloc::{Counting, allocations_in, assert_counting};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn no_allocation_per_tick_after_construction() {
    assert_counting();
    for params in [LearnerParams::default(), LearnerParams::paper()] {
        let mut learner = Learner::new(&params, 3).unwrap();
        let mut sample = [0.0; 3];
        let ((), allocated) = allocations_in(|| {
            for k in 0..10_000usize {
                let t = k as f64 * params.dt;
                for (d, s) in sample.iter_mut().enumerate() {
                    *s = Signal::Fig8.value(t + d as f64 * 0.1);
                }
                match k % 2500 {
                    1000 => learner.set_mode(LearnerMode::Replay),
                    1500 => {
                        learner.set_omega(0, 9.0).unwrap();
                        learner.set_goal(1, 0.5).unwrap();
                        learner.set_amplitude(2, 1.5).unwrap();
                    }
                    2000 => learner.set_mode(LearnerMode::Learn),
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
        });
        assert_eq!(allocated, 0, "{allocated} allocations in 10 000 ticks");
    }
}
