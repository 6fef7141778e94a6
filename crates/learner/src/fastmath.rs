//! `sin_cos` and `exp` for the hot path: table-driven, inlined, accurate to a few ulp.
//!
//! A learning tick needs six `sin_cos` and a dozen `exp`; as libm calls they were half of it.
//! Both functions here reduce their argument exactly onto a table of 64 (resp. 32) points and
//! finish with a short Taylor series whose remainder is below 10⁻¹⁷ on the reduced interval:
//!
//! * sin_cos: x = k·π/32 + r, |r| ≤ π/64; (sin, cos)(x) from (sin, cos)(kπ/32) and (sin, cos)(r).
//! * exp: x = (32 n + j)·ln2/32 + r, |r| ≤ ln2/64; e^x = 2ⁿ · 2^{j/32} · e^r.
//!
//! `exp_branchless` has no table and no branch, so that the kernels' window of them runs on vectors:
//! e^x = 2ⁿ · e^r with |r| ≤ ln2/2 and a longer series.
//!
//! The tables are computed at compile time by `const fn` series, so nothing runs at start-up. The
//! tests compare both functions with `std` over their whole domain; outside it they defer to `std`.

use std::f64::consts::{FRAC_PI_2, LN_2, PI};

/// 1.5·2⁵²: adding and subtracting it rounds a double of magnitude < 2⁵¹ to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// π/2 = PI_2_HI + PI_2_LO to about 10⁻²⁶; PI_2_HI has 33 significant bits, so that k·PI_2_HI/16
/// is exact for |k| < 2²⁰ (Cody–Waite).
const PI_2_HI: f64 = 1.570_796_326_734_125_6;
const PI_2_LO: f64 = 6.077_100_506_506_192e-11;
/// ln 2 = LN2_HI + LN2_LO to about 10⁻²⁶, LN2_HI with 32 significant bits.
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

const _: () = assert!(
    (PI_2_HI + PI_2_LO - FRAC_PI_2).abs() < 1e-15 && (LN2_HI + LN2_LO - LN_2).abs() < 1e-15
);

/// Sum of terms, smallest first (they decrease), to limit rounding.
const fn sum_reversed(terms: &[f64; 30]) -> f64 {
    let mut sum = 0.0;
    let mut k = terms.len();
    while k > 0 {
        k -= 1;
        sum += terms[k];
    }
    sum
}

/// sin and cos of b for |b| ≤ π/4 by their Taylor series to 30 terms, at compile time.
const fn taylor_sin_cos(b: f64) -> (f64, f64) {
    let (mut ts, mut tc) = ([0.0; 30], [0.0; 30]);
    ts[0] = b;
    tc[0] = 1.0;
    let mut k = 1;
    while k < 30 {
        ts[k] = ts[k - 1] * (-b * b / ((2 * k) as f64 * (2 * k + 1) as f64));
        tc[k] = tc[k - 1] * (-b * b / ((2 * k - 1) as f64 * (2 * k) as f64));
        k += 1;
    }
    (sum_reversed(&ts), sum_reversed(&tc))
}

/// (sin, cos)(jπ/32) for j = 0..64, by symmetry from angles in [0, π/4].
const SIN_COS_TABLE: [(f64, f64); 64] = {
    let mut t = [(0.0, 0.0); 64];
    let mut j = 0;
    while j < 64 {
        let quadrant = j / 16;
        let m = j % 16;
        // Angle within the quadrant, m·π/32 in [0, π/2), folded into [0, π/4].
        let (s, c) = if m <= 8 {
            taylor_sin_cos(m as f64 * PI / 32.0)
        } else {
            let (s, c) = taylor_sin_cos((16 - m) as f64 * PI / 32.0);
            (c, s)
        };
        t[j] = match quadrant {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        };
        j += 1;
    }
    t
};

/// 2^{j/32} for j = 0..32, by the Taylor series of e^{j ln2/32} to 30 terms, at compile time.
const EXP2_TABLE: [f64; 32] = {
    let mut t = [0.0; 32];
    let mut j = 0;
    while j < 32 {
        let x = j as f64 * LN_2 / 32.0;
        let mut terms = [0.0; 30];
        terms[0] = 1.0;
        let mut k = 1;
        while k < 30 {
            terms[k] = terms[k - 1] * (x / k as f64);
            k += 1;
        }
        t[j] = sum_reversed(&terms);
        j += 1;
    }
    t
};

/// sin x and cos x for |x| ≤ 10⁴; `std` beyond.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !(-1.0e4..=1.0e4).contains(&x) {
        return x.sin_cos();
    }
    let k = (x * (32.0 / PI) + ROUNDER) - ROUNDER;
    let r = (x - k * (PI_2_HI / 16.0)) - k * (PI_2_LO / 16.0);
    let r2 = r * r;
    // Remainders at |r| = π/64: r¹¹/11! < 10⁻²², r¹⁰/10! < 10⁻¹⁹.
    let sr = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0)))));
    let cr = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0))));
    let (sk, ck) = SIN_COS_TABLE[(k as i64 & 63) as usize];
    (sk * cr + ck * sr, ck * cr - sk * sr)
}

