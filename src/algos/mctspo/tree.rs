//! The search tree: nodes in one arena addressed by [`NodeId`], candidate seeds in a
//! second arena with `n_ca` slots per node. A candidate is stored as its seed only: its
//! magnitude is computed when widening takes it (docs/algorithms.md §2.7). An edge (s, a) has exactly one child (the
//! transition is deterministic), so the edge's statistics N(s,a) and Q(s,a) are stored in
//! the child node. Children of a node form a singly linked list in insertion order, which
//! is also the UCB tie-break order (oldest first).
//!
//! No node stores parameters: a node's policy is the fold of the actions on its path from
//! the root (`crate::policy`), rebuilt by the evaluator.

use serde::{Deserialize, Serialize};

/// An action of the policy MDP: a mutation direction's seed and its magnitude. At the
/// root's children the seed is an initialisation seed and the magnitude is ignored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TreeAction {
    /// The mutation direction's seed (at the root's children, the initialisation seed).
    pub seed: u32,
    /// The step along the direction.
    pub magnitude: f32,
}

/// Index of a node in the arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct NodeId(u32);

impl NodeId {
    /// The root: the empty chain.
    pub const ROOT: NodeId = NodeId(0);
    const NONE: u32 = u32::MAX;

    pub(crate) fn index(self) -> usize {
        self.0 as usize
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Node {
    /// The action on the edge from the parent (unused at the root).
    action: TreeAction,
    parent: u32,
    first_child: u32,
    last_child: u32,
    /// |A(s)|.
    num_children: u32,
    /// N(s): revisits, not counting the creation visit.
    visits: u32,
    depth: u32,
    /// How many of this node's candidate slots hold unused candidate seeds.
    candidates_left: u32,
}

/// What UCB reads of each child while it scans a node's children, kept apart from the
/// rest of the node so that a scan over thousands of children touches only these bytes.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct EdgeStats {
    /// Q(s,a) of the edge into this node.
    edge_q: f64,
    /// The node's own return; NaN until it is evaluated.
    value: f64,
    /// N(s,a) of the edge into this node.
    edge_visits: u32,
    next_sibling: u32,
}

/// The arena of nodes plus the candidate-seed buffers. It is saved whole in a
/// checkpoint (both arenas): every field is state the search reads.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Tree {
    nodes: Vec<Node>,
    /// One per node, same index.
    edges: Vec<EdgeStats>,
    /// `n_ca` seed slots per node: node i owns `candidates[i*n_ca .. (i+1)*n_ca]`.
    candidates: Vec<u32>,
    n_ca: usize,
    q0: f64,
}

impl Tree {
    /// A tree holding only the (not yet evaluated) root.
    pub fn new(n_ca: usize, q0: f64) -> Self {
        assert!(n_ca >= 1, "n_ca is validated to be >= 1");
        let mut t = Tree { nodes: Vec::new(), edges: Vec::new(), candidates: Vec::new(), n_ca, q0 };
        t.push_node(TreeAction { seed: 0, magnitude: 0.0 }, NodeId::NONE, 0);
        t
    }

    fn push_node(&mut self, action: TreeAction, parent: u32, depth: u32) -> NodeId {
        let id = NodeId(u32::try_from(self.nodes.len()).expect("fewer than 2^32 nodes"));
        self.nodes.push(Node {
            action,
            parent,
            first_child: NodeId::NONE,
            last_child: NodeId::NONE,
            num_children: 0,
            visits: 0,
            depth,
            candidates_left: 0,
        });
        self.edges.push(EdgeStats {
            edge_q: self.q0,
            value: f64::NAN,
            edge_visits: 0,
            next_sibling: NodeId::NONE,
        });
        self.candidates.extend(std::iter::repeat_n(0, self.n_ca));
        id
    }

