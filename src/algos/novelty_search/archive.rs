//! Novelty against the archive, and the novelty-proportional draw of an agent.

/// The mean Euclidean distance from `bc` to its `k` nearest entries of `archive` (all
/// of them when it holds fewer). A non-finite distance (a behaviour cut short by the
/// engine) counts as no novelty, so a broken episode is never the most novel.
pub(crate) fn novelty(archive: &[Vec<f64>], bc: &[f64], k: usize) -> f64 {
    let mut d: Vec<f64> = archive
        .iter()
        .map(|a| a.iter().zip(bc).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt())
        .collect();
    if d.is_empty() || d.iter().any(|v| !v.is_finite()) {
        return 0.0;
    }
    d.sort_by(f64::total_cmp);
    let k = k.min(d.len());
    d[..k].iter().sum::<f64>() / k as f64
}

/// The agent `u` in [0, 1) draws when agent i has probability novelty_i / sum: the
/// first whose cumulative share exceeds `u`. With no novelty at all, every agent is as
/// likely.
pub(crate) fn select_agent(novelties: &[f64], u: f64) -> usize {
    let total: f64 = novelties.iter().sum();
    let m = novelties.len();
    if !(total.is_finite() && total > 0.0) {
        return ((u * m as f64) as usize).min(m - 1);
    }
    let mut cumulative = 0.0;
    for (i, &n) in novelties.iter().enumerate() {
        cumulative += n / total;
        if u < cumulative {
            return i;
        }
    }
    m - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn archive() -> Vec<Vec<f64>> {
        vec![vec![0.0, 0.0], vec![3.0, 4.0], vec![0.0, 1.0], vec![10.0, 0.0]]
    }

    #[test]
    fn novelty_is_the_mean_distance_to_the_k_nearest() {
        // Distances from (0, 0): 0, 5, 1, 10.
        let a = archive();
        assert_eq!(novelty(&a, &[0.0, 0.0], 1), 0.0);
        assert_eq!(novelty(&a, &[0.0, 0.0], 2), 0.5);
        assert_eq!(novelty(&a, &[0.0, 0.0], 3), 2.0);
        assert_eq!(novelty(&a, &[0.0, 0.0], 10), 4.0);
        // From (6, 8): 10, 5, sqrt(85), sqrt(80).
        let n = novelty(&a, &[6.0, 8.0], 2);
        assert!((n - (5.0 + 80f64.sqrt()) / 2.0).abs() < 1e-12, "{n}");
        assert_eq!(novelty(&[], &[1.0], 10), 0.0);
        assert_eq!(novelty(&a, &[f64::NAN, 0.0], 3), 0.0);
    }

    #[test]
    fn agents_are_drawn_in_proportion_to_their_novelty() {
        let n = [1.0, 0.0, 3.0];
        assert_eq!(select_agent(&n, 0.0), 0);
        assert_eq!(select_agent(&n, 0.2499), 0);
        assert_eq!(select_agent(&n, 0.25), 2);
        assert_eq!(select_agent(&n, 0.9999), 2);
        // No novelty anywhere: uniform.
        assert_eq!(select_agent(&[0.0, 0.0, 0.0, 0.0], 0.6), 2);
        assert_eq!(select_agent(&[0.0, 0.0], 0.999_999), 1);
    }
}
