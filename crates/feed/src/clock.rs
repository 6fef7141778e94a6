//! Time for the pacing loops: `rhythm_rt`'s [`Clock`] trait, its real [`MonotonicClock`] (whose
//! epoch is the moment it was made) and [`ManualClock`], whose time moves only when told to, for
//! tests that must not sleep.

pub use rhythm_rt::clock::{Clock, ManualClock, MonotonicClock, as_nanos};
