//! The real [`Evaluator`]: nodes are policies, evaluated by one no-mutation rollout on
//! the env, with candidate children computed by safe mutation on the node's own episode.
//!
//! Parameters are never stored per node. A node's parameters are rebuilt from its
//! deepest ancestor in the [`ParamCache`] by the policy fold, and each newly evaluated
//! node is cached (it is the next place widening is likely to happen).
//!
//! [`EvaluationState`] is the sequential part every evaluation shares (the cache, the
//! candidate-seed stream, the recorder, the best node); [`NodeWorker`] the part that can
//! run on any thread. [`PolicyEvaluator`] is one of each: the paper's sequential search.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::node_worker::{CandidateStats, NodeWorker, RolloutCount, policy_err};
use super::param_cache::{CacheOrder, ParamCache};
use super::search::Evaluator;
use super::tree::{NodeId, Tree, TreeAction};
use crate::algos::RunError;
use crate::policy::{MlpShape, Mutation, apply_mutation, build_policy};
use crate::run::checkpoint_file::RngState;
use crate::run::recorder::Recorder;

/// 64 MiB of cached parameters: about 1,400 nodes of the paper's networks.
pub const DEFAULT_CACHE_BYTES: usize = 64 << 20;

/// What a checkpoint saves of an [`EvaluationState`] (the recorder is saved apart).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvaluationSnapshot {
    seeds: RngState,
    best_node: Option<NodeId>,
    candidate_stats: CandidateStats,
    rebuild_steps: u64,
    cache: CacheOrder,
}

impl EvaluationSnapshot {
    /// Whether a snapshot read back from a checkpoint fits `tree`, policies of
    /// `num_params` and a cache of `cache_bytes`.
    pub fn check_restored(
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
    out.fill(0.0);
    for (i, a) in tree.path_actions(node).iter().enumerate() {
        let m = Mutation::new(a.seed, a.magnitude);
        if i == 0 {
            build_policy(shape, &[m], out).map_err(policy_err)?;
        } else {
            apply_mutation(shape, out, m).map_err(policy_err)?;
        }
    }
    Ok(())
}

pub struct EvaluationState<'r, 'p> {
    shape: MlpShape,
    recorder: &'r mut Recorder<'p>,
    cache: ParamCache,
    chain: Vec<NodeId>,
    /// Candidate seeds: a stream independent of everything that rebuilds parameters.
    seeds: ChaCha8Rng,
    seed_buf: Vec<u32>,
    dmax: f64,
    best_node: Option<NodeId>,
    pub candidate_stats: CandidateStats,
    /// Fold steps (initialisations and mutations) applied while rebuilding parameters.
    pub rebuild_steps: u64,
}

impl<'r, 'p> EvaluationState<'r, 'p> {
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
            seeds: ChaCha8Rng::seed_from_u64(0x6d63_7473_706f_0000 ^ u64::from(seed)),
            seed_buf: Vec::new(),
            dmax,
            best_node: None,
            candidate_stats: CandidateStats::default(),
            rebuild_steps: 0,
            shape,
            recorder,
        }
    }

    /// The state a checkpoint saves.
    pub fn snapshot(&self) -> EvaluationSnapshot {
        EvaluationSnapshot {
            seeds: RngState::of(&self.seeds),
            best_node: self.best_node,
            candidate_stats: self.candidate_stats,
            rebuild_steps: self.rebuild_steps,
            cache: self.cache.order(),
        }
    }

    /// Goes on from `snap` (taken of a run of the same settings on `tree`): the seed
    /// stream, counters and best node as saved, the cache's parameters rebuilt.
    pub fn restore(
        &mut self,
        tree: &Tree,
        snap: &EvaluationSnapshot,
        cache_bytes: usize,
    ) -> Result<(), RunError> {
        let shape = self.shape.clone();
        self.cache =
            ParamCache::restore(shape.num_params(), cache_bytes, &snap.cache, |node, out| {
                rebuild_from_root(&shape, tree, node, out)
            })?;
        self.seeds = snap.seeds.restore();
        self.best_node = snap.best_node;
        self.candidate_stats = snap.candidate_stats;
        self.rebuild_steps = snap.rebuild_steps;
        Ok(())
    }

    pub fn shape(&self) -> &MlpShape {
        &self.shape
    }
    pub fn recorder(&self) -> &Recorder<'p> {
        self.recorder
    }
    pub fn best_node(&self) -> Option<NodeId> {
        self.best_node
    }
    pub fn cache(&self) -> &ParamCache {
        &self.cache
    }
    pub fn dmax(&self) -> f64 {
        self.dmax
    }

    /// Rebuilds the parameters of `node` into `out`: from its deepest cached ancestor (or
    /// the root) down, one fold step per edge.
    pub fn rebuild(&mut self, tree: &Tree, node: NodeId, out: &mut [f32]) -> Result<(), RunError> {
        self.chain.clear();
        let mut cur = node;
        let mut start: Option<NodeId> = None;
        while cur != NodeId::ROOT {
            if self.cache.contains(cur) {
                start = Some(cur);
                break;
            }
            self.chain.push(cur);
            cur = tree.parent(cur).expect("a non-root node has a parent");
        }
        match start {
            Some(c) => out.copy_from_slice(self.cache.get(c).expect("present")),
            None => out.fill(0.0),
        }
        // Walk back down: the depth-1 step is an initialisation, deeper ones mutations.
        self.rebuild_steps += self.chain.len() as u64;
        for &n in self.chain.iter().rev() {
            let a = tree.action(n);
            let m = Mutation::new(a.seed, a.magnitude);
            if tree.depth(n) == 1 {
                build_policy(&self.shape, &[m], out).map_err(policy_err)?;
            } else {
                // In place: the fold's own step, so the bytes equal any other route's.
                apply_mutation(&self.shape, out, m).map_err(policy_err)?;
            }
        }
        Ok(())
    }

    pub fn cache_insert(&mut self, node: NodeId, params: &[f32]) {
        self.cache.insert(node, params);
    }

    /// Counts one rollout of `node`; keeps `node` if it set a new best.
    pub fn count_rollout(&mut self, node: NodeId, r: RolloutCount) {
        if let Some(cut) = r.cut {
            self.recorder.note_cut(cut);
        }
        if self.recorder.episode(r.steps, r.ret, r.reached_goal) {
            self.best_node = Some(node);
        }
    }

    /// The root's candidates: fresh seeds with magnitude Dmax; nothing is sampled.
    pub fn root_candidates(&mut self, out: &mut [TreeAction]) {
        for c in out {
            *c = TreeAction { seed: self.seeds.random::<u32>(), magnitude: self.dmax as f32 };
        }
    }

    /// The next `n` candidate seeds of the stream.
    pub fn draw_seeds(&mut self, n: usize) -> &[u32] {
        self.seed_buf.clear();
        for _ in 0..n {
            let s = self.seeds.random::<u32>();
            self.seed_buf.push(s);
        }
        &self.seed_buf
    }
}

