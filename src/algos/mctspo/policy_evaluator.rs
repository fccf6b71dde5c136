//! The real [`Evaluator`]: nodes are policies, evaluated by one no-mutation rollout on
//! the env, with candidate children by safe mutation on the node's own episode.
//!
//! An evaluation draws the node's `n_ca` candidate seeds and keeps its episode in the
//! [`EpisodeStore`]; a candidate's magnitude is computed only when widening first takes
//! it (`EvaluationState::candidate_action`). A candidate depends only on the parent's
//! parameters, its episode and the seed, so this gives the bits of computing all `n_ca`
//! at the evaluation, for the work of the ones that become children.
//!
//! Parameters are never stored per node. A node's parameters are rebuilt from its
//! deepest ancestor in the `ParamCache` by the policy fold, and each newly evaluated
//! node is cached (it is the next place widening is likely to happen). The parent a
//! candidate was computed at is rebuilt for it, and the new child is that parent plus
//! one fold step: the rebuild the child's evaluation would have made, split in two.
//!
//! [`EvaluationState`] is the sequential part every evaluation shares (the caches, the
//! candidate-seed stream, the recorder, the best node); [`NodeWorker`] the part that can
//! run on any thread. [`PolicyEvaluator`] is one of each: the paper's sequential search.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use std::collections::BTreeMap;
use std::sync::Arc;

use super::episode_store::{DEFAULT_EPISODE_BYTES, EpisodeStore, StoredEpisode};
use super::node_worker::{CandidateStats, LeafStart, NodeWorker, RolloutCount, policy_err};
use super::param_cache::{CacheOrder, ParamCache};
use super::route::{FoldStep, Route, walk};
use super::search::Evaluator;
use super::tree::{NodeId, Tree, TreeAction};
use crate::algos::RunError;
use crate::policy::{MlpShape, Mutation, apply_mutation, build_policy};
use crate::run::checkpoint_file::RngState;
use crate::run::recorder::Recorder;

/// 64 MiB of cached parameters: about 1,400 nodes of the paper's networks.
pub(crate) const DEFAULT_CACHE_BYTES: usize = 64 << 20;

/// What a checkpoint saves of an [`EvaluationState`] (the recorder is saved apart).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct EvaluationSnapshot {
    seeds: RngState,
    best_node: Option<NodeId>,
    candidate_stats: CandidateStats,
    rebuild_steps: u64,
    cache: CacheOrder,
    /// The gradient rollout's part (docs/algorithms.md §2.9); empty without it.
    rollout: RolloutSnapshot,
}

/// What a checkpoint saves of the gradient rollout: the parameters of every node whose
/// policy it replaced (`--rollout-keep policy`: no seed chain rebuilds them), the best
/// episode when it was not a node's own, and the counters.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(crate) struct RolloutSnapshot {
    pinned: Vec<(NodeId, Vec<f32>)>,
    best: Option<RolloutBest>,
    counts: RolloutCounts,
}

/// The best episode when a gradient rollout ran it rather than a node's own policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum RolloutBest {
    /// The noise-free episode of an improved mean (`--rollout-keep value`): the
    /// deterministic MLP's parameters.
    Improved(Vec<f32>),
    /// A sampled TRPO episode: the Gaussian MLP's parameters (mean network, log-std) and
    /// its action-noise key.
    Sampled {
        /// The Gaussian MLP's parameters.
        params: Vec<f32>,
        /// The TRPO iteration (noise key).
        iteration: u64,
        /// The episode in the iteration's batch (noise key).
        episode: u64,
    },
}

/// The gradient rollout's counters, in the record's `extra`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct RolloutCounts {
    /// Leaves whose TRPO iterations ran (at least one batch).
    pub(crate) leaves: u64,
    /// Episodes the iterations sampled.
    pub(crate) episodes: u64,
    /// What those episodes were charged.
    pub(crate) env_steps: u64,
    /// TRPO updates made, and of them those the line search rejected.
    pub(crate) updates: u64,
    pub(crate) rejected_updates: u64,
}

