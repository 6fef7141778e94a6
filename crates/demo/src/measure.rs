//! What the arm did, measured from the recorded ticks: a periodic signal's frequency and
//! half-width (mean crossings, percentiles), its fundamental's amplitude and phase, and the
//! distance between two phases.

use rhythm_daemon::record::Recorded;
use std::f64::consts::TAU;

/// A periodic signal's figures over a window.
#[derive(Debug, Clone, Copy)]
pub struct Wave {
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Half the 2nd-to-98th percentile span.
    pub half_width: f64,
    /// The first and last upward crossing of the mean (s): whole periods between them.
    pub first: f64,
    /// See `first`.
    pub last: f64,
}

/// Frequency (upward crossings of the mean, with hysteresis, timed by interpolation) and
/// half-width (half the 2nd-to-98th percentile span) of `(t, value)` points.
pub fn wave(points: &[(f64, f64)]) -> Option<Wave> {
    if points.len() < 50 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().map(|p| p.1).sum::<f64>() / n;
    let mut v: Vec<f64> = points.iter().map(|p| p.1).collect();
    v.sort_by(f64::total_cmp);
    let pick = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    let half_width = 0.5 * (pick(0.98) - pick(0.02));
    let band = 0.2 * half_width;
    let mut armed = false;
    let mut crossings = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b.1 < mean - band {
            armed = true;
        }
        if armed && a.1 < mean && b.1 >= mean {
            let s = (mean - a.1) / (b.1 - a.1);
            crossings.push(a.0 + s * (b.0 - a.0));
            armed = false;
        }
    }
    match crossings.as_slice() {
        [first, .., last] => Some(Wave {
            frequency_hz: (crossings.len() - 1) as f64 / (last - first),
            half_width,
            first: *first,
            last: *last,
        }),
        _ => None,
    }
}

/// The fundamental of `(t, value)` points within `[from, to]` (whole periods) at the phase
/// `phi(t)`: its amplitude and phase, from Σ v·e^{−iφ(t)} (a sharp stroke's harmonics, which a
/// learned movement rounds off, do not count).
pub fn fundamental(
    points: &[(f64, f64)],
    phi: impl Fn(f64) -> f64,
    from: f64,
    to: f64,
) -> (f64, f64) {
    let (mut re, mut im, mut n) = (0.0f64, 0.0f64, 0.0f64);
    let inside: Vec<&(f64, f64)> = points.iter().filter(|p| p.0 >= from && p.0 <= to).collect();
    let mean = inside.iter().map(|p| p.1).sum::<f64>() / inside.len().max(1) as f64;
    for &&(t, v) in &inside {
        re += (v - mean) * phi(t).cos();
        im -= (v - mean) * phi(t).sin();
        n += 1.0;
    }
    (2.0 * re.hypot(im) / n.max(1.0), im.atan2(re))
}

/// |a − b| wrapped into [0, π].
pub fn phase_distance(a: f64, b: f64) -> f64 {
    (a - b).rem_euclid(TAU).min((b - a).rem_euclid(TAU))
}

/// The points of channel `pick` of the recorded ticks within `[from_ns, to_ns)`, t in s.
pub fn series(
    ticks: &[Recorded],
    from_ns: u64,
    to_ns: u64,
    pick: impl Fn(&Recorded) -> Option<f64>,
) -> Vec<(f64, f64)> {
    ticks
        .iter()
        .filter(|t| t.time_ns >= from_ns && t.time_ns < to_ns)
        .filter_map(|t| {
            pick(t)
                .filter(|v| v.is_finite())
                .map(|v| (t.time_ns as f64 * 1e-9, v))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_sine_has_its_frequency_half_width_and_phase() {
        let (f, a, p) = (0.8, 0.3, 1.1);
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|k| {
                let t = 0.01 * k as f64;
                (t, a * (TAU * f * t + p).cos())
            })
            .collect();
        let w = wave(&points).unwrap();
        assert!((w.frequency_hz - f).abs() < 1e-3, "{w:?}");
        assert!((w.half_width - a).abs() < 0.01 * a, "{w:?}");
        let (amplitude, phase) = fundamental(&points, |t| TAU * f * t, w.first, w.last);
        assert!((amplitude - a).abs() < 0.01 * a, "{amplitude}");
        assert!(phase_distance(phase, p) < 0.01, "{phase}");
        assert!((phase_distance(0.1, 0.1 + PI) - PI).abs() < 1e-12);
        assert!((phase_distance(-3.0, 3.0) - (TAU - 6.0)).abs() < 1e-12);
    }
}
