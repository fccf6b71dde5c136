//! Progressive widening: a visit to node s (N(s) already incremented) adds a child when
//! |A(s)| < k * N(s)^alpha (docs/algorithms.md §2.3: strict `<`, after the
//! increment, the creation visit not counted).

/// Whether a node with `num_children` edges, visited for the `visits`-th time, gets a new
/// child on this visit.
pub(crate) fn progressive_widening_allows(
    num_children: usize,
    visits: u32,
    k: f64,
    alpha: f64,
) -> bool {
    (num_children as f64) < k * f64::from(visits).powf(alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The visits at which a node gains its children, simulated from the rule.
    fn widening_visits(k: f64, alpha: f64, upto: u32) -> Vec<u32> {
        let mut children = 0;
        let mut at = Vec::new();
        for n in 1..=upto {
            if progressive_widening_allows(children, n, k, alpha) {
                children += 1;
                at.push(n);
            }
        }
        at
    }

    #[test]
    fn k_alpha_half_adds_children_at_1_5_17() {
        // |A| < 0.5 sqrt(N): the j-th child needs N > 4 (j-1)^2, i.e. N = 4 (j-1)^2 + 1.
        assert_eq!(widening_visits(0.5, 0.5, 40), vec![1, 5, 17, 37]);
    }

    #[test]
    fn the_first_revisit_always_widens() {
        for k in [0.01, 0.3, 0.5, 0.8, 2.0] {
            assert!(progressive_widening_allows(0, 1, k, 0.8));
        }
    }

    #[test]
    fn alpha_one_is_linear() {
        // k = 0.8, alpha = 1: |A| < 0.8 N; children at N = 1, 2, 3, 4, 5, 7, ...
        let at = widening_visits(0.8, 1.0, 10);
        for (j, n) in at.iter().enumerate() {
            // the (j+1)-th child is added at the smallest N with j < 0.8 N
            let expected = ((j as f64 / 0.8).floor() as u32) + 1;
            assert_eq!(*n, expected);
        }
    }
}
