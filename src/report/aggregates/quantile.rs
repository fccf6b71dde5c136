//! The q-quantile of sorted values by linear interpolation between order statistics
//! (Hyndman and Fan's type 7, numpy's default): with h = (n - 1) q and i = floor(h),
//! the quantile is x[i] + (h - i) (x[i + 1] - x[i]).

/// The `q`-quantile of `sorted` (ascending); `None` for no values. `q` is clamped to
/// [0, 1].
pub(crate) fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let i = h.floor() as usize;
    if i + 1 >= n {
        return Some(sorted[n - 1]);
    }
    let (lo, hi) = (sorted[i], sorted[i + 1]);
    // Equal neighbours give exactly that value (no rounding from the product).
    if lo == hi {
        return Some(lo);
    }
    Some(lo + (h - i as f64) * (hi - lo))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_numpy_linear_percentiles() {
        // numpy.percentile([1, 2, 4, 8], [0, 25, 50, 90, 100]) = [1, 1.75, 3, 6.8, 8]
        let x = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile_sorted(&x, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&x, 0.25), Some(1.75));
        assert_eq!(quantile_sorted(&x, 0.5), Some(3.0));
        assert!((quantile_sorted(&x, 0.9).unwrap() - 6.8).abs() < 1e-12);
        assert_eq!(quantile_sorted(&x, 1.0), Some(8.0));
        assert_eq!(quantile_sorted(&[5.0], 0.3), Some(5.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
    }
}
