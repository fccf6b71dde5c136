//! Centred-rank fitness shaping (the starter's `compute_centered_ranks`).

/// Each value's rank among `values` (0 for the lowest), scaled to [-0.5, 0.5]:
/// rank / (n - 1) - 0.5. Equal values take ranks in index order (the earlier lower), and
/// NaN ranks below every number, so a broken episode counts as the worst. A single value
/// gets 0.
pub(crate) fn centred_ranks(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (values[a], values[b]);
        y.is_nan().cmp(&x.is_nan()).then(x.total_cmp(&y)).then(a.cmp(&b))
    });
    let mut ranks = vec![0.0; n];
    for (rank, &i) in order.iter().enumerate() {
        ranks[i] = rank as f64 / (n - 1) as f64 - 0.5;
    }
    ranks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_are_spread_evenly_over_minus_a_half_to_a_half() {
        assert_eq!(centred_ranks(&[3.0, -1.0, 10.0, 0.5, 2.0]), vec![0.25, -0.5, 0.5, -0.25, 0.0]);
        // The scale of the returns does not matter, only their order.
        assert_eq!(centred_ranks(&[3e9, -1e-9, 1e12]), vec![0.0, -0.5, 0.5]);
    }

    #[test]
    fn ties_go_in_index_order_and_nan_is_the_worst() {
        assert_eq!(centred_ranks(&[1.0, 1.0, 0.0]), vec![0.0, 0.5, -0.5]);
        assert_eq!(centred_ranks(&[f64::NAN, f64::NEG_INFINITY, 2.0]), vec![-0.5, 0.0, 0.5]);
        assert_eq!(centred_ranks(&[7.0]), vec![0.0]);
        assert!(centred_ranks(&[]).is_empty());
    }
}
