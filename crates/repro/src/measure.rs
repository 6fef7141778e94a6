//! The measurements the figures report: settling times, means and spreads over windows, errors
//! with and without a delay, periods by autocorrelation and spectra by a windowed DFT.

use std::f64::consts::TAU;

/// The indices of `t` in [from, to).
fn window(t: &[f64], from: f64, to: f64) -> std::ops::Range<usize> {
    let a = t.partition_point(|&x| x < from);
    let b = t.partition_point(|&x| x < to);
    a..b.max(a)
}

/// The first time after which |v − target(t)| ≤ tol·|target(t)| holds for every sample in
/// [from, until); None if it does not hold at the end.
pub fn settle_time(
    t: &[f64],
    v: &[f64],
    from: f64,
    until: f64,
    tol: f64,
    target: impl Fn(f64) -> f64,
) -> Option<f64> {
    settle_where(t, from, until, |i| {
        (v[i] - target(t[i])).abs() <= tol * target(t[i]).abs()
    })
}

/// The first time after which |v − target| ≤ tol holds for every sample in [from, until).
pub fn settle_abs(
    t: &[f64],
    v: &[f64],
    from: f64,
    until: f64,
    tol: f64,
    target: f64,
) -> Option<f64> {
    settle_where(t, from, until, |i| (v[i] - target).abs() <= tol)
}

/// The first time after which `ok(i)` holds for every sample i in [from, until).
pub fn settle_where(t: &[f64], from: f64, until: f64, ok: impl Fn(usize) -> bool) -> Option<f64> {
    let mut settled = None;
    for i in window(t, from, until).rev() {
        if ok(i) {
            settled = Some(t[i]);
        } else {
            break;
        }
    }
    settled
}

/// Mean of v over t in [from, to).
pub fn mean(t: &[f64], v: &[f64], from: f64, to: f64) -> f64 {
    let w = window(t, from, to);
    let n = w.len().max(1) as f64;
    v[w].iter().sum::<f64>() / n
}

