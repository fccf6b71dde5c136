//! The real [`Evaluator`]: nodes are policies, evaluated by one no-mutation rollout on
//! the env, with candidate children computed by safe mutation on the node's own episode.
//!
//! Parameters are never stored per node. A node's parameters are rebuilt from its
//! deepest ancestor in the [`ParamCache`] by the policy fold, and each newly evaluated
//! node is cached (it is the next place widening is likely to happen).

use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::param_cache::ParamCache;
use super::search::Evaluator;
use super::tree::{NodeId, Tree, TreeAction};
use crate::algos::RunError;
use crate::algos::safe_mutation::{
    ParentBatch, SafeMutationOutcome, SafeMutationWorkspace, safe_mutation_magnitudes_into,
};
use crate::policy::{MlpActor, MlpShape, Mutation, build_policy, mutate_into};
use crate::record::Recorder;
use crate::rollout::{Episode, EpisodeRunner};

/// Time spent in env steps + single-step forwards (rollouts) and in batched policy passes
/// (safe mutation's JVP and line search); the rest of a run is overhead.
#[derive(Clone, Copy, Debug, Default)]
pub struct EvaluatorTimes {
    pub rollouts: Duration,
    pub safe_mutation: Duration,
}

pub struct PolicyEvaluator<'r, 'p> {
    shape: MlpShape,
    runner: EpisodeRunner,
    actor: MlpActor,
    recorder: &'r mut Recorder<'p>,
    cache: ParamCache,
    /// Scratch: the parameters of the node being rebuilt, and of its parent.
    node_params: Vec<f32>,
    parent_params: Vec<f32>,
    chain: Vec<NodeId>,
    episode: Episode,
    /// Candidate seeds: a stream independent of everything that rebuilds parameters.
    seeds: ChaCha8Rng,
    seed_buf: Vec<u32>,
    dmax: f64,
    safe: SafeMutationWorkspace,
    outcomes: Vec<SafeMutationOutcome>,
    best_node: Option<NodeId>,
    pub times: EvaluatorTimes,
    pub safe_mutation_failures: u64,
    pub safe_mutations: u64,
    /// Divergence evaluations made by the line searches.
    pub safe_mutation_tries: u64,
}

/// 64 MiB of cached parameters: about 1,400 nodes of the paper's networks.
pub const DEFAULT_CACHE_BYTES: usize = 64 << 20;

impl<'r, 'p> PolicyEvaluator<'r, 'p> {
    pub fn new(
        shape: MlpShape,
        runner: EpisodeRunner,
        recorder: &'r mut Recorder<'p>,
        seed: u32,
        dmax: f64,
        cache_bytes: usize,
    ) -> Self {
        let p = shape.num_params();
        PolicyEvaluator {
            actor: MlpActor::zeros(shape.clone()),
            cache: ParamCache::new(p, cache_bytes),
            node_params: vec![0.0; p],
            parent_params: vec![0.0; p],
            chain: Vec::new(),
            episode: Episode::default(),
            // Distinct from the parameter generators (which are seeded by node seeds).
            seeds: ChaCha8Rng::seed_from_u64(0x6d63_7473_706f_0000 ^ u64::from(seed)),
            seed_buf: Vec::new(),
            dmax,
            safe: SafeMutationWorkspace::new(),
            outcomes: Vec::new(),
            best_node: None,
            times: EvaluatorTimes::default(),
            safe_mutation_failures: 0,
            safe_mutations: 0,
            safe_mutation_tries: 0,
            shape,
            runner,
            recorder,
        }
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

    /// Rebuilds the parameters of `node` into `self.node_params`: from its deepest cached
    /// ancestor (or the root) down, one fold step per edge.
    fn rebuild(&mut self, tree: &Tree, node: NodeId) -> Result<(), RunError> {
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
            Some(c) => self.node_params.copy_from_slice(self.cache.get(c).expect("present")),
            None => self.node_params.fill(0.0),
        }
        // Walk back down: the depth-1 step is an initialisation, deeper ones mutations.
        for &n in self.chain.iter().rev() {
            let a = tree.action(n);
            let m = Mutation::new(a.seed, a.magnitude);
            if tree.depth(n) == 1 {
                build_policy(&self.shape, &[m], &mut self.node_params).map_err(policy_err)?;
            } else {
                self.parent_params.copy_from_slice(&self.node_params);
                mutate_into(&self.shape, &self.parent_params, m, &mut self.node_params)
                    .map_err(policy_err)?;
            }
        }
        Ok(())
    }

    /// One counted rollout of `self.node_params` into `self.episode`; returns its return.
    fn rollout(&mut self, tree: &Tree, node: NodeId) -> Result<f64, RunError> {
        let t0 = Instant::now();
        self.actor.set_params(&self.node_params).map_err(policy_err)?;
        let steps = self.runner.run(&mut self.actor, &mut self.episode)?;
        self.times.rollouts += t0.elapsed();
        if self.episode.diverged {
            self.recorder.note_divergence();
        }
        let ret = self.episode.ret;
        if self.recorder.episode(steps as u64, ret) {
            self.best_node = Some(node);
        }
        let _ = tree;
        Ok(ret)
    }

    fn root_candidates(&mut self, out: &mut [TreeAction]) {
        for c in out {
            *c = TreeAction { seed: self.seeds.random::<u32>(), magnitude: self.dmax as f32 };
        }
    }

    /// Candidates of the node whose parameters and episode are current: fresh seeds, and
    /// magnitudes by safe mutation on the episode (all at the node's own parameters).
    fn mutation_candidates(&mut self, out: &mut [TreeAction]) -> Result<(), RunError> {
        self.seed_buf.clear();
        for _ in 0..out.len() {
            let s = self.seeds.random::<u32>();
            self.seed_buf.push(s);
        }
        let t0 = Instant::now();
        self.outcomes.clear();
        safe_mutation_magnitudes_into(
            &self.shape,
            &self.node_params,
            &ParentBatch::from_episode(&self.episode),
            &self.seed_buf,
            self.dmax,
            &mut self.safe,
            &mut self.outcomes,
        )
        .map_err(policy_err)?;
        self.times.safe_mutation += t0.elapsed();
        for ((c, &seed), o) in out.iter_mut().zip(&self.seed_buf).zip(&self.outcomes) {
            self.safe_mutations += 1;
            self.safe_mutation_tries += u64::from(o.tries);
            if o.failed {
                self.safe_mutation_failures += 1;
            }
            *c = TreeAction { seed, magnitude: o.magnitude };
        }
        Ok(())
    }
}

fn policy_err(e: crate::policy::PolicyError) -> RunError {
    RunError::Other(e.to_string())
}

impl Evaluator for PolicyEvaluator<'_, '_> {
    fn evaluate(
        &mut self,
        tree: &Tree,
        node: NodeId,
        candidates: &mut [TreeAction],
    ) -> Result<Option<f64>, RunError> {
        if self.recorder.exhausted() {
            return Ok(None);
        }
        self.rebuild(tree, node)?;
        let ret = self.rollout(tree, node)?;
        if node == NodeId::ROOT {
            self.root_candidates(candidates);
        } else {
            self.mutation_candidates(candidates)?;
            self.cache.insert(node, &self.node_params);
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
            self.root_candidates(candidates);
            return Ok(true);
        }
        if self.recorder.exhausted() {
            return Ok(false);
        }
        self.rebuild(tree, node)?;
        self.rollout(tree, node)?;
        self.mutation_candidates(candidates)?;
        Ok(true)
    }
}
