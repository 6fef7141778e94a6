//! Frequency ratios between a DOF and its clock's fundamental, as the small fractions that
//! frequency-locked movements have (a figure-8's y at 2:1 of its x).

use std::fmt;

/// A DOF's frequency as `num`/`den` times its clock's fundamental.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ratio {
    /// Numerator, ≥ 1.
    pub num: u32,
    /// Denominator, 1..=[`MAX_DENOMINATOR`].
    pub den: u32,
}

/// The largest denominator a ratio is read with.
pub const MAX_DENOMINATOR: u32 = 4;

/// The largest numerator: a DOF at most this many times faster than the fundamental.
pub const MAX_NUMERATOR: u32 = 16;

/// A measured ratio within this relative distance of a fraction is that fraction.
pub const TOLERANCE: f64 = 0.04;

impl Ratio {
    /// The fraction with the smallest denominator within [`TOLERANCE`] of `x`, if any.
    pub fn nearest(x: f64) -> Option<Self> {
        if !(x.is_finite() && x > 0.0) {
            return None;
        }
        (1..=MAX_DENOMINATOR).find_map(|den| {
            let num = (x * den as f64).round();
            (num >= 1.0
                && num <= MAX_NUMERATOR as f64
                && (num / den as f64 / x - 1.0).abs() < TOLERANCE)
                .then_some(Self {
                    num: num as u32,
                    den,
                })
        })
    }

    /// The ratio's value, num/den.
    pub fn value(self) -> f64 {
        f64::from(self.num) / f64::from(self.den)
    }
}

impl fmt::Display for Ratio {
    /// `num:den`, as in "y 2:1".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.num, self.den)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measured_ratios_read_as_the_smallest_fraction_near_them() {
        assert_eq!(Ratio::nearest(1.016), Some(Ratio { num: 1, den: 1 }));
        assert_eq!(Ratio::nearest(2.03), Some(Ratio { num: 2, den: 1 }));
        assert_eq!(Ratio::nearest(1.49), Some(Ratio { num: 3, den: 2 }));
        assert_eq!(Ratio::nearest(0.75), Some(Ratio { num: 3, den: 4 }));
        assert_eq!(Ratio::nearest(4.0 / 3.0), Some(Ratio { num: 4, den: 3 }));
        assert_eq!(Ratio::nearest(2.0).unwrap().to_string(), "2:1");
        // Between fractions (1.18 is 7 % from 1 and 5.6 % from 5/4), or not a ratio at all.
        assert_eq!(Ratio::nearest(1.18), None);
        assert_eq!(Ratio::nearest(f64::NAN), None);
        assert_eq!(Ratio::nearest(0.0), None);
    }
}