impl EvaluationSnapshot {
    /// Whether a snapshot read back from a checkpoint fits `tree`, policies of
    /// `num_params` and a cache of `cache_bytes`.
    pub(crate) fn check_restored(
        &self,
        tree: &Tree,
        num_params: usize,
        cache_bytes: usize,
    ) -> Result<(), String> {
        if let Some(b) = self.best_node
            && b.index() >= tree.len()
        {
            return Err(format!("best node {} of {}", b.index(), tree.len()));
        }
        if let Some((n, p)) =
            self.rollout.pinned.iter().find(|(n, p)| {
                n.index() >= tree.len() || *n == NodeId::ROOT || p.len() != num_params
            })
        {
            return Err(format!(
                "pinned node {} of {} with {} parameters",
                n.index(),
                tree.len(),
                p.len()
            ));
        }
        ParamCache::check_order(num_params, cache_bytes, &self.cache, tree.len())
    }
}

/// Rebuilds the parameters of `node` from the root, touching no cache or counter (a
/// resume rebuilding what the saved run held).
pub fn rebuild_from_root(
    shape: &MlpShape,
    tree: &Tree,
    node: NodeId,
    out: &mut [f32],
) -> Result<(), RunError> {
    rebuild_from_pinned(shape, tree, &BTreeMap::new(), node, out)
}

/// Rebuilds the parameters of `node` from its deepest ancestor in `pinned` (the nodes a
/// gradient rollout gave a policy of their own), or from the root.
fn rebuild_from_pinned(
    shape: &MlpShape,
    tree: &Tree,
    pinned: &BTreeMap<NodeId, Arc<Vec<f32>>>,
    node: NodeId,
    out: &mut [f32],
) -> Result<(), RunError> {
    let path = tree.path_actions(node);
    let mut cur = node;
    let mut first = 0;
    while cur != NodeId::ROOT {
        if let Some(p) = pinned.get(&cur) {
            out.copy_from_slice(p);
            first = tree.depth(cur);
            break;
        }
        cur = tree.parent(cur).expect("a non-root node has a parent");
    }
    if first == 0 {
        out.fill(0.0);
    }
    for (i, a) in path.iter().enumerate().skip(first) {
        let m = Mutation::new(a.seed, a.magnitude);
        if i == 0 {
            build_policy(shape, &[m], out).map_err(policy_err)?;
        } else {
            apply_mutation(shape, out, m).map_err(policy_err)?;
        }
    }
    Ok(())
}

/// What MCTSPO's evaluation keeps across nodes: the recorder, the parameter cache, the candidate-seed stream and the best node so far.
pub struct EvaluationState<'r, 'p> {
    shape: MlpShape,
    recorder: &'r mut Recorder<'p>,
    cache: ParamCache,
    chain: Vec<NodeId>,
    /// The fold steps of the last rebuild's route.
    steps: Vec<FoldStep>,
    /// Candidate seeds: a stream independent of everything that rebuilds parameters.
    seeds: ChaCha8Rng,
    seed_buf: Vec<u32>,
    dmax: f64,
    best_node: Option<NodeId>,
    /// Safe-mutation statistics of every candidate so far.
    pub candidate_stats: CandidateStats,
    /// Fold steps (initialisations and mutations) applied while rebuilding parameters.
    pub rebuild_steps: u64,
    /// Episodes of evaluated nodes with candidates left.
    pub episodes: EpisodeStore,
    /// The parameters of the node the last candidate was computed at, and that node:
    /// the next child's evaluation starts from them.
    parent_params: Vec<f32>,
    candidate_parent: Option<NodeId>,
    /// `--rollout-keep policy`: each improved node's own parameters, which the route to
    /// its descendants starts from like a cached ancestor (never evicted).
    pinned: BTreeMap<NodeId, Arc<Vec<f32>>>,
    /// The best episode when a gradient rollout ran it (None: `best_node`'s own policy).
    rollout_best: Option<RolloutBest>,
    /// The gradient rollout's counters.
    pub(crate) rollout_counts: RolloutCounts,
}

