//! Serde for numbers that are `null` in JSON when they are not finite, and NaN when read back
//! (the status and the recording's messages write them so).

use serde::{Deserialize, Deserializer, Serializer};

/// A number, `null` when it is not finite.
pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_f64(*x)
    } else {
        s.serialize_none()
    }
}

/// A number, NaN for `null`.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn show(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// A sequence of such numbers.
pub mod seq {
    use serde::{Deserialize, Deserializer, Serializer};

    /// The numbers, `null` where one is not finite.
    pub fn serialize<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(xs.iter().map(|&x| super::show(x)))
    }

    /// The numbers, NaN for `null`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let xs = Vec::<Option<f64>>::deserialize(d)?;
        Ok(xs.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

/// A sequence of optional ranges of such numbers.
pub mod ranges {
    use serde::{Deserialize, Deserializer, Serializer};

    type Range = Option<[f64; 2]>;

    /// The ranges, `null` where one is unknown or a bound not finite.
    pub fn serialize<S: Serializer>(rs: &[Range], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            rs.iter()
                .map(|r| r.map(|[lo, hi]| [super::show(lo), super::show(hi)])),
        )
    }

    /// The ranges, NaN for a `null` bound.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Range>, D::Error> {
        let rs = Vec::<Option<[Option<f64>; 2]>>::deserialize(d)?;
        let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
        Ok(rs
            .into_iter()
            .map(|r| r.map(|[lo, hi]| [nan(lo), nan(hi)]))
            .collect())
    }
}
