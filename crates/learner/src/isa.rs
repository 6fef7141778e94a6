//! The instruction set the hot loops run on, chosen once at run time: 256-bit AVX where the CPU
//! has AVX2, baseline x86-64 (SSE2) otherwise.
//!
//! Both builds of a loop perform the same IEEE operations in the same order (Rust never fuses a
//! multiply and an add on its own), so they give bit-identical results: the choice changes the
//! speed only. A binary built for baseline x86-64 keeps running on every x86-64.

/// An instruction set a hot loop can be compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// Whatever the binary was compiled for.
    Baseline,
    /// x86-64 with AVX2, as this CPU was seen to have.
    Avx2(Seen),
}

/// Proof that the CPU was seen to have AVX2: only [`Isa::detect`] can make one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Seen(());

impl Isa {
    /// The best instruction set this CPU has.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2(Seen(()));
        }
        Isa::Baseline
    }
}

/// Compiles `$body` (a function of the listed arguments, `#[inline(always)]`) twice, for the
/// baseline and for AVX2, and defines `$name(isa, args…)` that runs the build `isa` asks for.
macro_rules! dispatch {
    ($(#[$doc:meta])* fn $name:ident = $body:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?) => {
        $(#[$doc])*
        #[allow(unsafe_code, reason = "calling the AVX2 build once the CPU was seen to have AVX2")]
        #[allow(clippy::too_many_arguments, reason = "the loop's arguments, passed through")]
        fn $name(isa: $crate::isa::Isa, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[allow(clippy::too_many_arguments, reason = "the loop's arguments, passed through")]
            fn avx2($($arg: $ty),*) $(-> $ret)? {
                $body($($arg),*)
            }
            match isa {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: only `Isa::detect` makes an `Isa::Avx2`, on a CPU that has AVX2.
                $crate::isa::Isa::Avx2(_) => unsafe { avx2($($arg),*) },
                _ => $body($($arg),*),
            }
        }
    };
}
pub(crate) use dispatch;
