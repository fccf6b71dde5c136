//! One step of a descent, shared by the sequential search and the window search: count
//! the visit N(s) += 1, then either widen (take the next candidate, refilling an empty
//! buffer first, compute its magnitude, and add it as a new child) or pick a child by UCB (docs/algorithms.md
//! §2.2-2.4). The two loops differ only in what surrounds the step: the window counts
//! edge visits at descent and skips children in flight; the budget checks are theirs.

use super::search::SearchParams;
use super::tree::{NodeId, Tree, TreeAction};
use super::ucb::select_child;
use super::widening::progressive_widening_allows;
use crate::algos::RunError;

/// Where a descent step at a node led.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DescentStep {
    /// The node widened: `child` is the new node, not yet evaluated.
    Widened(NodeId),
    /// UCB picked an existing child to descend into.
    Selected(NodeId),
    /// The node did not widen and no child is selectable (the window search's children
    /// in flight).
    NoSelectable,
    /// The node widened but no candidate may be taken: the budget ran out.
    NoBudget,
}

/// Supplies a widening's action (a candidate's seed with its computed magnitude): `None`
/// when the budget no longer allows one.
pub(crate) type TakeCandidate<'a> =
    dyn FnMut(&mut Tree, NodeId) -> Result<Option<TreeAction>, RunError> + 'a;

/// One descent step at `s`. `take_candidate` supplies the widening's action (a popped
/// candidate seed, after a refill if the buffer is empty, see [`pop_or_refill`], with its
/// magnitude), or `None` when the budget no longer allows it.
pub(crate) fn descent_step(
    tree: &mut Tree,
    s: NodeId,
    params: &SearchParams,
    take_candidate: &mut TakeCandidate<'_>,
) -> Result<DescentStep, RunError> {
    let visits = tree.increment_visits(s);
    if progressive_widening_allows(tree.num_children(s), visits, params.k, params.alpha) {
        return Ok(match take_candidate(tree, s)? {
            Some(action) => DescentStep::Widened(tree.add_child(s, action)),
            None => DescentStep::NoBudget,
        });
    }
    Ok(match select_child(tree, s, params.c) {
        Some(child) => DescentStep::Selected(child),
        None => DescentStep::NoSelectable,
    })
}

/// The next candidate seed of `node`: popped from its buffer, or, when the buffer is
/// empty, after `refill` has filled it (`Ok(false)` from `refill`: the budget ran out,
/// `None`).
pub fn pop_or_refill(
    tree: &mut Tree,
    node: NodeId,
    refill: impl FnOnce(&mut Tree, NodeId) -> Result<bool, RunError>,
) -> Result<Option<u32>, RunError> {
    if let Some(seed) = tree.pop_candidate(node) {
        return Ok(Some(seed));
    }
    if !refill(tree, node)? {
        return Ok(None);
    }
    Ok(Some(tree.pop_candidate(node).expect("a refilled buffer holds n_ca >= 1 candidates")))
}

/// Copies freshly drawn candidate seeds into `node`'s buffer and marks it full.
pub fn store_candidates(tree: &mut Tree, node: NodeId, seeds: &[u32]) {
    tree.candidate_slots_mut(node).copy_from_slice(seeds);
    tree.set_candidates_full(node);
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: SearchParams = SearchParams { k: 1.0, alpha: 1.0, c: 1.414 };

    fn one(seed: u32) -> TreeAction {
        TreeAction { seed, magnitude: 0.5 }
    }

    #[test]
    fn a_node_that_may_widen_adds_a_child_from_its_buffer_or_a_refill() {
        let mut tree = Tree::new(1, 0.0);
        store_candidates(&mut tree, NodeId::ROOT, &[7]);
        let mut refills = 0;
        let mut take = |t: &mut Tree, n: NodeId| {
            let seed = pop_or_refill(t, n, |t, n| {
                refills += 1;
                store_candidates(t, n, &[8]);
                Ok(true)
            })?;
            Ok(seed.map(one))
        };
        // k = alpha = 1: N(s) = 1 and no children, 0 < 1 widens with the buffered seed 7.
        let DescentStep::Widened(a) = descent_step(&mut tree, NodeId::ROOT, &P, &mut take).unwrap()
        else {
            panic!("expected a widening")
        };
        assert_eq!(tree.action(a).seed, 7);
        // N(s) = 2, one child: 1 < 2 widens again; the buffer is empty, so it is refilled.
        let DescentStep::Widened(b) = descent_step(&mut tree, NodeId::ROOT, &P, &mut take).unwrap()
        else {
            panic!("expected a widening")
        };
        assert_eq!(tree.action(b).seed, 8);
        assert_eq!(refills, 1);
        assert_eq!(tree.visits(NodeId::ROOT), 2);
    }

    #[test]
    fn a_refill_refused_by_the_budget_is_no_budget() {
        let mut tree = Tree::new(1, 0.0);
        let mut take =
            |t: &mut Tree, n: NodeId| Ok(pop_or_refill(t, n, |_, _| Ok(false))?.map(one));
        assert_eq!(
            descent_step(&mut tree, NodeId::ROOT, &P, &mut take).unwrap(),
            DescentStep::NoBudget
        );
    }

    #[test]
    fn a_node_that_may_not_widen_picks_its_child_by_ucb() {
        // k = alpha = 0.5: with one child and N(s) = 2, 1 < 0.5 * sqrt(2) is false.
        let p = SearchParams { k: 0.5, alpha: 0.5, c: 1.414 };
        let mut tree = Tree::new(1, 0.0);
        let a = tree.add_child(NodeId::ROOT, one(3));
        tree.set_value(a, 0.2);
        tree.increment_visits(NodeId::ROOT);
        tree.set_edge(a, 1, 0.2);
        let mut take = |_: &mut Tree, _: NodeId| -> Result<Option<TreeAction>, RunError> {
            panic!("no widening expected")
        };
        assert_eq!(
            descent_step(&mut tree, NodeId::ROOT, &p, &mut take).unwrap(),
            DescentStep::Selected(a)
        );
    }
}
