//! The MaxUCT backup (docs/algorithms.md §2.5, f_Q = "max"): after the value q comes
//! back from the child, N(s,a) += 1 and Q(s,a) = max(Q(s,a), q), and the value passed
//! further up is the updated Q(s,a), not q. With Q0 = 0 a subtree whose returns are all
//! negative keeps Q = 0; with Q0 = -inf, Q is the best value seen.

use super::tree::{NodeId, Tree};

/// Backs `q` up through the edge into `child`; returns the value to pass upwards.
pub fn max_backup(tree: &mut Tree, child: NodeId, q: f64) -> f64 {
    let updated = tree.edge_q(child).max(q);
    let visits = tree.edge_visits(child) + 1;
    tree.set_edge(child, visits, updated);
    updated
}

#[cfg(test)]
mod tests {
    use super::super::tree::TreeAction;
    use super::*;

    #[test]
    fn returns_the_updated_q_not_the_sample() {
        let mut t = Tree::new(4, 0.0);
        let a = t.add_child(NodeId::ROOT, TreeAction { seed: 1, magnitude: 1.0 });
        // Q0 = 0 floors a negative return.
        assert_eq!(max_backup(&mut t, a, -0.3), 0.0);
        assert_eq!(max_backup(&mut t, a, 0.7), 0.7);
        assert_eq!(max_backup(&mut t, a, 0.2), 0.7);
        assert_eq!(t.edge_visits(a), 3);
        assert_eq!(t.edge_q(a), 0.7);
    }

    #[test]
    fn neg_inf_q0_keeps_negative_values() {
        let mut t = Tree::new(4, f64::NEG_INFINITY);
        let a = t.add_child(NodeId::ROOT, TreeAction { seed: 1, magnitude: 1.0 });
        assert_eq!(max_backup(&mut t, a, -0.3), -0.3);
        assert_eq!(max_backup(&mut t, a, -0.5), -0.3);
    }
}
