//! Parallel MCTSPO: up to B leaves in flight at once (leaf parallelisation with virtual
//! visits; Chaslot et al. 2008, docs/algorithms.md §7; the in-flight visit counts are the
//! "unobserved samples" of WU-UCT, Liu et al., ICLR 2020), in a sliding window that keeps
//! the result a function of (seed, B) alone.
//!
//! Leaves are numbered in selection order, and leaf j is selected only after leaves
//! 0..=j-B have been recorded and backed up, in index order: the tree a selection sees
//! never depends on which evaluation finished first, and with B = 1 the search is the
//! sequential one exactly. Selection is the sequential descent with two changes:
//! - the edge count N(s,a) is incremented when a descent passes the edge (a virtual
//!   visit) instead of at backup, so the next descent's exploration term steers it
//!   elsewhere; the backup then only updates Q;
//! - a child still being evaluated is not selectable. A descent that runs only into such
//!   children keeps its virtual visits while the window is filled (a virtual loss on that
//!   path, so the next descent goes elsewhere); at most 4B such descents are tried per
//!   admission, and their visits are undone afterwards. A widening decided on an N(s)
//!   that includes such a visit stands.
//!
//! Every new leaf is a new node, so the leaves in flight are distinct. A leaf is one task
//! on a pool of `--threads` threads: the walk of its parent's route (a cached ancestor
//! and fold steps), the safe mutation that gives its magnitude (on the parent's stored
//! episode), the fold step to its own parameters, its rollout; the task sends them back
//! in the coordinator's own buffers, and its parameters become its cache entry without a
//! copy. The coordinating thread is one of the pool's: its serial part (selection, the
//! parents' routes, refills with its own worker, recording, backups) is a few per cent
//! of a round (`bench --what mctspo` measures it); while it waits for the oldest leaf it
//! runs the oldest task that no thread has started (tasks are taken first in, first
//! out by every thread, so the leaf the window waits on is never left behind newer
//! ones), and sleeps only once every task has been started. Selection never reads a
//! magnitude (a leaf in flight is not selectable, and nothing below it exists), so the
//! leaf enters the tree with its magnitude unknown (NaN) and gets it when it is
//! recorded, in index order: the tree at
//! every safe point, and so every checkpoint, is the same whatever finished first.
//! A candidate depends only on its parent's parameters, episode, seed and slot, so
//! computing it on a worker gives the sequential search's bits.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::backup::{EdgeVisits, back_up_path};
use super::descent::{DescentStep, descent_step, pop_or_refill, store_candidates};
use super::episode_store::StoredEpisode;
use super::node_worker::{CandidateStats, LeafStart, NodeWorker, RolloutCount};
use super::policy_evaluator::{EvaluationState, evaluate_node, rebuild_from_root};
use super::route::Route;
use super::search::SearchParams;
use super::tree::{NodeId, Tree};
use crate::algos::RunError;
use crate::algos::parallel::{Workers, items_certain_to_run};

/// Reusable buffers of [`run_window`].
#[derive(Default)]
pub struct WindowScratch {
    descent: Vec<NodeId>,
    visited: Vec<NodeId>,
    /// Virtual visits of blocked descents, undone once the window is filled.
    blocked_nodes: Vec<NodeId>,
    blocked_edges: Vec<NodeId>,
    refill: RefillScratch,
    /// Parameter buffers lent to leaf tasks and given back with their outcomes.
    param_buffers: Vec<Vec<f32>>,
    /// Where the window's time went, summed over calls of [`run_window`].
    pub(crate) times: WindowTimes,
    /// Each recorded leaf's task time, in index order, when `Some` (the bench's
    /// schedule bound; a run keeps none).
    pub(crate) task_log: Option<Vec<Duration>>,
}

/// Where a window search's time goes: the coordinator's own work (the serial part of
/// every round: selection, the parents' rebuilds, refills, recording, backups), the time
/// it slept waiting for the oldest leaf, and the time the leaf tasks took on the
/// workers (safe mutation, fold step, rollout).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WindowTimes {
    pub(crate) coordinator: Duration,
    pub(crate) waiting: Duration,
    pub(crate) tasks: Duration,
    pub(crate) leaves: u64,
}

impl WindowTimes {
    /// The coordinator's share of all the work done: the serial fraction s of Amdahl's
    /// law, if every task could run beside every other.
    pub(crate) fn serial_share(&self) -> f64 {
        let serial = self.coordinator.as_secs_f64();
        let total = serial + self.tasks.as_secs_f64();
        if total > 0.0 { serial / total } else { 0.0 }
    }

