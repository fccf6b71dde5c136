//! Parallel MCTSPO: each round selects up to B distinct leaves, evaluates them in
//! parallel, and backs them up in selection order (leaf parallelisation with virtual
//! visits; Chaslot et al. 2008, algorithms.md §4.3).
//!
//! Selection is sequential and is the sequential search's descent with two changes:
//! - the edge count N(s,a) is incremented when a descent passes the edge (a virtual
//!   visit) instead of at backup, so later descents of the same round see it and the
//!   exploration term steers them elsewhere; the backup then only updates Q;
//! - a child still being evaluated this round is not selectable. A descent that finds
//!   nothing selectable keeps its virtual visits until the round ends (a virtual loss on
//!   that path), so the next descent goes elsewhere; at most B such descents are tried a
//!   round, and their visits are undone after the backups. A widening decided on N(s)
//!   that includes such a visit stands.
//!
//! Every new leaf is a new node, so the leaves of a round are distinct. With B = 1 no
//! descent can observe a virtual visit, and the search is the sequential one exactly.
//! The result depends on (seed, B) only: selection, candidate seeds and recording are
//! sequential in leaf order; only the rollouts and safe mutations run in parallel, each
//! leaf on its own worker state.

use std::sync::OnceLock;

use super::node_worker::{CandidateStats, NodeWorker, RolloutCount};
use super::policy_evaluator::EvaluationState;
use super::search::SearchParams;
use super::tree::{NodeId, Tree, TreeAction};
use super::ucb::select_child;
use super::widening::progressive_widening_allows;
use crate::algos::RunError;
use crate::algos::parallel::{Workers, items_certain_to_run};
use crate::algos::safe_mutation::PreparedParent;
use crate::rollout::Episode;

/// One selected leaf and the edges from the root to it.
#[derive(Clone, Debug, Default)]
struct Selection {
    leaf: Option<NodeId>,
    path: Vec<NodeId>,
}

/// Reusable buffers of [`iterate_round`].
#[derive(Default)]
pub struct RoundScratch {
    selections: Vec<Selection>,
    descent: Vec<NodeId>,
    visited: Vec<NodeId>,
    /// Virtual visits of blocked descents, undone when the round ends.
    blocked_nodes: Vec<NodeId>,
    blocked_edges: Vec<NodeId>,
    params: Vec<Vec<f32>>,
    seeds: Vec<Vec<u32>>,
    episodes: Vec<Episode>,
    prepared: Vec<PreparedParent>,
    refill: Vec<TreeAction>,
    refill_params: Vec<f32>,
}

/// What a round did.
#[derive(Clone, Debug, PartialEq)]
pub enum Round {
    /// These leaves (distinct nodes) were evaluated and backed up, in this order.
    Expanded(Vec<NodeId>),
    BudgetExhausted,
}

/// Refills `node`'s empty candidate buffer on the first worker (one counted rollout for a
/// non-root node), as the sequential evaluator does. `false`: the budget ran out first.
fn refill(
    tree: &mut Tree,
    node: NodeId,
    state: &mut EvaluationState<'_, '_>,
    workers: &Workers<NodeWorker>,
    scratch: &mut RoundScratch,
) -> Result<bool, RunError> {
    let n_ca = tree.n_ca();
    scratch.refill.resize(n_ca, TreeAction { seed: 0, magnitude: 0.0 });
    if node == NodeId::ROOT {
        state.root_candidates(&mut scratch.refill);
    } else {
        if state.recorder().exhausted() {
            return Ok(false);
        }
        scratch.refill_params.resize(state.shape().num_params(), 0.0);
        state.rebuild(tree, node, &mut scratch.refill_params)?;
        let mut w = workers.first();
        let r = w.rollout(&scratch.refill_params)?;
        state.count_rollout(node, r);
        let seeds = state.draw_seeds(n_ca).to_vec();
        let st = w.candidates(&scratch.refill_params, &seeds, state.dmax(), &mut scratch.refill)?;
        state.candidate_stats += st;
    }
    tree.candidate_slots_mut(node).copy_from_slice(&scratch.refill);
    tree.set_candidates_full(node);
    Ok(true)
}

/// How a descent ended.
enum Descent {
    Leaf(NodeId),
    /// Every selectable path ran into children still being evaluated.
    Blocked,
    /// The budget no longer covers this leaf (the descent was undone).
    OutOfBudget,
}

