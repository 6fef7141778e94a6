//! Value checks shared by the datagram types.

use crate::error::{Field, ValueError};

/// Every element of the array field `name` is finite.
pub(crate) fn finite_all(name: &'static str, values: &[f64]) -> Result<(), ValueError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(ValueError::NonFinite {
            field: Field::at(name, i),
        }),
        None => Ok(()),
    }
}

/// Elements `from..` of the array field `name` are unused and +0.0, so each value has one
/// encoding.
pub(crate) fn zero_from(name: &'static str, values: &[f64], from: usize) -> Result<(), ValueError> {
    let unused = values.get(from..).unwrap_or_default();
    match unused.iter().position(|v| v.to_bits() != 0) {
        Some(i) => Err(ValueError::UnusedNotZero {
            field: Field::at(name, from + i),
        }),
        None => Ok(()),
    }
}

/// The scalar field `name` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, ValueError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ValueError::NonFinite {
            field: Field::new(name),
        })
    }
}