    /// Amdahl's law: the speed-up over one thread that `threads` workers give when a
    /// share `serial_share` of the work cannot be spread (a window at least as wide as
    /// the pool).
    pub(crate) fn amdahl_speedup(serial_share: f64, threads: usize) -> f64 {
        1.0 / (serial_share + (1.0 - serial_share) / threads.max(1) as f64)
    }
}

/// The speed-up over one thread that the window's order alone allows `threads` workers
/// for leaf tasks of the times in `tasks` (index order): leaf j starts once a worker is
/// free and leaf j - width has finished (records are in index order, so that is once
/// every leaf before it has). The coordinator's own work is left out (Amdahl's law
/// charges it), so this is what unequal episodes cost a window of `width`.
pub(crate) fn window_order_speedup(tasks: &[Duration], width: usize, threads: usize) -> f64 {
    let mut free_at = vec![0.0f64; threads.max(1)];
    let mut recorded_at: Vec<f64> = Vec::with_capacity(tasks.len());
    let mut last_record = 0.0f64;
    for (j, task) in tasks.iter().enumerate() {
        let admitted = if j >= width { recorded_at[j - width] } else { 0.0 };
        let (w, free) = free_at
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("at least one worker");
        let finish = admitted.max(free) + task.as_secs_f64();
        free_at[w] = finish;
        last_record = last_record.max(finish);
        recorded_at.push(last_record);
    }
    let work: f64 = tasks.iter().map(Duration::as_secs_f64).sum();
    if last_record > 0.0 { work / last_record } else { 1.0 }
}

/// The coordinator's buffers for refills.
#[derive(Default)]
struct RefillScratch {
    params: Vec<f32>,
    seeds: Vec<u32>,
}

/// Refills `node`'s empty candidate buffer on the coordinator's own worker (one counted
/// rollout for a non-root node), as the sequential evaluator does. `false`: the budget
/// ran out first. (A descent starts only once its item is certain to fit after the
/// leaves in flight, so the refill, which takes that item's place in index order, keeps
/// the cap rule.)
fn refill(
    tree: &mut Tree,
    node: NodeId,
    state: &mut EvaluationState<'_, '_>,
    own: &mut NodeWorker,
    buffers: &mut RefillScratch,
) -> Result<bool, RunError> {
    buffers.seeds.resize(tree.n_ca(), 0);
    if node == NodeId::ROOT {
        state.draw_candidate_seeds(&mut buffers.seeds);
    } else {
        if state.recorder().exhausted() {
            return Ok(false);
        }
        buffers.params.resize(state.shape().num_params(), 0.0);
        state.rebuild(tree, node, &mut buffers.params)?;
        evaluate_node(state, own, node, &buffers.params, &mut buffers.seeds)?;
    }
    store_candidates(tree, node, &buffers.seeds);
    Ok(true)
}