    /// Adds the child reached by `action` from `parent` (the newest edge), with
    /// N(s,a) = 0 and Q(s,a) = Q0.
    pub fn add_child(&mut self, parent: NodeId, action: TreeAction) -> NodeId {
        let depth = self.nodes[parent.index()].depth + 1;
        let child = self.push_node(action, parent.0, depth);
        let p = &mut self.nodes[parent.index()];
        if p.last_child == NodeId::NONE {
            p.first_child = child.0;
        } else {
            let last = p.last_child as usize;
            self.edges[last].next_sibling = child.0;
        }
        let p = &mut self.nodes[parent.index()];
        p.last_child = child.0;
        p.num_children += 1;
        child
    }

    /// Sets the magnitude of the action into `n`: the window search adds a leaf before its
    /// worker has computed the magnitude, and sets it when the leaf is recorded.
    pub(crate) fn set_magnitude(&mut self, n: NodeId, magnitude: f32) {
        self.nodes[n.index()].action.magnitude = magnitude;
    }

    /// Nodes in the tree.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    /// Whether the tree has no node.
    pub fn is_empty(&self) -> bool {
        false
    }
    pub(crate) fn n_ca(&self) -> usize {
        self.n_ca
    }
    /// The Q value a new edge starts with.
    pub fn q0(&self) -> f64 {
        self.q0
    }

    pub(crate) fn parent(&self, n: NodeId) -> Option<NodeId> {
        let p = self.nodes[n.index()].parent;
        (p != NodeId::NONE).then_some(NodeId(p))
    }
    pub(crate) fn action(&self, n: NodeId) -> TreeAction {
        self.nodes[n.index()].action
    }
    pub(crate) fn depth(&self, n: NodeId) -> usize {
        self.nodes[n.index()].depth as usize
    }
    pub(crate) fn num_children(&self, n: NodeId) -> usize {
        self.nodes[n.index()].num_children as usize
    }
    /// Visits of node `n`, N(s).
    pub fn visits(&self, n: NodeId) -> u32 {
        self.nodes[n.index()].visits
    }
    /// Visits of the edge into `child`, N(s,a).
    pub fn edge_visits(&self, child: NodeId) -> u32 {
        self.edges[child.index()].edge_visits
    }
    pub(crate) fn edge_q(&self, child: NodeId) -> f64 {
        self.edges[child.index()].edge_q
    }
    /// The value of node `n`'s evaluation (NaN until evaluated).
    pub fn value(&self, n: NodeId) -> f64 {
        self.edges[n.index()].value
    }
    /// Whether node `n` has been evaluated.
    pub fn is_evaluated(&self, n: NodeId) -> bool {
        !self.edges[n.index()].value.is_nan()
    }

    pub(crate) fn increment_visits(&mut self, n: NodeId) -> u32 {
        let node = &mut self.nodes[n.index()];
        node.visits += 1;
        node.visits
    }
    /// Undoes a revisit of a descent that could not finish (parallel leaves).
    pub(crate) fn decrement_visits(&mut self, n: NodeId) {
        let node = &mut self.nodes[n.index()];
        node.visits -= 1;
    }
    pub(crate) fn set_value(&mut self, n: NodeId, v: f64) {
        // A NaN return would look "unevaluated"; the evaluator never produces one (a
        // diverged episode ends early with the return so far).
        self.edges[n.index()].value = if v.is_nan() { f64::NEG_INFINITY } else { v };
    }
    pub(crate) fn set_edge(&mut self, child: NodeId, visits: u32, q: f64) {
        let e = &mut self.edges[child.index()];
        e.edge_visits = visits;
        e.edge_q = q;
    }

