//! The MaxUCT backup (docs/algorithms.md §2.5, f_Q = "max"): after the value q comes
//! back from the child, N(s,a) += 1 and Q(s,a) = max(Q(s,a), q), and the value passed
//! further up is the updated Q(s,a), not q. With Q0 = 0 a subtree whose returns are all
//! negative keeps Q = 0; with Q0 = -inf, Q is the best value seen.

use super::tree::{NodeId, Tree};

/// Backs `q` up through the edge into `child`; returns the value to pass upwards.
pub(crate) fn max_backup(tree: &mut Tree, child: NodeId, q: f64) -> f64 {
    let updated = tree.edge_q(child).max(q);
    let visits = tree.edge_visits(child) + 1;
    tree.set_edge(child, visits, updated);
    updated
}

/// When a search counts N(s,a): the sequential search at backup, the window search when
/// a descent passes the edge (a virtual visit), so its backup changes Q only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EdgeVisits {
    CountedAtBackup,
    CountedAtDescent,
}

/// Backs a new leaf's `value` up its `path` (the edges from the root's child to the
/// leaf), deepest edge first, each edge taking the value its child passed up.
pub(crate) fn back_up_path(tree: &mut Tree, path: &[NodeId], value: f64, visits: EdgeVisits) {
    let mut q = value;
    for &child in path.iter().rev() {
        q = match visits {
            EdgeVisits::CountedAtBackup => max_backup(tree, child, q),
            EdgeVisits::CountedAtDescent => {
                let updated = tree.edge_q(child).max(q);
                tree.set_edge(child, tree.edge_visits(child), updated);
                updated
            }
        };
    }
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
    fn a_path_backup_counts_visits_only_where_the_search_did_not() {
        let mut t = Tree::new(4, 0.0);
        let a = t.add_child(NodeId::ROOT, TreeAction { seed: 1, magnitude: 1.0 });
        let b = t.add_child(a, TreeAction { seed: 2, magnitude: 1.0 });
        t.set_edge(a, 0, 0.9);
        back_up_path(&mut t, &[a, b], 0.4, EdgeVisits::CountedAtBackup);
        // b takes max(Q0 = 0, 0.4) = 0.4 and passes 0.4 up; a keeps its 0.9.
        assert_eq!((t.edge_visits(b), t.edge_q(b)), (1, 0.4));
        assert_eq!((t.edge_visits(a), t.edge_q(a)), (1, 0.9));
        back_up_path(&mut t, &[a, b], 0.6, EdgeVisits::CountedAtDescent);
        assert_eq!((t.edge_visits(b), t.edge_q(b)), (1, 0.6));
        assert_eq!((t.edge_visits(a), t.edge_q(a)), (1, 0.9));
    }

    #[test]
    fn neg_inf_q0_keeps_negative_values() {
        let mut t = Tree::new(4, f64::NEG_INFINITY);
        let a = t.add_child(NodeId::ROOT, TreeAction { seed: 1, magnitude: 1.0 });
        assert_eq!(max_backup(&mut t, a, -0.3), -0.3);
        assert_eq!(max_backup(&mut t, a, -0.5), -0.3);
    }
}
