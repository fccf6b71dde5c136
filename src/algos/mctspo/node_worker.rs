//! What one thread needs to evaluate tree nodes: an env, the actor, the episode buffer
//! and the safe-mutation buffers. The sequential search has one; parallel leaves have one
//! per thread of the run's pool.

use std::time::{Duration, Instant};

use super::tree::TreeAction;
use crate::algos::RunError;
use crate::algos::safe_mutation::{
    ParentBatch, SafeMutationOutcome, SafeMutationWorkspace, safe_mutation_magnitudes_into,
};
use crate::envs::EnvConfig;
use crate::policy::{MlpActor, MlpShape, PolicyError};
use crate::rollout::{Episode, EpisodeRunner};

/// Time spent in env steps + single-step forwards (rollouts) and in batched policy passes
/// (safe mutation's JVP and line search); the rest of a run is overhead.
#[derive(Clone, Copy, Debug, Default)]
pub struct EvaluatorTimes {
    pub rollouts: Duration,
    pub safe_mutation: Duration,
}

impl std::ops::AddAssign for EvaluatorTimes {
    fn add_assign(&mut self, o: Self) {
        self.rollouts += o.rollouts;
        self.safe_mutation += o.safe_mutation;
    }
}

/// One counted rollout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RolloutCount {
    pub steps: u64,
    pub ret: f64,
    pub reached_goal: bool,
    pub cut: Option<crate::rollout::Cut>,
}

/// Safe-mutation statistics of one batch of candidates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CandidateStats {
    pub mutations: u64,
    pub failures: u64,
    pub tries: u64,
}

impl std::ops::AddAssign for CandidateStats {
    fn add_assign(&mut self, o: Self) {
        self.mutations += o.mutations;
        self.failures += o.failures;
        self.tries += o.tries;
    }
}

pub(crate) fn policy_err(e: PolicyError) -> RunError {
    RunError::Policy(e)
}

pub struct NodeWorker {
    shape: MlpShape,
    runner: EpisodeRunner,
    actor: MlpActor,
    episode: Episode,
    safe: SafeMutationWorkspace,
    outcomes: Vec<SafeMutationOutcome>,
    pub times: EvaluatorTimes,
}

impl NodeWorker {
    pub fn new(env: &EnvConfig, shape: &MlpShape) -> Result<Self, RunError> {
        Ok(Self::from_runner(EpisodeRunner::new(env)?, shape))
    }

    pub fn from_runner(runner: EpisodeRunner, shape: &MlpShape) -> Self {
        NodeWorker {
            shape: shape.clone(),
            runner,
            actor: MlpActor::zeros(shape.clone()),
            episode: Episode::default(),
            safe: SafeMutationWorkspace::new(),
            outcomes: Vec::new(),
            times: EvaluatorTimes::default(),
        }
    }

    /// One no-mutation rollout of `params`; the episode stays as the candidates' data.
    pub fn rollout(&mut self, params: &[f32]) -> Result<RolloutCount, RunError> {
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

    /// Candidate children of the node whose parameters are `params` and whose episode is
    /// the last rollout: the given seeds, magnitudes by safe mutation, all at `params`.
    pub fn candidates(
        &mut self,
        params: &[f32],
        seeds: &[u32],
        dmax: f64,
        out: &mut [TreeAction],
    ) -> Result<CandidateStats, RunError> {
        let t0 = Instant::now();
        self.outcomes.clear();
        safe_mutation_magnitudes_into(
            &self.shape,
            params,
            &ParentBatch::from_episode(&self.episode),
            seeds,
            dmax,
            &mut self.safe,
            &mut self.outcomes,
        )
        .map_err(policy_err)?;
        self.times.safe_mutation += t0.elapsed();
        Ok(self.outcome_actions(out))
    }

    /// Copies the last outcomes into `out` and counts them.
    fn outcome_actions(&self, out: &mut [TreeAction]) -> CandidateStats {
        let mut stats = CandidateStats::default();
        for (c, o) in out.iter_mut().zip(&self.outcomes) {
            stats.mutations += 1;
            stats.failures += u64::from(o.failed);
            stats.tries += u64::from(o.tries);
            *c = TreeAction { seed: o.seed, magnitude: o.magnitude };
        }
        stats
    }
}