impl<'r, 'p> EvaluationState<'r, 'p> {
    /// The state at the start of a search.
    pub fn new(
        shape: MlpShape,
        recorder: &'r mut Recorder<'p>,
        seed: u32,
        dmax: f64,
        cache_bytes: usize,
    ) -> Self {
        let p = shape.num_params();
        EvaluationState {
            cache: ParamCache::new(p, cache_bytes),
            chain: Vec::new(),
            steps: Vec::new(),
            seeds: ChaCha8Rng::seed_from_u64(0x6d63_7473_706f_0000 ^ u64::from(seed)),
            seed_buf: Vec::new(),
            dmax,
            best_node: None,
            candidate_stats: CandidateStats::default(),
            rebuild_steps: 0,
            episodes: EpisodeStore::new(DEFAULT_EPISODE_BYTES),
            parent_params: vec![0.0; p],
            candidate_parent: None,
            pinned: BTreeMap::new(),
            rollout_best: None,
            rollout_counts: RolloutCounts::default(),
            shape,
            recorder,
        }
    }

    /// The state a checkpoint saves.
    pub(crate) fn snapshot(&self) -> EvaluationSnapshot {
        EvaluationSnapshot {
            seeds: RngState::of(&self.seeds),
            best_node: self.best_node,
            candidate_stats: self.candidate_stats,
            rebuild_steps: self.rebuild_steps,
            cache: self.cache.order(),
            rollout: RolloutSnapshot {
                pinned: self.pinned.iter().map(|(n, p)| (*n, p.to_vec())).collect(),
                best: self.rollout_best.clone(),
                counts: self.rollout_counts,
            },
        }
    }

    /// Goes on from `snap` (taken of a run of the same settings on `tree`): the seed
    /// stream, counters and best node as saved, the cache's parameters rebuilt.
    pub(crate) fn restore(
        &mut self,
        tree: &Tree,
        snap: &EvaluationSnapshot,
        cache_bytes: usize,
    ) -> Result<(), RunError> {
        let shape = self.shape.clone();
        self.pinned = snap.rollout.pinned.iter().map(|(n, p)| (*n, Arc::new(p.clone()))).collect();
        self.rollout_best = snap.rollout.best.clone();
        self.rollout_counts = snap.rollout.counts;
        let pinned = &self.pinned;
        self.cache =
            ParamCache::restore(shape.num_params(), cache_bytes, &snap.cache, |node, out| {
                rebuild_from_pinned(&shape, tree, pinned, node, out)
            })?;
        self.seeds = snap.seeds.restore();
        self.best_node = snap.best_node;
        self.candidate_stats = snap.candidate_stats;
        self.rebuild_steps = snap.rebuild_steps;
        // The saved run's stored episodes are rerun when a candidate needs one.
        self.episodes = EpisodeStore::new(DEFAULT_EPISODE_BYTES);
        self.candidate_parent = None;
        Ok(())
    }