/// One descent with virtual visits.
#[allow(clippy::too_many_arguments)]
fn descend(
    tree: &mut Tree,
    params: &SearchParams,
    state: &mut EvaluationState<'_, '_>,
    workers: &Workers<NodeWorker>,
    scratch: &mut RoundScratch,
    index: usize,
    max_leaf_steps: u64,
) -> Result<Descent, RunError> {
    scratch.descent.clear();
    scratch.visited.clear();
    let certain = |state: &EvaluationState<'_, '_>| {
        items_certain_to_run(state.recorder().remaining(), max_leaf_steps, index + 1) > index
    };
    let mut s = NodeId::ROOT;
    let mut blocked = false;
    let leaf = loop {
        let visits = tree.increment_visits(s);
        scratch.visited.push(s);
        if progressive_widening_allows(tree.num_children(s), visits, params.k, params.alpha) {
            let action = match tree.pop_candidate(s) {
                Some(a) => a,
                None => {
                    if !refill(tree, s, state, workers, scratch)? || !certain(state) {
                        break None;
                    }
                    tree.pop_candidate(s).expect("a refilled buffer holds n_ca >= 1 candidates")
                }
            };
            let child = tree.add_child(s, action);
            scratch.descent.push(child);
            break Some(child);
        }
        match select_child(tree, s, params.c) {
            Some(child) => {
                scratch.descent.push(child);
                s = child;
            }
            None => {
                blocked = true;
                break None;
            }
        }
    };
    if leaf.is_some() || blocked {
        // Virtual visits: the edges count this descent now, not at backup.
        for &child in &scratch.descent {
            let (v, q) = (tree.edge_visits(child), tree.edge_q(child));
            tree.set_edge(child, v + 1, q);
        }
    }
    match leaf {
        Some(leaf) => Ok(Descent::Leaf(leaf)),
        None if blocked => {
            scratch.blocked_nodes.extend_from_slice(&scratch.visited);
            scratch.blocked_edges.extend_from_slice(&scratch.descent);
            Ok(Descent::Blocked)
        }
        None => {
            for &n in &scratch.visited {
                tree.decrement_visits(n);
            }
            Ok(Descent::OutOfBudget)
        }
    }
}

/// Undoes the virtual visits of the round's blocked descents.
fn undo_blocked(tree: &mut Tree, scratch: &mut RoundScratch) {
    for &n in &scratch.blocked_nodes {
        tree.decrement_visits(n);
    }
    for &child in &scratch.blocked_edges {
        let (v, q) = (tree.edge_visits(child), tree.edge_q(child));
        tree.set_edge(child, v - 1, q);
    }
    scratch.blocked_nodes.clear();
    scratch.blocked_edges.clear();
}

