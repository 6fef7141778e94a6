//! A fixed-memory histogram of durations (ns), shared by rhythm's two real-time loops — the
//! daemon's 100 Hz loop (period, lateness, execution time, tracking) and the simulated arm's 1 kHz
//! loop (lateness): recording never allocates, percentiles have a bounded relative error.
//!
//! Values below 16 have a bucket each; above, every power of two is split into 16 equal buckets
//! (log-linear, like HdrHistogram with one significant hex digit), so a bucket is never wider than
//! 1/16 of its lower edge. A percentile is reported as its bucket's upper edge capped at the
//! maximum seen: at most 6.25 % above the true value. 976 buckets of 8 bytes cover the whole u64
//! range.

const SUB_BITS: u32 = 4;
const SUB: usize = 1 << SUB_BITS;
const BUCKETS: usize = SUB + (64 - SUB_BITS as usize) * SUB;

/// A log-linear histogram of u64 values; see the module documentation.
#[derive(Clone, PartialEq, Eq)]
pub struct Histogram {
    counts: Box<[u64; BUCKETS]>,
    total: u64,
    max: u64,
    sum: u128,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl core::fmt::Debug for Histogram {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Histogram")
            .field("count", &self.total)
            .field("p50", &self.quantile(0.5))
            .field("max", &self.max)
            .finish()
    }
}

fn bucket_of(value: u64) -> usize {
    if value < SUB as u64 {
        return value as usize;
    }
    let exponent = 63 - value.leading_zeros();
    let mantissa = (value >> (exponent - SUB_BITS)) as usize & (SUB - 1);
    SUB + (exponent - SUB_BITS) as usize * SUB + mantissa
}

fn upper_edge(index: usize) -> u64 {
    if index < SUB {
        return index as u64;
    }
    let exponent = ((index - SUB) / SUB) as u32 + SUB_BITS;
    let mantissa = ((index - SUB) % SUB) as u64;
    let width = 1u64 << (exponent - SUB_BITS);
    ((SUB as u64 + mantissa) << (exponent - SUB_BITS)).wrapping_add(width - 1)
}

/// Percentiles of a histogram, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Percentiles {
    /// Values recorded.
    pub count: u64,
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest value.
    pub max: u64,
}

impl Histogram {
    /// An empty histogram; its buckets are allocated once, here.
    pub fn new() -> Self {
        Self {
            counts: Box::new([0; BUCKETS]),
            total: 0,
            max: 0,
            sum: 0,
        }
    }

    /// Counts one value. Never allocates.
    pub fn record(&mut self, value: u64) {
        self.counts[bucket_of(value)] += 1;
        self.total += 1;
        self.max = self.max.max(value);
        self.sum += u128::from(value);
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The largest value recorded (0 if none).
    pub fn max(&self) -> u64 {
        self.max
    }

    /// The mean of the values recorded (0 if none).
    pub fn mean(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            self.sum as f64 / self.total as f64
        }
    }

    /// The value at quantile `q` in [0, 1] (see the module documentation); 0 if empty.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.total == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (index, &n) in self.counts.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return upper_edge(index).min(self.max);
            }
        }
        self.max
    }

    /// p50, p90, p99, p99.9 and max in one pass over the buckets. Never allocates.
    pub fn percentiles(&self) -> Percentiles {
        let mut out = Percentiles {
            count: self.total,
            max: self.max,
            ..Percentiles::default()
        };
        if self.total == 0 {
            return out;
        }
        let rank = |q: f64| ((q * self.total as f64).ceil() as u64).max(1);
        let ranks = [rank(0.5), rank(0.9), rank(0.99), rank(0.999)];
        let mut values = [self.max; 4];
        let mut next = 0;
        let mut seen = 0;
        for (index, &n) in self.counts.iter().enumerate() {
            if n == 0 {
                continue;
            }
            seen += n;
            while next < 4 && seen >= ranks[next] {
                values[next] = upper_edge(index).min(self.max);
                next += 1;
            }
            if next == 4 {
                break;
            }
        }
        [out.p50, out.p90, out.p99, out.p999] = values;
        out
    }

    /// Forgets every value.
    pub fn clear(&mut self) {
        self.counts.fill(0);
        self.total = 0;
        self.max = 0;
        self.sum = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn buckets_tile_the_range() {
        assert_eq!(bucket_of(0), 0);
        assert_eq!(bucket_of(15), 15);
        assert_eq!(bucket_of(16), 16);
        assert_eq!(bucket_of(u64::MAX), BUCKETS - 1);
        assert_eq!(upper_edge(BUCKETS - 1), u64::MAX);
        for i in 0..BUCKETS - 1 {
            assert_eq!(bucket_of(upper_edge(i)), i);
            assert_eq!(bucket_of(upper_edge(i) + 1), i + 1);
        }
    }

    #[test]
    fn percentiles_of_a_known_distribution() {
        let mut h = Histogram::new();
        assert_eq!(h.quantile(0.5), 0);
        for v in 1..=1000u64 {
            h.record(v * 1000);
        }
        assert_eq!(h.count(), 1000);
        assert_eq!(h.max(), 1_000_000);
        for (q, exact) in [(0.5, 500_000u64), (0.9, 900_000), (0.99, 990_000)] {
            let got = h.quantile(q);
            assert!(
                got >= exact && got as f64 <= exact as f64 * 1.0625,
                "{q}: {got}"
            );
        }
        assert_eq!(h.quantile(1.0), 1_000_000);
        assert!((h.mean() - 500_500.0).abs() < 1e-6);
        h.clear();
        assert_eq!(h.count(), 0);
        assert_eq!(h.quantile(0.99), 0);
    }

    #[test]
    fn percentiles_in_one_pass_agree_with_each_quantile() {
        let mut h = Histogram::new();
        assert_eq!(h.percentiles(), Percentiles::default());
        let mut x = 12_345u64;
        for _ in 0..5000 {
            // A 64-bit LCG: values spread over 0..50 ms.
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            h.record((x >> 33) % 50_000_000);
        }
        let p = h.percentiles();
        for (q, got) in [(0.5, p.p50), (0.9, p.p90), (0.99, p.p99), (0.999, p.p999)] {
            assert_eq!(got, h.quantile(q), "{q}");
        }
        assert_eq!((p.count, p.max), (5000, h.max()));
        h.clear();
        assert_eq!(h.percentiles(), Percentiles::default());
    }

    proptest! {
        #[test]
        fn a_quantile_is_within_a_sixteenth_above_the_true_value(
            mut values in proptest::collection::vec(any::<u64>(), 1..200),
            q in 0.0f64..=1.0,
        ) {
            let mut h = Histogram::new();
            for &v in &values {
                h.record(v);
            }
            values.sort_unstable();
            let rank = ((q * values.len() as f64).ceil() as usize).max(1);
            let exact = values[rank - 1];
            let got = h.quantile(q);
            prop_assert!(got >= exact);
            prop_assert!(got as f64 <= exact as f64 * (1.0 + 1.0 / 16.0) + 1.0);
            prop_assert!(got <= *values.last().unwrap());
        }
    }
}