/// How a descent ended.
enum Descent {
    /// A new leaf, and what its worker computes before its rollout.
    Leaf(NodeId, LeafStart),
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
    own: &mut NodeWorker,
    scratch: &mut WindowScratch,
    index: usize,
    max_leaf_steps: u64,
) -> Result<Descent, RunError> {
    scratch.descent.clear();
    scratch.visited.clear();
    let certain = |state: &EvaluationState<'_, '_>| {
        items_certain_to_run(state.recorder().remaining(), max_leaf_steps, index + 1) > index
    };
    let WindowScratch { descent, visited, refill: buffers, .. } = scratch;
    let mut start = None;
    let mut take = |tree: &mut Tree, node: NodeId| {
        // A refill spends a rollout, after which this leaf must still be certain to fit.
        let seed = pop_or_refill(tree, node, |tree, node| {
            Ok(refill(tree, node, state, own, buffers)? && certain(state))
        })?;
        match seed {
            Some(seed) => {
                let (action, leaf_start) = state.take_for_worker(tree, node, seed, own)?;
                start = Some(leaf_start);
                Ok(Some(action))
            }
            None => Ok(None),
        }
    };
    let mut s = NodeId::ROOT;
    let mut blocked = false;
    let leaf = loop {
        visited.push(s);
        match descent_step(tree, s, params, &mut take)? {
            DescentStep::Widened(child) => {
                descent.push(child);
                break Some(child);
            }
            DescentStep::Selected(child) => {
                descent.push(child);
                s = child;
            }
            DescentStep::NoSelectable => {
                blocked = true;
                break None;
            }
            DescentStep::NoBudget => break None,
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
        Some(leaf) => {
            let start = start.expect("a widened descent took a candidate");
            Ok(Descent::Leaf(leaf, start))
        }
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

/// Undoes the virtual visits of blocked descents.
fn undo_blocked(tree: &mut Tree, scratch: &mut WindowScratch) {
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

/// Evaluates the root (the zero network) with one counted rollout; its candidates are
/// fresh initialisation seeds. `false`: the budget is already spent.
fn evaluate_root(
    tree: &mut Tree,
    state: &mut EvaluationState<'_, '_>,
    own: &mut NodeWorker,
) -> Result<bool, RunError> {
    if state.recorder().exhausted() {
        return Ok(false);
    }
    let mut seeds = vec![0u32; tree.n_ca()];
    let zeros = vec![0.0f32; state.shape().num_params()];
    let ret = evaluate_node(state, own, NodeId::ROOT, &zeros, &mut seeds)?;
    tree.set_value(NodeId::ROOT, ret);
    store_candidates(tree, NodeId::ROOT, &seeds);
    Ok(true)
}

/// Told each evaluated leaf, the leaves still in flight, the state and the tree.
pub(crate) type LeafObserver<'a> =
    dyn FnMut(NodeId, &[NodeId], &EvaluationState<'_, '_>, &Tree) + Send + 'a;

/// A leaf being evaluated by the window search.
struct InFlight {
    index: usize,
    leaf: NodeId,
    path: Vec<NodeId>,
    seeds: Vec<u32>,
    /// The candidate slot of a leaf whose magnitude its task computes (not a root child).
    slot: Option<usize>,
}

/// A leaf in flight as a checkpoint saves it: selected, its seeds drawn, not yet
/// recorded. A resume evaluates it again (its candidate and episode depend only on its
/// parent's parameters, its seed and slot) and records it in its turn.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SavedLeaf {
    index: usize,
    leaf: NodeId,
    path: Vec<NodeId>,
    seeds: Vec<u32>,
    /// The slot its candidate was popped from, for a leaf below depth 1: its magnitude is
    /// not in the saved tree, and a resume computes it again on a rerun of the parent.
    slot: Option<usize>,
}

/// Where the window search stands between two recorded leaves (the tree and the
/// evaluation state are saved beside it).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WindowPosition {
    next_index: usize,
    evaluated: u64,
    in_flight: Vec<SavedLeaf>,
}

impl WindowPosition {
    /// Whether a saved window fits `tree` and a window of `width`: at most `width` leaves
    /// in flight, in selection order with distinct indices below `next_index` (the
    /// coordinator waits for each index once), every node in range, each path ending at
    /// its leaf, `n_ca` seeds a leaf.
    pub(crate) fn check_restored(&self, tree: &Tree, width: usize) -> Result<(), String> {
        if self.in_flight.len() > width {
            return Err(format!(
                "{} leaves in flight in a window of {width}",
                self.in_flight.len()
            ));
        }
        let mut prev: Option<usize> = None;
        for leaf in &self.in_flight {
            if leaf.index >= self.next_index || prev.is_some_and(|p| leaf.index <= p) {
                return Err(format!("leaf index {} out of order", leaf.index));
            }
            prev = Some(leaf.index);
            if leaf.leaf.index() >= tree.len() || leaf.path.iter().any(|n| n.index() >= tree.len())
            {
                return Err(format!("a leaf in flight names a node beyond {}", tree.len()));
            }
            if leaf.path.last().is_some_and(|&l| l != leaf.leaf) {
                return Err("a leaf's path does not end at the leaf".into());
            }
            if leaf.seeds.len() != tree.n_ca() {
                return Err(format!("{} seeds for {} candidates", leaf.seeds.len(), tree.n_ca()));
            }
            let root_child = tree.depth(leaf.leaf) == 1;
            match leaf.slot {
                None if root_child => {}
                Some(slot) if !root_child && tree.depth(leaf.leaf) > 1 && slot < tree.n_ca() => {}
                _ => return Err(format!("leaf {} has no candidate slot it fits", leaf.index)),
            }
        }
        Ok(())
    }
}

/// Called between two recorded leaves with the tree, the state and the window's
/// position: where a checkpoint is taken (and a stop request ends the search).
pub(crate) type SafePoint<'a> =
    dyn FnMut(&Tree, &EvaluationState<'_, '_>, WindowPosition) -> Result<(), RunError> + Send + 'a;

/// A leaf's task: where its parameters come from, and the coordinator's buffers its
/// parent's and its own parameters and its episode are written into.
struct LeafTask {
    start: LeafStart,
    parent_params: Vec<f32>,
    params: Vec<f32>,
    episode: StoredEpisode,
}

/// What a leaf's task sends back: its magnitude and safe-mutation count, its rollout, the
/// task with its parameters and episode (for its own candidates) written, and how long it
/// took.
struct LeafDone {
    magnitude: f32,
    stats: CandidateStats,
    rollout: RolloutCount,
    task: LeafTask,
    took: Duration,
}

type LeafOutcome = Result<LeafDone, RunError>;

/// What a window search runs on: its constants, the pool and per-thread workers that
/// evaluate leaves, the window's width B and the longest a leaf's episode can be.
pub struct WindowSearch<'a> {
    /// The search constants.
    pub params: SearchParams,
    /// The pool the leaves run on.
    pub pool: &'a rayon::ThreadPool,
    /// One node worker per pool thread.
    pub workers: &'a Workers<NodeWorker>,
    /// The window's width B: leaves in flight at once.
    pub width: usize,
    /// The most env steps one leaf's episode can take.
    pub max_leaf_steps: u64,
}

/// What a window search tells its caller: each recorded leaf, and each safe point.
pub struct WindowHooks<'h, 'a> {
    /// Called for each leaf, in the order it is recorded.
    pub on_leaf: &'h mut LeafObserver<'a>,
    /// Called at each safe point.
    pub safe_point: &'h mut SafePoint<'a>,
}

/// The sliding-window search: leaves are numbered in selection order, up to `width` are
/// in flight at once, and leaf j is selected only after leaves 0..=j-width have been
/// recorded and backed up, in index order. The tree a selection sees therefore depends
/// on (seed, width) only, never on which task finished first; with `width = 1` it is the
/// sequential search. A long episode delays only the admission of the next leaf, not a
/// whole round. `hooks.on_leaf` is told the evaluated leaf and the leaves still in
/// flight. `own` is the coordinator's worker (the root, refills).
pub fn run_window(
    tree: &mut Tree,
    search: &WindowSearch<'_>,
    state: &mut EvaluationState<'_, '_>,
    own: &mut NodeWorker,
    scratch: &mut WindowScratch,
    hooks: WindowHooks<'_, '_>,
    resume: Option<WindowPosition>,
) -> Result<u64, RunError> {
    let WindowSearch { ref params, pool, workers, width, max_leaf_steps } = *search;
    let WindowHooks { on_leaf, safe_point } = hooks;
    let n_ca = tree.n_ca();
    let begun = Instant::now();
    let mut idle = Idle::default();
    let not_started = AtomicUsize::new(0);
    if resume.is_none() {
        if !evaluate_root(tree, state, own)? {
            return Ok(0);
        }
        on_leaf(NodeId::ROOT, &[], state, tree);
    }
    // The coordinator is one of the pool's threads: between its own steps it runs the
    // oldest leaf task not yet started, and it sleeps only when every task has been
    // started. Tasks go first in, first out (`scope_fifo`): with rayon's default, the
    // coordinator's own thread takes its newest task, and the oldest leaf, which the
    // window waits on, ran last (1.5x at 2 threads, against 1.75x first in, first out).
    let evaluated = pool.scope_fifo(|scope| -> Result<u64, RunError> {
        let (tx, rx) = mpsc::channel::<(usize, LeafOutcome)>();
        let spawn = |index: usize, task: LeafTask| {
            spawn_leaf(scope, workers, &not_started, tx.clone(), index, task)
        };
        let mut in_flight: VecDeque<InFlight> = VecDeque::new();
        let mut arrived: HashMap<usize, LeafOutcome> = HashMap::new();
        let (mut next_index, mut evaluated) = (0usize, 1u64);
        if let Some(pos) = resume {
            (next_index, evaluated) = (pos.next_index, pos.evaluated);
            for saved in pos.in_flight {
                let start = resumed_start(tree, state, &saved)?;
                spawn(saved.index, lend(start, scratch, state));
                in_flight.push_back(InFlight::resumed(saved));
            }
        }
        loop {
            safe_point(tree, state, position(next_index, evaluated, &in_flight))?;
            // Admit leaves while the window has room and the budget covers them.
            let mut blocked = 0;
            while in_flight.len() < width && blocked < 4 * width {
                let k = in_flight.len();
                if items_certain_to_run(state.recorder().remaining(), max_leaf_steps, k + 1) <= k {
                    break;
                }
                match descend(tree, params, state, own, scratch, k, max_leaf_steps)? {
                    Descent::Leaf(leaf, start) => {
                        let slot = match start {
                            LeafStart::Mutation { slot: (index, _), .. } => Some(index),
                            LeafStart::Initialisation { .. } => None,
                        };
                        let seeds = state.draw_seeds(n_ca).to_vec();
                        let index = next_index;
                        next_index += 1;
                        spawn(index, lend(start, scratch, state));
                        let path = scratch.descent.clone();
                        in_flight.push_back(InFlight { index, leaf, path, seeds, slot });
                    }
                    Descent::Blocked => blocked += 1,
                    Descent::OutOfBudget => break,
                }
            }
            undo_blocked(tree, scratch);
            let Some(head) = in_flight.pop_front() else { break };
            let done = wait_for(head.index, &mut arrived, &rx, &not_started, &mut idle)?;
            record_leaf(tree, state, scratch, &head, done);
            evaluated += 1;
            let pending: Vec<NodeId> = in_flight.iter().map(|f| f.leaf).collect();
            on_leaf(head.leaf, &pending, state, tree);
        }
        Ok(evaluated)
    });
    scratch.times.waiting += idle.waiting;
    scratch.times.coordinator += begun.elapsed().saturating_sub(idle.waiting + idle.working);
    evaluated
}

/// The window's position for a safe point.
fn position(next_index: usize, evaluated: u64, in_flight: &VecDeque<InFlight>) -> WindowPosition {
    let in_flight = in_flight
        .iter()
        .map(|f| SavedLeaf {
            index: f.index,
            leaf: f.leaf,
            path: f.path.clone(),
            seeds: f.seeds.clone(),
            slot: f.slot,
        })
        .collect();
    WindowPosition { next_index, evaluated, in_flight }
}

impl InFlight {
    fn resumed(saved: SavedLeaf) -> Self {
        let SavedLeaf { index, leaf, path, seeds, slot } = saved;
        InFlight { index, leaf, path, seeds, slot }
    }
}

/// The coordinator's time away from its own work: asleep, or running a leaf task.
#[derive(Default)]
struct Idle {
    waiting: Duration,
    working: Duration,
}

/// Spawns leaf `index`'s task: expand (route, safe mutation, fold step), roll out, and
/// send the outcome back on `tx`.
fn spawn_leaf<'scope>(
    scope: &rayon::ScopeFifo<'scope>,
    workers: &'scope Workers<NodeWorker>,
    not_started: &'scope AtomicUsize,
    tx: mpsc::Sender<(usize, LeafOutcome)>,
    index: usize,
    mut task: LeafTask,
) {
    not_started.fetch_add(1, Ordering::Relaxed);
    scope.spawn_fifo(move |_| {
        not_started.fetch_sub(1, Ordering::Relaxed);
        // A panicking task still answers, so the coordinator never waits forever; the
        // run ends with the panic as its error.
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            workers.with(|w| -> LeafOutcome {
                let t0 = Instant::now();
                let (magnitude, stats) =
                    w.expand(&task.start, &mut task.parent_params, &mut task.params)?;
                // The worker's own episode buffer during the rollout, one copy into the
                // coordinator's buffer after it.
                let rollout = w.rollout(&task.params)?;
                task.episode.copy_from(w.episode());
                Ok(LeafDone { magnitude, stats, rollout, task, took: t0.elapsed() })
            })
        }))
        .unwrap_or_else(|panic| Err(RunError::from_panic(panic.as_ref())));
        let _ = tx.send((index, outcome));
    });
}