    /// The policies' shape.
    pub fn shape(&self) -> &MlpShape {
        &self.shape
    }
    /// The run's recorder.
    pub fn recorder(&self) -> &Recorder<'p> {
        self.recorder
    }
    /// The node whose episode had the best return so far.
    pub fn best_node(&self) -> Option<NodeId> {
        self.best_node
    }
    /// The run's recorder, to count episodes that are not a node's own rollout.
    pub(crate) fn recorder_mut(&mut self) -> &mut Recorder<'p> {
        self.recorder
    }
    /// The best episode when a gradient rollout ran it (None: the best node's own).
    pub(crate) fn rollout_best(&self) -> Option<&RolloutBest> {
        self.rollout_best.as_ref()
    }

    /// Makes `params` the parameters of `node` for good (`--rollout-keep policy`).
    pub(crate) fn pin(&mut self, node: NodeId, params: &[f32]) {
        self.pinned.insert(node, Arc::new(params.to_vec()));
    }
    /// How many nodes have parameters of their own.
    pub(crate) fn pinned_nodes(&self) -> usize {
        self.pinned.len()
    }

    /// Records that a gradient rollout of `node` ran the best episode so far.
    pub(crate) fn note_rollout_best(&mut self, node: NodeId, best: RolloutBest) {
        self.best_node = Some(node);
        self.rollout_best = Some(best);
    }
    pub(crate) fn cache(&self) -> &ParamCache {
        &self.cache
    }
    pub(crate) fn dmax(&self) -> f64 {
        self.dmax
    }

    /// The route to `node`'s parameters: its deepest cached ancestor (marked used; none:
    /// the root's zero network) and, into `steps`, one fold step per edge below it (the
    /// depth-1 step an initialisation, deeper ones mutations). Counts the steps.
    fn route(
        &mut self,
        tree: &Tree,
        node: NodeId,
        steps: &mut Vec<FoldStep>,
    ) -> Option<Arc<Vec<f32>>> {
        self.chain.clear();
        let mut cur = node;
        let mut start: Option<NodeId> = None;
        while cur != NodeId::ROOT {
            if self.cache.contains(cur) || self.pinned.contains_key(&cur) {
                start = Some(cur);
                break;
            }
            self.chain.push(cur);
            cur = tree.parent(cur).expect("a non-root node has a parent");
        }
        let base = start.map(|c| match self.cache.get_shared(c) {
            Some(p) => Arc::clone(p),
            None => Arc::clone(&self.pinned[&c]),
        });
        self.rebuild_steps += self.chain.len() as u64;
        steps.clear();
        steps.extend(
            self.chain
                .iter()
                .rev()
                .map(|&n| FoldStep { action: tree.action(n), initialisation: tree.depth(n) == 1 }),
        );
        base
    }

    /// Rebuilds the parameters of `node` into `out`: from its deepest cached ancestor (or
    /// the root) down, one fold step per edge.
    pub(crate) fn rebuild(
        &mut self,
        tree: &Tree,
        node: NodeId,
        out: &mut [f32],
    ) -> Result<(), RunError> {
        let mut steps = std::mem::take(&mut self.steps);
        let base = self.route(tree, node, &mut steps);
        let walked = walk(&self.shape, base.as_deref().map(|b| &b[..]), &steps, out);
        self.steps = steps;
        walked
    }

    pub(crate) fn cache_insert(&mut self, node: NodeId, params: &[f32]) {
        self.cache.insert(node, params);
    }

    /// Caches `params` itself for `node`; gives back a buffer the cache let go of.
    pub(crate) fn cache_insert_owned(
        &mut self,
        node: NodeId,
        params: Vec<f32>,
    ) -> Option<Vec<f32>> {
        self.cache.insert_owned(node, params)
    }

    /// Counts one rollout of `node`; keeps `node` if it set a new best (and says so).
    pub(crate) fn count_rollout(&mut self, node: NodeId, r: RolloutCount) -> bool {
        if let Some(cut) = r.cut {
            self.recorder.note_cut(cut);
        }
        let best = self.recorder.episode(r.steps, r.ret, r.reached_goal);
        if best {
            self.best_node = Some(node);
            self.rollout_best = None;
        }
        best
    }

    /// Draws `out.len()` candidate seeds from the stream.
    pub(crate) fn draw_candidate_seeds(&mut self, out: &mut [u32]) {
        for s in out {
            *s = self.seeds.random::<u32>();
        }
    }

    /// The next `n` candidate seeds of the stream.
    pub(crate) fn draw_seeds(&mut self, n: usize) -> &[u32] {
        self.seed_buf.clear();
        for _ in 0..n {
            let s = self.seeds.random::<u32>();
            self.seed_buf.push(s);
        }
        &self.seed_buf
    }

    /// The action widening takes from the evaluated node `parent` with candidate `seed`
    /// (just popped from its buffer): at the root a fresh initialisation (magnitude Dmax,
    /// unused), elsewhere the safe-mutation magnitude at `parent` on its episode, from the
    /// store or rolled out again on `worker` if the store dropped it. The parent's
    /// parameters stay for the child's evaluation ([`EvaluationState::child_params`]);
    /// its episode goes once its last candidate is taken.
    pub(crate) fn candidate_action(
        &mut self,
        tree: &Tree,
        parent: NodeId,
        seed: u32,
        worker: &mut NodeWorker,
    ) -> Result<TreeAction, RunError> {
        self.candidate_parent = Some(parent);
        if parent == NodeId::ROOT {
            return Ok(TreeAction { seed, magnitude: self.dmax as f32 });
        }
        let mut params = std::mem::take(&mut self.parent_params);
        let rebuilt = self.rebuild(tree, parent, &mut params);
        let computed =
            rebuilt.and_then(|()| self.compute_candidate(tree, parent, seed, &params, worker));
        self.parent_params = params;
        let (action, stats) = computed?;
        self.candidate_stats += stats;
        Ok(action)
    }

    /// The window search's side of taking candidate `seed` (just popped from `parent`'s
    /// buffer): the child's action with its magnitude still to come (NaN; a child of the
    /// root has Dmax), and what a worker needs to compute it, in [`LeafStart`]. The
    /// parent's rebuild, the episode store's bookkeeping and the counters are those of
    /// [`EvaluationState::candidate_action`] and [`EvaluationState::child_params`], in the
    /// same order, so caches and counts match the sequential route; only the safe
    /// mutation and the fold step move to the worker. A parent whose stored episode was
    /// dropped is rerun here, on the coordinator's `own` worker (rare: the store holds
    /// 512 MiB); otherwise the worker walks the parent's route itself.
    pub(crate) fn take_for_worker(
        &mut self,
        tree: &Tree,
        parent: NodeId,
        seed: u32,
        own: &mut NodeWorker,
    ) -> Result<(TreeAction, LeafStart), RunError> {
        // The child's own fold step, which `child_params` counts.
        self.rebuild_steps += 1;
        if parent == NodeId::ROOT {
            let magnitude = self.dmax as f32;
            return Ok((
                TreeAction { seed, magnitude },
                LeafStart::Initialisation { seed, magnitude },
            ));
        }
        let mut steps = Vec::new();
        let base = self.route(tree, parent, &mut steps);
        let mut route = Route { base, steps };
        let index = tree.candidates_left(parent);
        let used_up = index == 0;
        let episode = match self.episodes.get_shared(parent) {
            Some(ep) => {
                let ep = Arc::clone(ep);
                self.episodes.stats.hits += 1;
                ep
            }
            None => {
                let mut params = vec![0.0; self.shape.num_params()];
                route.walk(&self.shape, &mut params)?;
                own.rerun(&params)?;
                route = Route::at(params);
                self.episodes.stats.reruns += 1;
                let ep = Arc::new(StoredEpisode::of(own.episode()));
                if !used_up {
                    self.episodes.insert_copy(parent, own.episode());
                }
                ep
            }
        };
        if used_up {
            self.episodes.remove(parent);
        }
        let start = LeafStart::Mutation {
            seed,
            slot: (index, tree.n_ca()),
            dmax: self.dmax,
            parent: route,
            episode: Some(episode),
        };
        Ok((TreeAction { seed, magnitude: f32::NAN }, start))
    }

    /// Adds a window leaf's safe-mutation count, when the leaf is recorded.
    pub(crate) fn add_candidate_stats(&mut self, stats: CandidateStats) {
        self.candidate_stats += stats;
    }

    fn compute_candidate(
        &mut self,
        tree: &Tree,
        parent: NodeId,
        seed: u32,
        params: &[f32],
        worker: &mut NodeWorker,
    ) -> Result<(TreeAction, CandidateStats), RunError> {
        // The slot just popped: its seed was drawn `index`-th of the node's `n_ca`.
        let index = tree.candidates_left(parent);
        let slot = (index, tree.n_ca());
        let used_up = index == 0;
        let computed = if let Some(ep) = self.episodes.get(parent) {
            let c = worker.candidate(params, &ep.batch(), seed, slot, self.dmax)?;
            self.episodes.stats.hits += 1;
            c
        } else {
            worker.rerun(params)?;
            self.episodes.stats.reruns += 1;
            if !used_up {
                self.episodes.insert_copy(parent, worker.episode());
            }
            worker.candidate_on_last_episode(params, seed, slot, self.dmax)?
        };
        if used_up {
            // A refill rolls the node out again before its next candidate.
            self.episodes.remove(parent);
        }
        Ok(computed)
    }

    /// The parameters of `node` into `out`: the parent its candidate was just computed at
    /// plus one fold step, or (a node whose candidate was not the last computed: the
    /// root, a resumed leaf) a rebuild.
    pub(crate) fn child_params(
        &mut self,
        tree: &Tree,
        node: NodeId,
        out: &mut [f32],
    ) -> Result<(), RunError> {
        let parent = tree.parent(node);
        if parent.is_none() || self.candidate_parent != parent {
            return self.rebuild(tree, node, out);
        }
        self.candidate_parent = None;
        let a = tree.action(node);
        let m = Mutation::new(a.seed, a.magnitude);
        self.rebuild_steps += 1;
        if tree.depth(node) == 1 {
            out.fill(0.0);
            build_policy(&self.shape, &[m], out).map_err(policy_err)
        } else {
            out.copy_from_slice(&self.parent_params);
            apply_mutation(&self.shape, out, m).map_err(policy_err)
        }
    }
}