    /// Every node, in creation order (the root first).
    pub fn node_ids(&self) -> impl Iterator<Item = NodeId> + '_ {
        (0..self.nodes.len() as u32).map(NodeId)
    }

    /// The children of `n`, oldest first.
    pub fn children(&self, n: NodeId) -> Children<'_> {
        Children { tree: self, next: self.nodes[n.index()].first_child }
    }

    /// The actions from the root down to `n` (empty for the root): the policy's seed chain.
    pub fn path_actions(&self, n: NodeId) -> Vec<TreeAction> {
        let mut v = Vec::with_capacity(self.depth(n));
        let mut cur = n;
        while let Some(p) = self.parent(cur) {
            v.push(self.action(cur));
            cur = p;
        }
        v.reverse();
        v
    }

    /// The candidate seed slots of `n`, to be filled by the evaluator.
    pub(crate) fn candidate_slots_mut(&mut self, n: NodeId) -> &mut [u32] {
        let s = n.index() * self.n_ca;
        &mut self.candidates[s..s + self.n_ca]
    }

    /// Marks all `n_ca` slots of `n` as unused candidates (after filling them).
    pub(crate) fn set_candidates_full(&mut self, n: NodeId) {
        self.nodes[n.index()].candidates_left = self.n_ca as u32;
    }

    pub(crate) fn candidates_left(&self, n: NodeId) -> usize {
        self.nodes[n.index()].candidates_left as usize
    }

    /// Takes the seed of the last unused candidate (the last one drawn is used first, as
    /// the authors' list pop does), or `None` when the buffer is empty.
    pub(crate) fn pop_candidate(&mut self, n: NodeId) -> Option<u32> {
        let left = self.nodes[n.index()].candidates_left as usize;
        if left == 0 {
            return None;
        }
        self.nodes[n.index()].candidates_left -= 1;
        Some(self.candidates[n.index() * self.n_ca + left - 1])
    }

    /// Whether a tree read back from a checkpoint is one the search can continue: every
    /// index in range, parents before their children, depths one more than the parent's,
    /// each child list a strictly increasing chain of the node's own children that ends at
    /// `last_child` and counts `num_children`, every node but the root in its parent's
    /// list, the candidate buffers sized `n_ca` per node, and the `n_ca` and Q0 of this
    /// run. The search indexes through these fields without checks, so a checkpoint whose
    /// payload was damaged (its checksum recomputed) must fail here, not there.
    pub(crate) fn check_restored(&self, n_ca: usize, q0: f64) -> Result<(), String> {
        let n = self.nodes.len();
        if n == 0 || self.edges.len() != n {
            return Err(format!("{} nodes but {} edge records", n, self.edges.len()));
        }
        if self.n_ca != n_ca || self.n_ca == 0 {
            return Err(format!("n_ca {} where the run has {n_ca}", self.n_ca));
        }
        if self.q0.to_bits() != q0.to_bits() {
            return Err(format!("Q0 {} where the run has {q0}", self.q0));
        }
        if n.checked_mul(n_ca) != Some(self.candidates.len()) {
            return Err(format!(
                "{} candidate slots for {n} nodes of {n_ca}",
                self.candidates.len()
            ));
        }
        let root = &self.nodes[0];
        if root.parent != NodeId::NONE || root.depth != 0 {
            return Err("the root has a parent or a depth".into());
        }
        let mut listed = 0usize;
        for (i, node) in self.nodes.iter().enumerate() {
            if i > 0 {
                let p = node.parent as usize;
                if p >= i {
                    return Err(format!("node {i} has parent {p}, not an earlier node"));
                }
                if node.depth != self.nodes[p].depth + 1 {
                    return Err(format!(
                        "node {i} has depth {} under depth {}",
                        node.depth, self.nodes[p].depth
                    ));
                }
            }
            if node.candidates_left as usize > n_ca {
                return Err(format!(
                    "node {i} has {} candidates left of {n_ca}",
                    node.candidates_left
                ));
            }
            let (mut count, mut prev, mut next) = (0u32, i, node.first_child);
            while next != NodeId::NONE {
                let c = next as usize;
                if c <= prev || c >= n || self.nodes[c].parent as usize != i {
                    return Err(format!(
                        "node {i}'s child list reaches {c}, not a later child of it"
                    ));
                }
                count += 1;
                prev = c;
                next = self.edges[c].next_sibling;
            }
            let last = if count == 0 { NodeId::NONE } else { prev as u32 };
            if count != node.num_children || node.last_child != last {
                return Err(format!(
                    "node {i} lists {count} children ending at {last}, records {} ending at {}",
                    node.num_children, node.last_child
                ));
            }
            listed += count as usize;
        }
        if listed != n - 1 {
            return Err(format!(
                "{listed} of the {} non-root nodes are in their parents' lists",
                n - 1
            ));
        }
        Ok(())
    }

    /// Heap bytes held by the tree's arenas (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.edges.capacity() * std::mem::size_of::<EdgeStats>()
            + self.candidates.capacity() * std::mem::size_of::<u32>()
    }
}

