//! What one thread needs to evaluate tree nodes: an env, the actor, the episode buffer
//! and the safe-mutation buffers. The sequential search has one; parallel leaves have one
//! per thread of the run's pool.

use std::sync::Arc;
use std::time::{Duration, Instant};

use super::episode_store::StoredEpisode;
use super::route::Route;
use super::tree::TreeAction;
use crate::algos::RunError;
use crate::algos::safe_mutation::{
    ParentBatch, SafeMutationOutcome, SafeMutationWorkspace, safe_mutation_magnitude_alone,
};
use crate::envs::EnvConfig;
use crate::policy::{MlpActor, MlpShape, Mutation, PolicyError, apply_mutation, build_policy};
use crate::rollout::{Episode, EpisodeRunner};

/// Time spent in env steps + single-step forwards (counted rollouts, and uncharged reruns
/// of a parent whose stored episode was dropped) and in batched policy passes (safe
/// mutation's JVP and line search); the rest of a run is overhead.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct EvaluatorTimes {
    pub(crate) rollouts: Duration,
    pub(crate) reruns: Duration,
    pub(crate) safe_mutation: Duration,
}

impl std::ops::AddAssign for EvaluatorTimes {
    fn add_assign(&mut self, o: Self) {
        self.rollouts += o.rollouts;
        self.reruns += o.reruns;
        self.safe_mutation += o.safe_mutation;
    }
}

/// One counted rollout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RolloutCount {
    pub(crate) steps: u64,
    pub(crate) ret: f64,
    pub(crate) reached_goal: bool,
    pub(crate) cut: Option<crate::rollout::Cut>,
}

/// Safe-mutation statistics of one batch of candidates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CandidateStats {
    /// Safe mutations computed.
    pub mutations: u64,
    pub(crate) failures: u64,
    pub(crate) tries: u64,
}

impl std::ops::AddAssign for CandidateStats {
    fn add_assign(&mut self, o: Self) {
        self.mutations += o.mutations;
        self.failures += o.failures;
        self.tries += o.tries;
    }
}

/// Where a window leaf's parameters come from: what its worker computes before the
/// rollout. The coordinator has only taken the candidate's seed; the magnitude (the safe
/// mutation) and the fold step are the worker's. The buffers are the coordinator's, lent
/// for the task and sent back with its outcome, so memory is allocated and freed on one
/// thread (freeing another thread's blocks makes the allocator trim, and its TLB
/// shootdowns stall every core).
pub(crate) enum LeafStart {
    /// A child of the root: the initialisation `seed` (its magnitude is Dmax, unused).
    Initialisation { seed: u32, magnitude: f32 },
    /// Candidate `seed`, slot `slot` = (index, n_ca), of the node at the end of `parent`:
    /// its magnitude by safe mutation on the parent's stored `episode`, or on a rerun of
    /// the parent when there is none (a leaf resumed from a checkpoint).
    Mutation {
        seed: u32,
        slot: (usize, usize),
        dmax: f64,
        parent: Route,
        episode: Option<Arc<StoredEpisode>>,
    },
}

pub(crate) fn policy_err(e: PolicyError) -> RunError {
    RunError::Policy(e)
}

/// One worker's buffers for evaluating nodes: an episode runner, an actor, an episode and the safe-mutation workspace.
pub struct NodeWorker {
    shape: MlpShape,
    runner: EpisodeRunner,
    actor: MlpActor,
    episode: Episode,
    safe: SafeMutationWorkspace,
    pub(crate) times: EvaluatorTimes,
}

impl NodeWorker {
    /// A worker for the task `env` and policies of shape `shape`.
    pub fn new(env: &EnvConfig, shape: &MlpShape) -> Result<Self, RunError> {
        Ok(Self::from_runner(EpisodeRunner::new(env)?, shape))
    }

    pub(crate) fn from_runner(runner: EpisodeRunner, shape: &MlpShape) -> Self {
        NodeWorker {
            shape: shape.clone(),
            runner,
            actor: MlpActor::zeros(shape.clone()),
            episode: Episode::default(),
            safe: SafeMutationWorkspace::new(),
            times: EvaluatorTimes::default(),
        }
    }