/// Standard deviation of v over t in [from, to).
pub fn std_dev(t: &[f64], v: &[f64], from: f64, to: f64) -> f64 {
    let m = mean(t, v, from, to);
    let w = window(t, from, to);
    let n = w.len().max(1) as f64;
    (v[w].iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// (min, max) of v over t in [from, to).
pub fn extent(t: &[f64], v: &[f64], from: f64, to: f64) -> (f64, f64) {
    v[window(t, from, to)]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// RMS of a − b over t in [from, to).
pub fn rms_diff(t: &[f64], a: &[f64], b: &[f64], from: f64, to: f64) -> f64 {
    let w = window(t, from, to);
    let n = w.len().max(1) as f64;
    (w.map(|i| (a[i] - b[i]).powi(2)).sum::<f64>() / n).sqrt()
}

/// RMS of v about zero over t in [from, to).
pub fn rms(t: &[f64], v: &[f64], from: f64, to: f64) -> f64 {
    let w = window(t, from, to);
    let n = w.len().max(1) as f64;
    (v[w].iter().map(|x| x * x).sum::<f64>() / n).sqrt()
}

/// The delay, in ticks within −max_lag..=max_lag, by which `y` best follows `demo` over t in
/// [from, to) (y[k] ≈ demo[k − lag]; negative: y leads), and the RMS error at that delay.
pub fn best_lag(
    t: &[f64],
    demo: &[f64],
    y: &[f64],
    from: f64,
    to: f64,
    max_lag: usize,
) -> (isize, f64) {
    let w = window(t, from, to);
    let (start, end) = (
        w.start.max(max_lag),
        w.end.min(demo.len().saturating_sub(max_lag)),
    );
    let n = end.saturating_sub(start).max(1) as f64;
    let max = max_lag as isize;
    (-max..=max)
        .map(|lag| {
            let e = (start..end)
                .map(|k| (y[k] - demo[(k as isize - lag) as usize]).powi(2))
                .sum::<f64>();
            (lag, (e / n).sqrt())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, f64::NAN))
}

/// The period of v over t in [from, to), by autocorrelation: the shortest lag in
/// [min_lag, max_lag] s whose normalised autocorrelation is within 5 % of the highest there.
pub fn period(
    t: &[f64],
    v: &[f64],
    from: f64,
    to: f64,
    dt: f64,
    min_lag: f64,
    max_lag: f64,
) -> f64 {
    let w = window(t, from, to);
    let x = &v[w];
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let centred: Vec<f64> = x.iter().map(|a| a - m).collect();
    let (lo, hi) = (
        (min_lag / dt).round() as usize,
        ((max_lag / dt).round() as usize).min(centred.len() / 2),
    );
    let r: Vec<(usize, f64)> = (lo.max(1)..=hi)
        .map(|lag| {
            let n = centred.len() - lag;
            let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
            for k in 0..n {
                let (a, b) = (centred[k], centred[k + lag]);
                ab += a * b;
                aa += a * a;
                bb += b * b;
            }
            (lag, ab / (aa * bb).sqrt().max(f64::MIN_POSITIVE))
        })
        .collect();
    let best = r.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    // The first local maximum within 5 % of the best: the fundamental, not a multiple of it.
    r.windows(3)
        .find(|w| w[1].1 >= w[0].1 && w[1].1 >= w[2].1 && w[1].1 >= best - 0.05 * best.abs())
        .map_or(f64::NAN, |w| {
            // Parabolic interpolation of the peak.
            let (a, b, c) = (w[0].1, w[1].1, w[2].1);
            let denom = a - 2.0 * b + c;
            let shift = if denom.abs() > 1e-15 {
                0.5 * (a - c) / denom
            } else {
                0.0
            };
            (w[1].0 as f64 + shift) * dt
        })
}

/// The power of v over t in [from, to) at each frequency (Hz), by a Hann-windowed DFT, with
/// the mean removed; normalised so that a unit sine has power 1 at its frequency.
pub fn spectrum(t: &[f64], v: &[f64], from: f64, to: f64, frequencies: &[f64]) -> Vec<f64> {
    let w = window(t, from, to);
    let (t, x) = (&t[w.clone()], &v[w]);
    let n = x.len();
    let m = x.iter().sum::<f64>() / n.max(1) as f64;
    let hann: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (TAU * k as f64 / n as f64).cos())
        .collect();
    let gain: f64 = hann.iter().sum::<f64>() / 2.0;
    frequencies
        .iter()
        .map(|&f| {
            let (mut re, mut im) = (0.0, 0.0);
            for k in 0..n {
                let (s, c) = (TAU * f * t[k]).sin_cos();
                let a = hann[k] * (x[k] - m);
                re += a * c;
                im += a * s;
            }
            (re * re + im * im) / (gain * gain)
        })
        .collect()
}

/// The frequency of the highest peak of a spectrum, refined by a parabola through its
/// neighbours.
pub fn peak(frequencies: &[f64], power: &[f64]) -> f64 {
    let i = power
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |p| p.0);
    if i == 0 || i + 1 >= power.len() {
        return frequencies[i];
    }
    let (a, b, c) = (power[i - 1], power[i], power[i + 1]);
    let denom = a - 2.0 * b + c;
    let shift = if denom.abs() > 0.0 {
        0.5 * (a - c) / denom
    } else {
        0.0
    };
    frequencies[i] + shift * (frequencies[i + 1] - frequencies[i])
}

/// The largest change between consecutive samples of v over t in [from, to).
pub fn largest_step(t: &[f64], v: &[f64], from: f64, to: f64) -> f64 {
    let w = window(t, from, to);
    v[w.start.max(1)..w.end]
        .iter()
        .zip(&v[w.start.max(1) - 1..w.end - 1])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// |a − b| ≤ tol·|b|.
pub fn within(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(seconds: f64, dt: f64) -> Vec<f64> {
        (0..(seconds / dt).round() as usize)
            .map(|k| k as f64 * dt)
            .collect()
    }

    #[test]
    fn settling_of_a_decaying_error() {
        let t = grid(10.0, 0.01);
        let v: Vec<f64> = t.iter().map(|&t| 2.0 + (-t).exp()).collect();
        // e^{−t} ≤ 0.02·2 from t = ln 25 ≈ 3.22.
        let s = settle_time(&t, &v, 0.0, 10.0, 0.02, |_| 2.0).unwrap();
        assert!((s - 25f64.ln()).abs() < 0.011, "{s}");
        assert_eq!(settle_time(&t, &v, 0.0, 10.0, 1e-9, |_| 2.0), None);
    }

    #[test]
    fn lag_period_and_spectrum_of_a_known_signal() {
        let dt = 0.01;
        let t = grid(20.0, dt);
        let f = |t: f64| (TAU * t).sin() + (2.0 * TAU * t).cos();
        let demo: Vec<f64> = t.iter().map(|&t| f(t)).collect();
        let late: Vec<f64> = t.iter().map(|&t| f(t - 3.0 * dt)).collect();
        let (lag, e) = best_lag(&t, &demo, &late, 1.0, 19.0, 10);
        assert_eq!(lag, 3);
        assert!(e < 1e-12);
        let early: Vec<f64> = t.iter().map(|&t| f(t + 2.0 * dt)).collect();
        assert_eq!(best_lag(&t, &demo, &early, 1.0, 19.0, 10).0, -2);
        let p = period(&t, &demo, 0.0, 20.0, dt, 0.2, 3.0);
        assert!((p - 1.0).abs() < 1e-3, "{p}");
        let freqs: Vec<f64> = (1..=300).map(|k| k as f64 * 0.01).collect();
        let power = spectrum(&t, &demo, 0.0, 20.0, &freqs);
        assert!(
            (peak(&freqs, &power) - 1.0).abs() < 0.01 || (peak(&freqs, &power) - 2.0).abs() < 0.01
        );
        let at1 = power[99];
        assert!((at1 - 1.0).abs() < 0.05, "a unit sine has power 1: {at1}");
    }

    #[test]
    fn windows_means_and_steps() {
        let t = grid(1.0, 0.1);
        let v: Vec<f64> = (0..10).map(f64::from).collect();
        assert_eq!(mean(&t, &v, 0.0, 0.45), 2.0);
        assert_eq!(extent(&t, &v, 0.25, 0.65), (3.0, 6.0));
        assert_eq!(largest_step(&t, &v, 0.0, 1.0), 1.0);
        assert!((std_dev(&t, &v, 0.0, 0.25) - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!(within(1.01, 1.0, 0.02) && !within(1.03, 1.0, 0.02));
    }
}