pub struct PolicyEvaluator<'r, 'p> {
    pub state: EvaluationState<'r, 'p>,
    pub worker: NodeWorker,
    node_params: Vec<f32>,
    seeds: Vec<u32>,
}

impl<'r, 'p> PolicyEvaluator<'r, 'p> {
    pub fn new(state: EvaluationState<'r, 'p>, worker: NodeWorker) -> Self {
        let p = state.shape().num_params();
        PolicyEvaluator { state, worker, node_params: vec![0.0; p], seeds: Vec::new() }
    }

    /// Rollout and candidates of the node whose parameters are in `node_params`.
    fn evaluate_current(&mut self, node: NodeId, out: &mut [TreeAction]) -> Result<f64, RunError> {
        evaluate_node(
            &mut self.state,
            &mut self.worker,
            node,
            &self.node_params,
            &mut self.seeds,
            out,
        )
    }
}

/// One counted rollout of `node` at `params` on `worker`, and its `out.len()` candidate
/// actions: fresh seeds at Dmax for the root, safe mutations at `params` for any other
/// node. Both searches evaluate and refill through it. Returns the rollout's return.
pub fn evaluate_node(
    state: &mut EvaluationState<'_, '_>,
    worker: &mut NodeWorker,
    node: NodeId,
    params: &[f32],
    seeds: &mut Vec<u32>,
    out: &mut [TreeAction],
) -> Result<f64, RunError> {
    let r = worker.rollout(params)?;
    state.count_rollout(node, r);
    if node == NodeId::ROOT {
        state.root_candidates(out);
    } else {
        seeds.clear();
        seeds.extend_from_slice(state.draw_seeds(out.len()));
        let st = worker.candidates(params, seeds, state.dmax(), out)?;
        state.candidate_stats += st;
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
        candidates: &mut [TreeAction],
    ) -> Result<Option<f64>, RunError> {
        if self.state.recorder().exhausted() {
            return Ok(None);
        }
        self.state.rebuild(tree, node, &mut self.node_params)?;
        let ret = self.evaluate_current(node, candidates)?;
        if node != NodeId::ROOT {
            self.state.cache_insert(node, &self.node_params);
        }
        Ok(Some(ret))
    }

    fn refill(
        &mut self,
        tree: &Tree,
        node: NodeId,
        candidates: &mut [TreeAction],
    ) -> Result<bool, RunError> {
        if node == NodeId::ROOT {
            self.state.root_candidates(candidates);
            return Ok(true);
        }
        if self.state.recorder().exhausted() {
            return Ok(false);
        }
        self.state.rebuild(tree, node, &mut self.node_params)?;
        self.evaluate_current(node, candidates)?;
        Ok(true)
    }
}
