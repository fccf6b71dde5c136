//! The interquartile mean (IQM), as rliable and `scipy.stats.trim_mean(x, 0.25)` compute
//! it: sort the n values, drop floor(n / 4) from each end, and take the mean of the rest.
//! Below four values nothing is dropped and it is the mean.

use super::mean;

/// `scipy.stats.trim_mean(values, proportion)`: sort, drop floor(n * proportion) values
/// from each end, mean the rest; `None` for no values. `proportion` must lie in
/// [0, 0.5), so at least one value always remains.
pub(crate) fn trim_mean(values: &[f64], proportion: f64) -> Option<f64> {
    assert!((0.0..0.5).contains(&proportion), "trim proportion {proportion} outside [0, 0.5)");
    let n = values.len();
    let cut = (n as f64 * proportion).floor() as usize;
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    mean(&sorted[cut..n - cut])
}

/// The interquartile mean: [`trim_mean`] with proportion 0.25.
pub(crate) fn iqm(values: &[f64]) -> Option<f64> {
    trim_mean(values, 0.25)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed() {
        // n = 8: drop 2 from each end of 1..8 (shuffled), mean of 3, 4, 5, 6 = 4.5.
        assert_eq!(iqm(&[8.0, 1.0, 5.0, 3.0, 7.0, 2.0, 6.0, 4.0]), Some(4.5));
        // n = 5: sorted [-50, 2, 3, 100, 400], floor(5/4) = 1 dropped from each end,
        // mean(2, 3, 100) = 35.
        assert_eq!(iqm(&[400.0, 3.0, -50.0, 100.0, 2.0]), Some(35.0));
        // n = 3: nothing dropped, the mean.
        assert_eq!(iqm(&[0.0, 0.5, 0.25]), Some(0.25));
        // Ties across the cut: [1, 1, 1, 1, 9, 9, 9, 9] keeps [1, 1, 9, 9] -> 5.
        assert_eq!(iqm(&[9.0, 1.0, 9.0, 1.0, 9.0, 1.0, 9.0, 1.0]), Some(5.0));
        assert_eq!(iqm(&[2.5]), Some(2.5));
        assert_eq!(iqm(&[]), None);
        // scipy.stats.trim_mean(range(10), 0.1) = 4.5 (drops 0 and 9).
        let ten: Vec<f64> = (0..10).map(f64::from).collect();
        assert_eq!(trim_mean(&ten, 0.1), Some(4.5));
    }
}