/// One round of up to `leaves` leaves. The root is evaluated alone on the first round.
pub fn iterate_round(
    tree: &mut Tree,
    params: &SearchParams,
    state: &mut EvaluationState<'_, '_>,
    workers: &Workers<NodeWorker>,
    leaves: usize,
    max_leaf_steps: u64,
    scratch: &mut RoundScratch,
) -> Result<Round, RunError> {
    let n_ca = tree.n_ca();
    let p = state.shape().num_params();
    if !tree.is_evaluated(NodeId::ROOT) {
        if state.recorder().exhausted() {
            return Ok(Round::BudgetExhausted);
        }
        let mut cands = vec![TreeAction { seed: 0, magnitude: 0.0 }; n_ca];
        let zeros = vec![0.0f32; p];
        let r = workers.first().rollout(&zeros)?;
        state.count_rollout(NodeId::ROOT, r);
        state.root_candidates(&mut cands);
        tree.set_value(NodeId::ROOT, r.ret);
        tree.candidate_slots_mut(NodeId::ROOT).copy_from_slice(&cands);
        tree.set_candidates_full(NodeId::ROOT);
        return Ok(Round::Expanded(vec![NodeId::ROOT]));
    }
    // Selection, in leaf order.
    scratch.selections.clear();
    let mut blocked = 0;
    while scratch.selections.len() < leaves && blocked < 4 * leaves {
        let index = scratch.selections.len();
        if items_certain_to_run(state.recorder().remaining(), max_leaf_steps, index + 1) <= index {
            break;
        }
        match descend(tree, params, state, workers, scratch, index, max_leaf_steps)? {
            Descent::Leaf(leaf) => scratch
                .selections
                .push(Selection { leaf: Some(leaf), path: scratch.descent.clone() }),
            Descent::Blocked => blocked += 1,
            Descent::OutOfBudget => break,
        }
    }
    let n = scratch.selections.len();
    if n == 0 {
        undo_blocked(tree, scratch);
        // No leaf is pending at the start of a round, so the first descent can only fail
        // for want of budget.
        return Ok(Round::BudgetExhausted);
    }
    // Parameters and candidate seeds, sequentially in leaf order.
    scratch.params.resize_with(n, Vec::new);
    scratch.seeds.resize_with(n, Vec::new);
    for b in 0..n {
        let leaf = scratch.selections[b].leaf.expect("selected");
        scratch.params[b].resize(p, 0.0);
        let mut buf = std::mem::take(&mut scratch.params[b]);
        state.rebuild(tree, leaf, &mut buf)?;
        scratch.params[b] = buf;
        scratch.seeds[b].clear();
        let seeds = state.draw_seeds(n_ca);
        scratch.seeds[b].extend_from_slice(seeds);
    }
    // Rollouts and each leaf's parent pass in parallel, then one task per candidate
    // reading the shared pass, so unequal line searches balance across threads (a
    // candidate's floats do not depend on which others share its call).
    let dmax = state.dmax();
    scratch.episodes.resize_with(n, Episode::default);
    scratch.prepared.resize_with(n, PreparedParent::new);
    let params_ref = &scratch.params;
    let seeds_ref = &scratch.seeds;
    let cand_slots: Vec<OnceLock<Result<(CandidateStats, TreeAction), RunError>>> =
        (0..n * n_ca).map(|_| OnceLock::new()).collect();
    let roll_slots: Vec<OnceLock<Result<RolloutCount, RunError>>> =
        (0..n).map(|_| OnceLock::new()).collect();
    // One parallel section a round: each leaf's task rolls out and prepares, then spawns
    // its candidates' tasks, which any idle thread may take.
    rayon::scope(|scope| {
        let (cand_slots, roll_slots) = (&cand_slots, &roll_slots);
        for (b, (ep, prep)) in
            scratch.episodes[..n].iter_mut().zip(scratch.prepared[..n].iter_mut()).enumerate()
        {
            scope.spawn(move |scope| {
                let r = workers.with(|w| {
                    let r = w.rollout_into(&params_ref[b], ep)?;
                    w.prepare(&params_ref[b], ep, prep)?;
                    Ok(r)
                });
                let ok = r.is_ok();
                let _ = roll_slots[b].set(r);
                if !ok {
                    return;
                }
                let (ep, prep): (&Episode, &PreparedParent) = (ep, prep);
                for c in 0..n_ca {
                    scope.spawn(move |_| {
                        let res = workers.with(|w| {
                            let mut out = [TreeAction { seed: 0, magnitude: 0.0 }];
                            let st = w.candidates_prepared(
                                &params_ref[b],
                                ep,
                                prep,
                                &seeds_ref[b][c..c + 1],
                                dmax,
                                &mut out,
                            )?;
                            Ok((st, out[0]))
                        });
                        let _ = cand_slots[b * n_ca + c].set(res);
                    });
                }
            });
        }
    });
    let mut rollouts = Vec::with_capacity(n);
    for slot in roll_slots {
        rollouts.push(slot.into_inner().expect("every leaf task ran")?);
    }
    let made: Vec<Result<(CandidateStats, TreeAction), RunError>> =
        cand_slots.into_iter().map(|s| s.into_inner().expect("every candidate task ran")).collect();
    let mut evaluated = Vec::with_capacity(n);
    let mut made = made.into_iter();
    for (b, r) in rollouts.into_iter().enumerate() {
        let leaf = scratch.selections[b].leaf.expect("selected");
        state.count_rollout(leaf, r);
        for c in 0..n_ca {
            let (st, action) = made.next().expect("one result per task")?;
            state.candidate_stats += st;
            tree.candidate_slots_mut(leaf)[c] = action;
        }
        tree.set_value(leaf, r.ret);
        tree.set_candidates_full(leaf);
        state.cache_insert(leaf, &scratch.params[b]);
        evaluated.push(leaf);
    }
    // MaxUCT backups in leaf order; the edge counts were taken at selection.
    for sel in &scratch.selections {
        let mut q = tree.value(sel.leaf.expect("selected"));
        for &child in sel.path.iter().rev() {
            let updated = tree.edge_q(child).max(q);
            let v = tree.edge_visits(child);
            tree.set_edge(child, v, updated);
            q = updated;
        }
    }
    undo_blocked(tree, scratch);
    Ok(Round::Expanded(evaluated))
}
