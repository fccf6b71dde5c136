//! One MCTSPO iteration over any [`Evaluator`]: descend from the root (N(s) += 1, then
//! widen or pick by UCB), evaluate exactly one new leaf, back its value up with MaxUCT.
//!
//! The evaluator owns everything that touches policies and environments, so the tree
//! logic runs the same against the real rollouts and against a scripted evaluator in
//! tests and benchmarks.

use super::backup::{EdgeVisits, back_up_path};
use super::descent::{DescentStep, descent_step, pop_or_refill, store_candidates};
use super::tree::{NodeId, Tree, TreeAction};
use crate::algos::RunError;

/// The search constants of one run.
#[derive(Clone, Copy, Debug)]
pub struct SearchParams {
    /// Widening coefficient: a node widens while it has fewer than `k N^alpha` children.
    pub k: f64,
    /// Widening exponent, in (0, 1].
    pub alpha: f64,
    /// UCB exploration constant.
    pub c: f64,
}

/// Evaluates new nodes and supplies candidate actions.
pub trait Evaluator {
    /// Evaluates the new node `node` (its policy is the fold of `tree.path_actions(node)`)
    /// with one rollout, fills `seeds` (length `n_ca`) with its candidate children's seeds
    /// and returns its value. `Ok(None)`: the budget ran out before the rollout.
    fn evaluate(
        &mut self,
        tree: &Tree,
        node: NodeId,
        seeds: &mut [u32],
    ) -> Result<Option<f64>, RunError>;

    /// Whether another rollout may start (the budget is a cap checked between episodes).
    /// The search asks before it adds a node, so a run never ends with a node it created
    /// but could not evaluate.
    fn has_budget(&self) -> bool {
        true
    }

    /// Refills the empty candidate buffer of an evaluated node: a non-root node is
    /// re-sampled (one more counted rollout), the root draws fresh seeds without
    /// sampling. `Ok(false)`: the budget ran out first.
    fn refill(&mut self, tree: &Tree, node: NodeId, seeds: &mut [u32]) -> Result<bool, RunError>;

    /// The action of `parent`'s candidate `seed`, just taken by widening (the buffer's
    /// count already lowered): its magnitude is computed now, on `parent`'s episode.
    fn candidate(&mut self, tree: &Tree, parent: NodeId, seed: u32)
    -> Result<TreeAction, RunError>;
}

/// How an iteration ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Iteration {
    /// A new node was evaluated and its value backed up.
    Expanded {
        /// The new node.
        node: NodeId,
        /// The value given.
        value: f64,
    },
    /// The budget ran out before the iteration's rollout; nothing was backed up.
    BudgetExhausted,
}

/// Reusable buffers for [`iterate`].
#[derive(Default)]
pub struct SearchScratch {
    path: Vec<NodeId>,
    seeds: Vec<u32>,
}