/// Leaf `index`'s outcome: until it is back, run the oldest task no other thread has
/// started, then sleep.
fn wait_for(
    index: usize,
    arrived: &mut HashMap<usize, LeafOutcome>,
    rx: &mpsc::Receiver<(usize, LeafOutcome)>,
    not_started: &AtomicUsize,
    idle: &mut Idle,
) -> LeafOutcome {
    loop {
        if let Some(o) = arrived.remove(&index) {
            return o;
        }
        if let Ok((i, o)) = rx.try_recv() {
            arrived.insert(i, o);
            continue;
        }
        let t0 = Instant::now();
        if not_started.load(Ordering::Relaxed) > 0
            && let Some(rayon::Yield::Executed) = rayon::yield_local()
        {
            idle.working += t0.elapsed();
            continue;
        }
        let (i, o) = rx.recv().expect("a spawned leaf task always sends its outcome");
        idle.waiting += t0.elapsed();
        arrived.insert(i, o);
    }
}

/// Records the oldest leaf, in its turn: its magnitude, count, value and candidates, its
/// episode and parameters into the store and the cache (the buffers the cache lets go of
/// back to the lending pool), and its backup.
fn record_leaf(
    tree: &mut Tree,
    state: &mut EvaluationState<'_, '_>,
    scratch: &mut WindowScratch,
    head: &InFlight,
    done: LeafDone,
) {
    scratch.times.tasks += done.took;
    scratch.times.leaves += 1;
    if let Some(log) = &mut scratch.task_log {
        log.push(done.took);
    }
    let r = done.rollout;
    tree.set_magnitude(head.leaf, done.magnitude);
    state.add_candidate_stats(done.stats);
    state.count_rollout(head.leaf, r);
    tree.set_value(head.leaf, r.ret);
    store_candidates(tree, head.leaf, &head.seeds);
    let LeafTask { start, parent_params, params: leaf_params, episode } = done.task;
    state.episodes.insert(head.leaf, episode);
    scratch.param_buffers.extend(state.cache_insert_owned(head.leaf, leaf_params));
    scratch.param_buffers.push(parent_params);
    if let LeafStart::Mutation { episode: Some(read), .. } = start {
        state.episodes.give_back(read);
    }
    back_up_path(tree, &head.path, r.ret, EdgeVisits::CountedAtDescent);
}