/// e^x for −700 ≤ x ≤ 700; `std` beyond (and for NaN).
#[inline]
pub fn exp(x: f64) -> f64 {
    if !(-700.0..=700.0).contains(&x) {
        return x.exp();
    }
    let k = (x * (32.0 / LN_2) + ROUNDER) - ROUNDER;
    let r = (x - k * (LN2_HI / 32.0)) - k * (LN2_LO / 32.0);
    // Remainder at |r| = ln2/64: r⁷/7! < 4·10⁻¹⁸.
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let k = k as i64;
    // |k >> 5| ≤ 1010 here, so 2ⁿ is a normal number: its exponent field is n + 1023.
    let two_n = f64::from_bits((((k >> 5) + 1023) as u64) << 52);
    p * EXP2_TABLE[(k & 31) as usize] * two_n
}

/// 1/n! for n = 0..=13.
const INVERSE_FACTORIALS: [f64; 14] = {
    let mut t = [1.0; 14];
    let mut n = 1;
    while n < 14 {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

/// e^x for −700 ≤ x ≤ 700 (outside: not e^x), without a table or a branch, so that a loop of
/// them runs on vectors: x = n·ln2 + r with |r| ≤ ln2/2, e^x = 2ⁿ · e^r with e^r by its Taylor
/// series to r¹³ (remainder below 5·10⁻¹⁸), evaluated by Estrin's scheme for a short dependency
/// chain.
#[inline(always)]
pub fn exp_branchless(x: f64) -> f64 {
    let shifted = x * (1.0 / LN_2) + ROUNDER;
    let k = shifted - ROUNDER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let c = &INVERSE_FACTORIALS;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = c[0] + c[1] * r;
    let p23 = c[2] + c[3] * r;
    let p45 = c[4] + c[5] * r;
    let p67 = c[6] + c[7] * r;
    let p89 = c[8] + c[9] * r;
    let p1011 = c[10] + c[11] * r;
    let p1213 = c[12] + c[13] * r;
    let p03 = p01 + p23 * r2;
    let p47 = p45 + p67 * r2;
    let p811 = p89 + p1011 * r2;
    let p07 = p03 + p47 * r4;
    let p813 = p811 + p1213 * r4;
    let p = p07 + p813 * r8;
    // n sits in the low bits of `shifted` (1.5·2⁵² + n): 2ⁿ from its exponent field n + 1023.
    let n = shifted.to_bits().wrapping_sub(ROUNDER.to_bits());
    p * f64::from_bits(n.wrapping_add(1023) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (b.abs().max(f64::MIN_POSITIVE) * f64::EPSILON)
    }

    #[test]
    fn tables_equal_std() {
        // The compile-time series against std on the folded angles m·π/32 ≤ π/4 (std at j·π/32
        // itself carries the rounding of a large argument); the folding is checked end to end by
        // `sin_cos_matches_std_over_its_domain`.
        for m in 0..=8 {
            let (s, c) = taylor_sin_cos(m as f64 * PI / 32.0);
            let (ws, wc) = (m as f64 * PI / 32.0).sin_cos();
            assert!(ulps(s, ws) <= 1.0 && ulps(c, wc) <= 1.0, "m = {m}");
        }
        for (j, &(s, c)) in SIN_COS_TABLE.iter().enumerate() {
            assert!((s * s + c * c - 1.0).abs() <= 2.0 * f64::EPSILON, "j = {j}");
        }
        // Within 2 ulp of std's exp2: each is within 1 ulp of the exact value.
        for (j, &v) in EXP2_TABLE.iter().enumerate() {
            assert!(
                ulps(v, (j as f64 / 32.0).exp2()) <= 2.0,
                "j = {j}: {v} vs {}",
                (j as f64 / 32.0).exp2()
            );
        }
    }

    #[test]
    fn sin_cos_matches_std_over_its_domain() {
        let mut worst = 0.0f64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            // Absolute error: both are bounded by 1 and the learner sums them.
            worst = worst.max((s - ws).abs()).max((c - wc).abs());
        };
        for i in 0..=2_000_000 {
            check(-8.0 + 16.0 * i as f64 / 2e6);
        }
        for i in 0..=100_000 {
            check(-1.0e4 + 2.0e4 * i as f64 / 1e5);
        }
        assert!(worst < 3.0 * f64::EPSILON, "largest error {worst:e}");
        assert_eq!(sin_cos(1e5), 1e5f64.sin_cos());
    }

    #[test]
    fn exp_matches_std_to_a_few_ulps() {
        // The largest error over [−700, 700] and, finely, over the kernels' [−40, 0].
        let worst = |f: fn(f64) -> f64| {
            let wide = (0..=2_000_000).map(|i| -700.0 + 1400.0 * i as f64 / 2e6);
            let fine = (0..=1_000_000).map(|i| -40.0 * i as f64 / 1e6);
            wide.chain(fine)
                .map(|x| ulps(f(x), x.exp()))
                .fold(0.0f64, f64::max)
        };
        let (table, branchless) = (worst(exp), worst(exp_branchless));
        assert!(table < 4.0, "largest error {table} ulp");
        assert!(
            branchless < 4.0,
            "largest error of the branchless exp {branchless} ulp"
        );
        assert_eq!(exp_branchless(0.0), 1.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert!(exp(f64::NAN).is_nan());
    }
}