/// MCTSPO's evaluator on one thread: the evaluation state and one node worker.
pub struct PolicyEvaluator<'r, 'p> {
    /// The state shared across nodes.
    pub state: EvaluationState<'r, 'p>,
    /// The buffers the evaluations run in.
    pub worker: NodeWorker,
    pub(crate) node_params: Vec<f32>,
}

impl<'r, 'p> PolicyEvaluator<'r, 'p> {
    /// The evaluator of `state` on `worker`.
    pub fn new(state: EvaluationState<'r, 'p>, worker: NodeWorker) -> Self {
        let p = state.shape().num_params();
        PolicyEvaluator { state, worker, node_params: vec![0.0; p] }
    }
}

/// One counted rollout of `node` at `params` on `worker`, and its `seeds.len()` candidate
/// seeds; a non-root node's episode is stored for its candidates. Both searches evaluate
/// and refill through it. Returns the rollout's return.
pub(crate) fn evaluate_node(
    state: &mut EvaluationState<'_, '_>,
    worker: &mut NodeWorker,
    node: NodeId,
    params: &[f32],
    seeds: &mut [u32],
) -> Result<f64, RunError> {
    let r = worker.rollout(params)?;
    state.count_rollout(node, r);
    state.draw_candidate_seeds(seeds);
    if node != NodeId::ROOT {
        // The root's candidates are initialisations: nothing reads its episode.
        state.episodes.insert_copy(node, worker.episode());
    }
    Ok(r.ret)
}

