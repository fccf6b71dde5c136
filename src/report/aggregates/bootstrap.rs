//! The percentile bootstrap, deterministic: a statistic's (1 - alpha) interval is the
//! alpha/2 and 1 - alpha/2 quantiles (linear interpolation, see `quantile_sorted`) of the
//! statistic over `resamples` resamples, each drawn with replacement from the trials.
//!
//! The draws come from one `ChaCha8Rng::seed_from_u64(seed)` stream: a uniform index in
//! 0..n is Lemire's multiply-shift of one `next_u32` (the high word of the 64-bit
//! product with n, redrawing the few low words that would bias it). For a difference of two groups each
//! resample draws the base group's n_base indices, then the new group's n_new, so each
//! side is resampled on its own (stratified by side). Same values, same order, same seed:
//! the same interval, bit for bit, on every machine.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_core::Rng;

use super::quantile::quantile_sorted;

/// Resamples per interval.
pub const RESAMPLES: usize = 10_000;

/// The seed of every interval the reports print, so the same records give the same bytes.
pub const SEED: u64 = 2021;

/// A two-sided interval `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The lower end.
    pub low: f64,
    /// The upper end.
    pub high: f64,
}

impl Interval {
    /// Whether `x` is in `[low, high]`.
    pub fn contains(&self, x: f64) -> bool {
        self.low <= x && x <= self.high
    }
}

/// Draws resamples from one seeded stream.
pub(crate) struct Resampler {
    rng: ChaCha8Rng,
}

impl Resampler {
    pub(crate) fn new(seed: u64) -> Self {
        Resampler { rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// A uniform index in `0..n` (`1 <= n <= 2^32`, any trial count).
    pub(crate) fn index(&mut self, n: usize) -> usize {
        assert!(n >= 1 && n as u64 <= 1 << 32, "resampling {n} values");
        let n = n as u64;
        let mut m = u64::from(self.rng.next_u32()) * n;
        if (m as u32 as u64) < n {
            // 2^32 mod n low words would make some indices one draw more likely.
            let reject_below = (1u64 << 32) % n;
            while (m as u32 as u64) < reject_below {
                m = u64::from(self.rng.next_u32()) * n;
            }
        }
        (m >> 32) as usize
    }

    /// Replaces `out` with `values.len()` values drawn with replacement from `values`.
    pub(crate) fn resample_into(&mut self, values: &[f64], out: &mut Vec<f64>) {
        out.resize(values.len(), 0.0);
        for slot in out.iter_mut() {
            *slot = values[self.index(values.len())];
        }
    }
}

fn interval_of(mut stats: Vec<f64>, alpha: f64) -> Option<Interval> {
    stats.sort_by(f64::total_cmp);
    Some(Interval {
        low: quantile_sorted(&stats, alpha / 2.0)?,
        high: quantile_sorted(&stats, 1.0 - alpha / 2.0)?,
    })
}

/// The (1 - `alpha`) percentile-bootstrap interval of `statistic` over `values`; `None`
/// for no values or no resamples. With one value every resample is that value, so the
/// interval is the point.
pub fn percentile_interval(
    values: &[f64],
    statistic: impl Fn(&[f64]) -> f64,
    resamples: usize,
    alpha: f64,
    seed: u64,
) -> Option<Interval> {
    if values.is_empty() || resamples == 0 {
        return None;
    }
    let mut rs = Resampler::new(seed);
    let mut buf = Vec::with_capacity(values.len());
    let stats = (0..resamples)
        .map(|_| {
            rs.resample_into(values, &mut buf);
            statistic(&buf)
        })
        .collect();
    interval_of(stats, alpha)
}

/// The (1 - `alpha`) percentile-bootstrap interval of `statistic(new) - statistic(base)`,
/// each side resampled on its own; `None` if either side is empty or no resamples.
pub fn difference_interval(
    base: &[f64],
    new: &[f64],
    statistic: impl Fn(&[f64]) -> f64,
    resamples: usize,
    alpha: f64,
    seed: u64,
) -> Option<Interval> {
    if base.is_empty() || new.is_empty() || resamples == 0 {
        return None;
    }
    let mut rs = Resampler::new(seed);
    let (mut b, mut n) = (Vec::with_capacity(base.len()), Vec::with_capacity(new.len()));
    let diffs = (0..resamples)
        .map(|_| {
            rs.resample_into(base, &mut b);
            rs.resample_into(new, &mut n);
            statistic(&n) - statistic(&b)
        })
        .collect();
    interval_of(diffs, alpha)
}

#[cfg(test)]
mod tests {
    use super::super::mean;
    use super::*;

    fn mean_of(v: &[f64]) -> f64 {
        mean(v).unwrap_or(f64::NAN)
    }

    #[test]
    fn indices_are_uniform_and_in_range() {
        // 3 does not divide 2^32, so the rejection step matters; 60,000 draws give each
        // index 20,000 expected with a standard deviation of about 115.
        let mut rs = Resampler::new(7);
        let mut counts = [0usize; 3];
        for _ in 0..60_000 {
            counts[rs.index(3)] += 1;
        }
        for c in counts {
            assert!((c as f64 - 20_000.0).abs() < 600.0, "{counts:?}");
        }
        assert!((0..1000).all(|_| rs.index(1) == 0));
    }

    #[test]
    fn one_value_gives_the_point_and_constant_values_their_value() {
        let i = percentile_interval(&[0.302], mean_of, RESAMPLES, 0.05, SEED).unwrap();
        assert_eq!(i, Interval { low: 0.302, high: 0.302 });
        let i = percentile_interval(&[1.0, 1.0, 1.0], mean_of, 100, 0.05, SEED).unwrap();
        assert_eq!(i, Interval { low: 1.0, high: 1.0 });
        let d = difference_interval(&[2.0], &[5.0], mean_of, 100, 0.05, SEED).unwrap();
        assert_eq!(d, Interval { low: 3.0, high: 3.0 });
        assert_eq!(percentile_interval(&[], mean_of, 100, 0.05, SEED), None);
    }

    #[test]
    fn same_input_same_interval_and_the_seed_matters() {
        let v: Vec<f64> = (0..20).map(|i| f64::from(i * i % 7)).collect();
        let a = percentile_interval(&v, mean_of, 2000, 0.05, SEED).unwrap();
        let b = percentile_interval(&v, mean_of, 2000, 0.05, SEED).unwrap();
        assert_eq!(a.low.to_bits(), b.low.to_bits());
        assert_eq!(a.high.to_bits(), b.high.to_bits());
        let c = percentile_interval(&v, mean_of, 2000, 0.05, SEED + 1).unwrap();
        assert_ne!(a, c);
        // The interval lies within the range of the data and around the sample mean.
        let m = mean_of(&v);
        assert!(a.low < m && m < a.high && a.low >= 0.0 && a.high <= 6.0, "{a:?} {m}");
    }
}
