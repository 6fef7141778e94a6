//! A fixed-memory histogram of durations (ns) for the loop's period, lateness and execution time:
//! recording never allocates, percentiles have a bounded relative error.
//!
//! Values below 16 have a bucket each; above, every power of two is split into 16 equal buckets
//! (log-linear, like HdrHistogram with one significant hex digit), so a bucket is never wider than
//! 1/16 of its lower edge. A percentile is reported as its bucket's upper edge capped at the
//! maximum seen: at most 6.25 % above the true value. 976 buckets cover the whole u64 range.

const SUB_BITS: u32 = 4;
const SUB: usize = 1 << SUB_BITS;
const BUCKETS: usize = SUB + (64 - SUB_BITS as usize) * SUB;

/// A log-linear histogram of u64 values; see the module documentation.
#[derive(Clone, PartialEq, Eq)]
pub struct Histogram {
    counts: Box<[u64; BUCKETS]>,
    total: u64,
    max: u64,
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
        }
    }

    /// Counts one value. Never allocates.
    pub fn record(&mut self, value: u64) {
        self.counts[bucket_of(value)] += 1;
        self.total += 1;
        self.max = self.max.max(value);
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The largest value recorded (0 if none).
    pub fn max(&self) -> u64 {
        self.max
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn buckets_tile_the_range() {
        assert_eq!(bucket_of(0), 0);
        assert_eq!(bucket_of(16), 16);
        assert_eq!(bucket_of(u64::MAX), BUCKETS - 1);
        assert_eq!(upper_edge(BUCKETS - 1), u64::MAX);
        for i in 0..BUCKETS - 1 {
            assert_eq!(bucket_of(upper_edge(i)), i);
            assert_eq!(bucket_of(upper_edge(i) + 1), i + 1);
        }
    }

    #[test]
    fn percentiles_are_within_a_sixteenth_above_the_truth() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut values: Vec<u64> = (0..5000).map(|_| rng.random_range(0..50_000_000)).collect();
        let mut h = Histogram::new();
        for &v in &values {
            h.record(v);
        }
        values.sort_unstable();
        let p = h.percentiles();
        for (q, got) in [(0.5, p.p50), (0.9, p.p90), (0.99, p.p99), (0.999, p.p999)] {
            let exact = values[((q * values.len() as f64).ceil() as usize).max(1) - 1];
            assert!(
                got >= exact && got as f64 <= exact as f64 * 1.0625 + 1.0,
                "{q}"
            );
            assert_eq!(got, h.quantile(q));
        }
        assert_eq!(p.max, *values.last().unwrap());
        assert_eq!(p.count, 5000);
        h.clear();
        assert_eq!(h.percentiles(), Percentiles::default());
    }
}
