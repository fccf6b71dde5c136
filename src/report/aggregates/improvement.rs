//! The probability of improvement: the chance that a trial drawn at random from NEW
//! beats one drawn at random from BASE, ties counting half,
//! P = (1 / (n_base n_new)) sum_i sum_j ([new_j > base_i] + [new_j = base_i] / 2),
//! the Mann-Whitney U statistic over n_base n_new.

/// P(new > base) + P(new = base) / 2 over all pairs; `None` if either side is empty.
pub(crate) fn probability_of_improvement(base: &[f64], new: &[f64]) -> Option<f64> {
    if base.is_empty() || new.is_empty() {
        return None;
    }
    // Counted in halves so the sum stays a whole number until the one division.
    let mut halves: u64 = 0;
    for &b in base {
        for &x in new {
            halves += if x > b {
                2
            } else if x == b {
                1
            } else {
                0
            };
        }
    }
    Some(halves as f64 / (2 * base.len() * new.len()) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_with_ties() {
        // base [1, 2], new [2, 3]: pairs (1,2) win, (1,3) win, (2,2) tie, (2,3) win
        // -> (3 + 0.5) / 4.
        assert_eq!(probability_of_improvement(&[1.0, 2.0], &[2.0, 3.0]), Some(0.875));
        // All ties: one half.
        assert_eq!(probability_of_improvement(&[0.0, 0.0], &[0.0]), Some(0.5));
        // Swapping the sides gives 1 - P.
        assert_eq!(probability_of_improvement(&[2.0, 3.0], &[1.0, 2.0]), Some(0.125));
        assert_eq!(probability_of_improvement(&[], &[1.0]), None);
    }
}
