//! Statistics over trials, as pure functions of slices: here the mean and the standard
//! error (the sample standard deviation, n - 1 in the denominator, over sqrt(n);
//! undefined for a single trial) and the number format of the tables; the robust
//! aggregates, success counts, bootstrap intervals and the probability of improvement
//! in the submodules.

pub mod bootstrap;
pub(crate) mod improvement;
pub(crate) mod iqm;
pub(crate) mod median;
pub(crate) mod quantile;
pub(crate) mod success;

/// The arithmetic mean; `None` for no values.
pub fn mean(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    Some(values.iter().sum::<f64>() / values.len() as f64)
}

/// Sample standard deviation over sqrt(n); `None` for fewer than two values.
pub(crate) fn std_error(values: &[f64]) -> Option<f64> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    let m = mean(values)?;
    let ss: f64 = values.iter().map(|v| (v - m) * (v - m)).sum();
    Some((ss / (n - 1) as f64).sqrt() / (n as f64).sqrt())
}

/// Formats `x` with `sig` significant digits in plain decimal notation (no exponent),
/// the way the paper's Table 1 prints its numbers (0.684, -14.3, 741).
pub(crate) fn format_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let decimals = |v: f64| -> usize {
        let magnitude = v.abs().log10().floor() as i64;
        (sig as i64 - 1 - magnitude).max(0) as usize
    };
    let d = decimals(x);
    let s = format!("{x:.d$}");
    // Rounding can carry into a new leading digit (0.9996 -> 1.000): drop one decimal.
    let rounded: f64 = s.parse().unwrap_or(x);
    if rounded != 0.0 && decimals(rounded) < d { format!("{x:.0$}", decimals(rounded)) } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_std_error_match_hand_computation() {
        // values 1, 2, 3, 6: mean 3, squared deviations 4+1+0+9 = 14, s^2 = 14/3.
        let v = [1.0, 2.0, 3.0, 6.0];
        assert_eq!(mean(&v), Some(3.0));
        let se = std_error(&v).unwrap();
        assert!((se - (14.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
        assert_eq!(std_error(&[5.0]), None);
        assert_eq!(mean(&[]), None);
    }

    #[test]
    fn significant_digits() {
        assert_eq!(format_sig(0.68412, 3), "0.684");
        assert_eq!(format_sig(-14.31, 3), "-14.3");
        assert_eq!(format_sig(741.2, 3), "741");
        assert_eq!(format_sig(1234.6, 3), "1235");
        assert_eq!(format_sig(-1.9, 3), "-1.90");
        assert_eq!(format_sig(0.02204, 3), "0.0220");
        assert_eq!(format_sig(0.99961, 3), "1.00");
        assert_eq!(format_sig(0.0, 3), "0");
    }
}