/// Iterator over a node's children in insertion order.
pub struct Children<'a> {
    tree: &'a Tree,
    next: u32,
}

impl Iterator for Children<'_> {
    type Item = NodeId;
    fn next(&mut self) -> Option<NodeId> {
        if self.next == NodeId::NONE {
            return None;
        }
        let id = NodeId(self.next);
        self.next = self.tree.edges[id.index()].next_sibling;
        Some(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_tree() -> Tree {
        let mut t = Tree::new(2, 0.0);
        let a = |seed| TreeAction { seed, magnitude: 1.0 };
        let c1 = t.add_child(NodeId::ROOT, a(1));
        t.add_child(NodeId::ROOT, a(2));
        t.add_child(c1, a(3));
        t.add_child(c1, a(4));
        t
    }

    #[test]
    fn a_restored_tree_is_checked_field_by_field() {
        let t = small_tree();
        assert_eq!(t.check_restored(2, 0.0), Ok(()));
        assert!(t.check_restored(3, 0.0).is_err(), "another n_ca");
        assert!(t.check_restored(2, f64::NEG_INFINITY).is_err(), "another Q0");
        type Damage = (&'static str, fn(&mut Tree));
        let damaged: [Damage; 9] = [
            ("a sibling beyond the arena", |t| t.edges[3].next_sibling = 99),
            ("a sibling loop", |t| t.edges[4].next_sibling = 3),
            ("a child count", |t| t.nodes[1].num_children = 3),
            ("a last child", |t| t.nodes[1].last_child = 3),
            ("a later parent", |t| t.nodes[2].parent = 4),
            ("a depth", |t| t.nodes[3].depth = 7),
            ("candidates left", |t| t.nodes[0].candidates_left = 3),
            ("a short candidate arena", |t| {
                t.candidates.pop();
            }),
            ("an unlisted node", |t| {
                t.nodes[0].num_children = 1;
                t.nodes[0].last_child = 1;
                t.edges[1].next_sibling = NodeId::NONE;
            }),
        ];
        for (what, damage) in damaged {
            let mut d = t.clone();
            damage(&mut d);
            assert!(d.check_restored(2, 0.0).is_err(), "{what} passed the check");
        }
    }

    #[test]
    fn children_keep_insertion_order_and_paths_read_root_down() {
        let mut t = Tree::new(4, 0.0);
        let a = t.add_child(NodeId::ROOT, TreeAction { seed: 1, magnitude: 1.0 });
        let b = t.add_child(NodeId::ROOT, TreeAction { seed: 2, magnitude: 1.0 });
        let c = t.add_child(a, TreeAction { seed: 3, magnitude: -0.5 });
        assert_eq!(t.children(NodeId::ROOT).collect::<Vec<_>>(), vec![a, b]);
        assert_eq!(t.num_children(NodeId::ROOT), 2);
        assert_eq!(t.depth(c), 2);
        let seeds: Vec<u32> = t.path_actions(c).iter().map(|x| x.seed).collect();
        assert_eq!(seeds, vec![1, 3]);
        assert!(t.path_actions(NodeId::ROOT).is_empty());
        assert_eq!(t.edge_q(b), 0.0);
    }

    #[test]
    fn candidates_pop_from_the_end() {
        let mut t = Tree::new(3, 0.0);
        for (i, s) in t.candidate_slots_mut(NodeId::ROOT).iter_mut().enumerate() {
            *s = 10 + i as u32;
        }
        t.set_candidates_full(NodeId::ROOT);
        let order: Vec<u32> = std::iter::from_fn(|| t.pop_candidate(NodeId::ROOT)).collect();
        assert_eq!(order, vec![12, 11, 10]);
    }
}