    /// The last rollout's episode.
    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    /// One no-mutation rollout of `params`; the episode stays in the worker.
    pub(crate) fn rollout(&mut self, params: &[f32]) -> Result<RolloutCount, RunError> {
        let t0 = Instant::now();
        self.actor.set_params(params).map_err(policy_err)?;
        let steps = self.runner.run(&mut self.actor, &mut self.episode)?;
        self.times.rollouts += t0.elapsed();
        let ep = &self.episode;
        Ok(RolloutCount {
            steps: steps as u64,
            ret: ep.ret,
            reached_goal: ep.reached_goal,
            cut: ep.cut,
        })
    }

    /// Rolls `params` out again to reproduce an episode the store dropped: not counted
    /// (the run was charged for it once), the same steps as the first time.
    pub(crate) fn rerun(&mut self, params: &[f32]) -> Result<(), RunError> {
        let t0 = Instant::now();
        self.actor.set_params(params).map_err(policy_err)?;
        self.runner.run(&mut self.actor, &mut self.episode)?;
        self.times.reruns += t0.elapsed();
        Ok(())
    }

    /// The action of candidate `seed`, slot `index` of `count`, of the node whose
    /// parameters are `params` and whose episode is `batch` (a stored one): its magnitude
    /// by safe mutation at `params`, the floats of computing all `count` at once.
    pub(crate) fn candidate(
        &mut self,
        params: &[f32],
        batch: &ParentBatch,
        seed: u32,
        (index, count): (usize, usize),
        dmax: f64,
    ) -> Result<(TreeAction, CandidateStats), RunError> {
        let t0 = Instant::now();
        let o = safe_mutation_magnitude_alone(
            &self.shape,
            params,
            batch,
            seed,
            index,
            count,
            dmax,
            &mut self.safe,
        )
        .map_err(policy_err)?;
        self.times.safe_mutation += t0.elapsed();
        Ok(outcome_action(&o))
    }

    /// The parameters of a window leaf into `out` (its parent's into `parent_params` on
    /// the way), and its magnitude and safe-mutation count: the floats of the sequential
    /// search's rebuild, candidate and fold step.
    pub(crate) fn expand(
        &mut self,
        start: &LeafStart,
        parent_params: &mut Vec<f32>,
        out: &mut Vec<f32>,
    ) -> Result<(f32, CandidateStats), RunError> {
        out.clear();
        out.resize(self.shape.num_params(), 0.0);
        match *start {
            LeafStart::Initialisation { seed, magnitude } => {
                build_policy(&self.shape, &[Mutation::new(seed, magnitude)], out)
                    .map_err(policy_err)?;
                Ok((magnitude, CandidateStats::default()))
            }
            LeafStart::Mutation { seed, slot, dmax, ref parent, ref episode } => {
                parent_params.resize(self.shape.num_params(), 0.0);
                parent.walk(&self.shape, parent_params)?;
                let parent_params = &parent_params[..];
                let (action, stats) = match episode {
                    Some(ep) => self.candidate(parent_params, &ep.batch(), seed, slot, dmax)?,
                    None => {
                        self.rerun(parent_params)?;
                        self.candidate_on_last_episode(parent_params, seed, slot, dmax)?
                    }
                };
                out.copy_from_slice(parent_params);
                apply_mutation(&self.shape, out, Mutation::new(action.seed, action.magnitude))
                    .map_err(policy_err)?;
                Ok((action.magnitude, stats))
            }
        }
    }

    /// As [`NodeWorker::candidate`] on the worker's last episode (a rerun of the node).
    pub(crate) fn candidate_on_last_episode(
        &mut self,
        params: &[f32],
        seed: u32,
        (index, count): (usize, usize),
        dmax: f64,
    ) -> Result<(TreeAction, CandidateStats), RunError> {
        let t0 = Instant::now();
        let o = safe_mutation_magnitude_alone(
            &self.shape,
            params,
            &ParentBatch::from_episode(&self.episode),
            seed,
            index,
            count,
            dmax,
            &mut self.safe,
        )
        .map_err(policy_err)?;
        self.times.safe_mutation += t0.elapsed();
        Ok(outcome_action(&o))
    }
}

/// A safe-mutation outcome as the child's action, and its count.
fn outcome_action(o: &SafeMutationOutcome) -> (TreeAction, CandidateStats) {
    let stats =
        CandidateStats { mutations: 1, failures: u64::from(o.failed), tries: u64::from(o.tries) };
    (TreeAction { seed: o.seed, magnitude: o.magnitude }, stats)
}