/// The task of a leaf from `start`, with buffers for its parameters and episode.
fn lend(
    start: LeafStart,
    scratch: &mut WindowScratch,
    state: &mut EvaluationState<'_, '_>,
) -> LeafTask {
    LeafTask {
        start,
        parent_params: scratch.param_buffers.pop().unwrap_or_default(),
        params: scratch.param_buffers.pop().unwrap_or_default(),
        episode: state.episodes.spare_buffer(),
    }
}

/// What the task of a leaf saved in flight computes again: a root child's initialisation,
/// or its candidate at its parent's parameters (rebuilt from the root, touching no cache
/// or counter) on a rerun of the parent.
fn resumed_start(
    tree: &Tree,
    state: &EvaluationState<'_, '_>,
    saved: &SavedLeaf,
) -> Result<LeafStart, RunError> {
    let action = tree.action(saved.leaf);
    let Some(slot) = saved.slot else {
        return Ok(LeafStart::Initialisation { seed: action.seed, magnitude: action.magnitude });
    };
    let parent = tree.parent(saved.leaf).expect("a leaf in flight has a parent");
    let mut parent_params = vec![0.0f32; state.shape().num_params()];
    rebuild_from_root(state.shape(), tree, parent, &mut parent_params)?;
    Ok(LeafStart::Mutation {
        seed: action.seed,
        slot: (slot, tree.n_ca()),
        dmax: state.dmax(),
        parent: Route::at(parent_params),
        episode: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(times: &[u64]) -> Vec<Duration> {
        times.iter().map(|&t| Duration::from_millis(t)).collect()
    }

    #[test]
    fn equal_tasks_in_a_window_as_wide_as_the_pool_keep_every_worker_busy() {
        // Sums of milliseconds in seconds are not exact in binary: a tolerance, not ==.
        let close = |s: f64, expected: f64| assert!((s - expected).abs() < 1e-12, "{s}");
        close(window_order_speedup(&ms(&[1; 8]), 4, 2), 2.0);
        close(window_order_speedup(&ms(&[1; 8]), 2, 2), 2.0);
        close(window_order_speedup(&ms(&[3; 9]), 4, 3), 3.0);
    }

    #[test]
    fn a_window_of_one_is_the_sequential_search() {
        assert_eq!(window_order_speedup(&ms(&[5, 1, 2, 9]), 1, 4), 1.0);
    }

    #[test]
    fn a_long_oldest_leaf_holds_back_the_window() {
        // Leaf 0 (10 ms) on one worker, leaves 1-3 (1 ms each) on the other by 3 ms;
        // leaf 4 waits for leaf 0's record at 10 ms and ends at 11 ms: 14 ms of work.
        let s = window_order_speedup(&ms(&[10, 1, 1, 1, 1]), 4, 2);
        assert!((s - 14.0 / 11.0).abs() < 1e-12, "{s}");
    }
}
