//! The ranges a replay's modulation may take, checked by the daemon before it modulates and by
//! `rhythm ctl` before it sends, so that a value outside them is refused with the range instead
//! of being followed only as far as the arm's limits allow.

use rhythm_wire::Modulation;

/// Ω, rad/s: from 0 (stopped) to 6 Hz, the top of the learner's frequency range.
pub const OMEGA: (f64, f64) = (0.0, std::f64::consts::TAU * 6.0);
/// r, a factor of each DOF's learned amplitude.
pub const R: (f64, f64) = (0.0, 3.0);
/// g, in the daemon's normalised DOF units, where the DOF's configured `[min, max]` is [−1, 1].
pub const G: (f64, f64) = (-1.0, 1.0);

/// The daemon's reply to a modulation outside the ranges.
pub const REFUSED: &str = "a modulation value is out of range: omega 0 to 37.6991 rad/s (6 Hz), \
                           r 0 to 3 (a factor of the learned amplitude), g -1 to 1 (normalised \
                           units); nothing changed";

/// `Ok` if every value given is within its range, else a message naming each value outside and
/// its range.
pub fn check(m: &Modulation) -> Result<(), String> {
    let mut wrong = Vec::new();
    for (key, value, (lo, hi), unit) in [
        ("omega", m.omega, OMEGA, " rad/s"),
        ("r", m.r, R, " (a factor of the learned amplitude)"),
        (
            "g",
            m.g,
            G,
            " (normalised units: the DOF's [min, max] is [-1, 1])",
        ),
    ] {
        if let Some(v) = value
            && !(lo..=hi).contains(&v)
        {
            wrong.push(format!("{key} = {v} is outside {lo} to {hi:.4}{unit}"));
        }
    }
    if wrong.is_empty() {
        Ok(())
    } else {
        Err(wrong.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_outside_their_range_are_named_with_the_range() {
        let m = Modulation {
            omega: Some(200.0),
            r: Some(100.0),
            g: Some(5.0),
        };
        let e = check(&m).unwrap_err();
        assert!(e.contains("omega = 200 is outside 0 to 37.6991"), "{e}");
        assert!(e.contains("r = 100 is outside 0 to 3"), "{e}");
        assert!(e.contains("g = 5 is outside -1 to 1"), "{e}");
        let fine = Modulation {
            omega: Some(12.6),
            r: Some(1.5),
            g: Some(-0.3),
        };
        check(&fine).unwrap();
        check(&Modulation::default()).unwrap();
        // The daemon's reply states the same ranges.
        for (key, (lo, hi)) in [("omega", OMEGA), ("r", R), ("g", G)] {
            assert!(
                REFUSED.contains(&format!(
                    "{key} {lo} to {}",
                    format!("{hi:.4}")
                        .trim_end_matches('0')
                        .trim_end_matches('.')
                )),
                "{key}: {REFUSED}"
            );
        }
    }
}