/// Runs one iteration.
pub fn iterate(
    tree: &mut Tree,
    params: &SearchParams,
    evaluator: &mut dyn Evaluator,
    scratch: &mut SearchScratch,
) -> Result<Iteration, RunError> {
    let n_ca = tree.n_ca();
    scratch.seeds.clear();
    scratch.seeds.resize(n_ca, 0);
    if !tree.is_evaluated(NodeId::ROOT) {
        // Iteration 0: the root itself is the new node (one counted rollout).
        return match evaluator.evaluate(tree, NodeId::ROOT, &mut scratch.seeds)? {
            None => Ok(Iteration::BudgetExhausted),
            Some(v) => {
                tree.set_value(NodeId::ROOT, v);
                store_candidates(tree, NodeId::ROOT, &scratch.seeds);
                Ok(Iteration::Expanded { node: NodeId::ROOT, value: v })
            }
        };
    }
    scratch.path.clear();
    let SearchScratch { path, seeds } = scratch;
    let mut s = NodeId::ROOT;
    let leaf = loop {
        let mut take = |tree: &mut Tree, node: NodeId| {
            let seed = pop_or_refill(tree, node, |tree, node| {
                let refilled = evaluator.refill(tree, node, seeds)?;
                if refilled {
                    store_candidates(tree, node, seeds);
                }
                Ok(refilled)
            })?;
            // Asked before the node is added, so no node is left unevaluated (and no
            // candidate is computed for a child that will not be).
            match seed.filter(|_| evaluator.has_budget()) {
                Some(seed) => Ok(Some(evaluator.candidate(tree, node, seed)?)),
                None => Ok(None),
            }
        };
        match descent_step(tree, s, params, &mut take)? {
            DescentStep::Widened(child) => {
                path.push(child);
                break child;
            }
            DescentStep::Selected(child) => {
                path.push(child);
                s = child;
            }
            DescentStep::NoBudget => return Ok(Iteration::BudgetExhausted),
            DescentStep::NoSelectable => {
                unreachable!("a node that does not widen has at least one evaluated child")
            }
        }
    };
    let Some(value) = evaluator.evaluate(tree, leaf, seeds)? else {
        return Ok(Iteration::BudgetExhausted);
    };
    tree.set_value(leaf, value);
    store_candidates(tree, leaf, seeds);
    // MaxUCT: each edge on the path, deepest first, takes the value its child passed up.
    back_up_path(tree, path, value, EdgeVisits::CountedAtBackup);
    Ok(Iteration::Expanded { node: leaf, value })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Returns scripted values in creation order; candidates get consecutive seeds and
    /// magnitude -0.5.
    struct Scripted {
        values: Vec<f64>,
        next_value: usize,
        next_seed: u32,
        evaluations: Vec<NodeId>,
        refills: Vec<NodeId>,
    }

    impl Scripted {
        fn new(values: Vec<f64>) -> Self {
            Scripted { values, next_value: 0, next_seed: 100, evaluations: vec![], refills: vec![] }
        }
        fn fill(&mut self, out: &mut [u32]) {
            for s in out {
                *s = self.next_seed;
                self.next_seed += 1;
            }
        }
    }

    impl Evaluator for Scripted {
        fn evaluate(
            &mut self,
            _: &Tree,
            node: NodeId,
            out: &mut [u32],
        ) -> Result<Option<f64>, RunError> {
            if self.next_value == self.values.len() {
                return Ok(None);
            }
            self.evaluations.push(node);
            self.fill(out);
            self.next_value += 1;
            Ok(Some(self.values[self.next_value - 1]))
        }
        fn refill(&mut self, _: &Tree, node: NodeId, out: &mut [u32]) -> Result<bool, RunError> {
            self.refills.push(node);
            self.fill(out);
            Ok(true)
        }
        fn candidate(&mut self, _: &Tree, _: NodeId, seed: u32) -> Result<TreeAction, RunError> {
            Ok(TreeAction { seed, magnitude: -0.5 })
        }
    }

    const P: SearchParams = SearchParams { k: 0.5, alpha: 0.5, c: 1.414 };

    #[test]
    fn first_iterations_build_the_tree_by_hand() {
        let mut tree = Tree::new(2, 0.0);
        let mut ev = Scripted::new(vec![-0.1, 0.3, -0.2, 0.5, 0.4]);
        let mut sc = SearchScratch::default();
        // it 0: the root is evaluated, it gets candidates 100, 101.
        assert_eq!(
            iterate(&mut tree, &P, &mut ev, &mut sc).unwrap(),
            Iteration::Expanded { node: NodeId::ROOT, value: -0.1 }
        );
        // it 1: N(root) = 1 -> widen with the last candidate (seed 101).
        let Iteration::Expanded { node: a, value } =
            iterate(&mut tree, &P, &mut ev, &mut sc).unwrap()
        else {
            panic!()
        };
        assert_eq!((tree.action(a).seed, value), (101, 0.3));
        assert_eq!((tree.edge_visits(a), tree.edge_q(a)), (1, 0.3));
        // it 2: N(root) = 2, 1 < 0.5 sqrt 2 is false -> UCB picks a; N(a) = 1 -> widen a with
        // a's last candidate (a got 102, 103: seed 103), value -0.2.
        let Iteration::Expanded { node: b, value } =
            iterate(&mut tree, &P, &mut ev, &mut sc).unwrap()
        else {
            panic!()
        };
        assert_eq!((tree.parent(b), tree.action(b).seed, value), (Some(a), 103, -0.2));
        // MaxUCT with Q0 = 0: Q(a,b) = max(0, -0.2) = 0 is returned upwards, so
        // Q(root,a) = max(0.3, 0) = 0.3; both edges counted.
        assert_eq!((tree.edge_visits(b), tree.edge_q(b)), (1, 0.0));
        assert_eq!((tree.edge_visits(a), tree.edge_q(a)), (2, 0.3));
        // it 3: N(root) = 3 (no widening), UCB -> a (only child); N(a) = 2, |A(a)| = 1 is not
        // < 0.5 sqrt 2 -> UCB over a's children -> b; N(b) = 1 -> widen b: value 0.5.
        let Iteration::Expanded { node: c, value } =
            iterate(&mut tree, &P, &mut ev, &mut sc).unwrap()
        else {
            panic!()
        };
        assert_eq!((tree.parent(c), value), (Some(b), 0.5));
        assert_eq!(tree.edge_q(b), 0.5);
        assert_eq!(tree.edge_q(a), 0.5);
        assert_eq!(tree.visits(NodeId::ROOT), 3);
        // it 4: N(root) = 4: 1 < 0.5*2 is false; ... the script has one value left.
        iterate(&mut tree, &P, &mut ev, &mut sc).unwrap();
        assert!(ev.refills.is_empty());
        // The script is exhausted: the next iteration reports the budget.
        assert_eq!(iterate(&mut tree, &P, &mut ev, &mut sc).unwrap(), Iteration::BudgetExhausted);
    }

    #[test]
    fn an_empty_buffer_is_refilled_once_per_need() {
        // n_ca = 1 and k = alpha = 1 (widen on every visit): each widening after the first
        // at a node needs a refill.
        let p = SearchParams { k: 1.0, alpha: 1.0, c: 1.414 };
        let mut tree = Tree::new(1, 0.0);
        let mut ev = Scripted::new(vec![0.0; 4]);
        let mut sc = SearchScratch::default();
        for _ in 0..4 {
            iterate(&mut tree, &p, &mut ev, &mut sc).unwrap();
        }
        // Root widens at it 1 (uses its one candidate), at it 2 (refill), at it 3 (refill).
        assert_eq!(tree.num_children(NodeId::ROOT), 3);
        assert_eq!(ev.refills, vec![NodeId::ROOT, NodeId::ROOT]);
    }
}
