//! UCB selection over a node's existing edges: argmax Q(s,a) + c sqrt(ln N(s) / N(s,a))
//! with the natural log; ties go to the oldest edge (the first maximum in insertion
//! order, docs/algorithms.md §2.4).

use super::tree::{NodeId, Tree};

/// The UCB score of one edge. Every edge has been visited (N(s,a) >= 1) by the time UCB
/// runs, since each new edge is followed on the visit that adds it.
#[cfg(test)]
pub(crate) fn ucb_score(q: f64, c: f64, parent_visits: u32, edge_visits: u32) -> f64 {
    ucb_score_ln(q, c, f64::from(parent_visits).ln(), edge_visits)
}

/// [`ucb_score`] with ln N(s) given (the same for every child of a node).
#[inline]
pub(crate) fn ucb_score_ln(q: f64, c: f64, ln_parent_visits: f64, edge_visits: u32) -> f64 {
    q + c * (ln_parent_visits / f64::from(edge_visits)).sqrt()
}

/// The child of `node` UCB picks among its evaluated children, or `None` when it has
/// none. (A child is unevaluated only while parallel leaves evaluate it, or after the
/// budget ran out.)
pub(crate) fn select_child(tree: &Tree, node: NodeId, c: f64) -> Option<NodeId> {
    let ln_n = f64::from(tree.visits(node)).ln();
    let mut best: Option<(NodeId, f64)> = None;
    for child in tree.children(node).filter(|&ch| tree.is_evaluated(ch)) {
        let score = ucb_score_ln(tree.edge_q(child), c, ln_n, tree.edge_visits(child).max(1));
        // Strict `>` keeps the oldest of equal scores.
        if best.is_none_or(|(_, b)| score > b) {
            best = Some((child, score));
        }
    }
    best.map(|(c, _)| c)
}

#[cfg(test)]
mod tests {
    use super::super::tree::TreeAction;
    use super::*;

    fn action(seed: u32) -> TreeAction {
        TreeAction { seed, magnitude: 1.0 }
    }

    #[test]
    fn score_matches_hand_computation() {
        // Q = 0.2, c = 1.414, N(s) = 10, N(s,a) = 3: 0.2 + 1.414 sqrt(ln 10 / 3)
        let expected = 0.2 + 1.414 * (std::f64::consts::LN_10 / 3.0).sqrt();
        assert!((ucb_score(0.2, 1.414, 10, 3) - expected).abs() < 1e-15);
    }

    #[test]
    fn picks_the_highest_score_and_ties_go_to_the_oldest() {
        let mut t = Tree::new(4, 0.0);
        let a = t.add_child(NodeId::ROOT, action(1));
        let b = t.add_child(NodeId::ROOT, action(2));
        let c = t.add_child(NodeId::ROOT, action(3));
        for _ in 0..6 {
            t.increment_visits(NodeId::ROOT);
        }
        for x in [a, b, c] {
            t.set_value(x, 0.0);
        }
        // Equal statistics everywhere: the oldest edge wins.
        for x in [a, b, c] {
            t.set_edge(x, 2, 0.0);
        }
        assert_eq!(select_child(&t, NodeId::ROOT, 1.414), Some(a));
        // b less visited: larger exploration bonus.
        t.set_edge(b, 1, 0.0);
        assert_eq!(select_child(&t, NodeId::ROOT, 1.414), Some(b));
        // A better Q outweighs b's bonus (ln 6 = 1.7918):
        // b: 0 + 1.414 sqrt(1.7918 / 1) = 1.8928; c: 0.9 + 1.414 sqrt(1.7918 / 2) = 2.2384.
        t.set_edge(c, 2, 0.9);
        assert_eq!(select_child(&t, NodeId::ROOT, 1.414), Some(c));
        // With c = 0 only Q matters.
        assert_eq!(select_child(&t, NodeId::ROOT, 0.0), Some(c));
        assert_eq!(select_child(&t, a, 1.414), None);
        // An unevaluated child (being evaluated by a parallel round) is never picked.
        let d = t.add_child(NodeId::ROOT, action(4));
        t.set_edge(d, 1, 5.0);
        assert_eq!(select_child(&t, NodeId::ROOT, 1.414), Some(c));
    }
}