impl Evaluator for PolicyEvaluator<'_, '_> {
    fn has_budget(&self) -> bool {
        !self.state.recorder().exhausted()
    }

    fn evaluate(
        &mut self,
        tree: &Tree,
        node: NodeId,
        seeds: &mut [u32],
    ) -> Result<Option<f64>, RunError> {
        if self.state.recorder().exhausted() {
            return Ok(None);
        }
        self.state.child_params(tree, node, &mut self.node_params)?;
        let ret = evaluate_node(&mut self.state, &mut self.worker, node, &self.node_params, seeds)?;
        if node != NodeId::ROOT {
            self.state.cache_insert(node, &self.node_params);
        }
        Ok(Some(ret))
    }

    fn refill(&mut self, tree: &Tree, node: NodeId, seeds: &mut [u32]) -> Result<bool, RunError> {
        if node == NodeId::ROOT {
            self.state.draw_candidate_seeds(seeds);
            return Ok(true);
        }
        if self.state.recorder().exhausted() {
            return Ok(false);
        }
        self.state.rebuild(tree, node, &mut self.node_params)?;
        evaluate_node(&mut self.state, &mut self.worker, node, &self.node_params, seeds)?;
        Ok(true)
    }

    fn candidate(
        &mut self,
        tree: &Tree,
        parent: NodeId,
        seed: u32,
    ) -> Result<TreeAction, RunError> {
        self.state.candidate_action(tree, parent, seed, &mut self.worker)
    }
}
