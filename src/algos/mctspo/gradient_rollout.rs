//! MCTSPO's gradient rollout (`--rollout gradient`, docs/algorithms.md §2.9): the
//! paper's closing suggestion, "in the rollout, instead of no mutation, we could run
//! several iterations of gradient-based optimization to increase the accuracy of the value
//! estimates".
//!
//! A new non-root leaf starts `--rollout-iterations` K TRPO iterations (TRPO's own
//! sampler, GAE, linear baseline, conjugate gradient and line search, `algos/trpo/`) from
//! its parameters as the mean of a Gaussian MLP with log-std 0; each iteration samples
//! `--rollout-episodes` episodes, each counted and charged by the recorder like every
//! MCTSPO episode. The leaf's value is the return of one noise-free episode of the improved
//! mean. `--rollout-keep value`: the leaf keeps its own policy (its own episode, run first,
//! feeds its candidates); `policy`: the improved mean becomes the leaf's policy, pinned in
//! the evaluation state, and that noise-free episode is the node's own.
//!
//! Episode j of iteration k of node n draws TRPO's action noise keyed by (run seed,
//! n x 1024 + k, j), so the best episode, sampled or not, can be rerun from the side file
//! and the record alone ([`replay`], [`best_actor`]).

use std::path::Path;

use rand_chacha::ChaCha8Rng;

use super::config::{MctspoConfig, RolloutKeep};
use super::policy_evaluator::{PolicyEvaluator, RolloutBest, evaluate_node};
use super::search::Evaluator;
use super::tree::{NodeId, Tree, TreeAction};
use crate::algos::params_file::{params_from_bytes, write_params_side_file};
use crate::algos::replay::{bad, params_file_mlp, replay_first_episode, side_file};
use crate::algos::trpo::{EnvFactory, Trpo, TrpoConfig, action_noise};
use crate::algos::{ReplayOutcome, RunError};
use crate::envs::{EnvConfig, Family};
use crate::policy::Activation;
use crate::policy::gaussian_mlp::{GaussianMlp, MeanRows, sample_action, sampling_std};
use crate::rollout::Actor;
use crate::run::record::{BestPolicy, RolloutPolicy, RunRecord};

/// Noise-key iterations set aside per node: more than `--rollout-iterations` allows.
const NOISE_ITERATIONS_PER_NODE: u64 = 1024;

/// The TRPO settings of a rollout: MCTSPO's `--rollout-max-kl`, TRPO's defaults for the
/// rest (10 CG iterations, discount 0.99, GAE lambda 1).
fn trpo_settings(cfg: &MctspoConfig) -> TrpoConfig {
    let mut t = TrpoConfig::defaults(Family::Classic);
    t.max_kl = cfg.rollout_max_kl;
    t
}

/// The Gaussian MLP whose mean network is MCTSPO's deterministic MLP of `hidden`.
fn rollout_net(obs_dim: usize, act_dim: usize, hidden: Activation) -> GaussianMlp {
    GaussianMlp::trpo(obs_dim, act_dim).with_hidden_activation(hidden)
}

/// The sequential evaluator with gradient rollouts: [`PolicyEvaluator`]'s refills and
/// candidates, and a TRPO learner for the leaves.
pub(crate) struct GradientEvaluator<'f, 'r, 'p> {
    /// The evaluator whose state, worker and buffers the rollouts use.
    pub(crate) inner: PolicyEvaluator<'r, 'p>,
    trpo: Trpo<'f>,
    iterations: usize,
    keep: RolloutKeep,
    improved: Vec<f32>,
}

impl<'f, 'r, 'p> GradientEvaluator<'f, 'r, 'p> {
    /// `inner` with rollouts of `cfg` on the envs `make_env` builds.
    pub(crate) fn new(
        inner: PolicyEvaluator<'r, 'p>,
        make_env: EnvFactory<'f>,
        horizon: usize,
        cfg: &MctspoConfig,
        seed: u32,
    ) -> Result<Self, RunError> {
        let shape = inner.state.shape();
        let net = rollout_net(shape.obs_dim(), shape.act_dim(), cfg.hidden_activation);
        let improved = vec![0.0; shape.num_params()];
        let trpo = Trpo::for_rollouts(
            make_env,
            horizon,
            &trpo_settings(cfg),
            seed,
            net,
            cfg.rollout_episodes,
        )?;
        Ok(GradientEvaluator {
            inner,
            trpo,
            iterations: cfg.rollout_iterations,
            keep: cfg.rollout_keep,
            improved,
        })
    }

    /// Runs the K TRPO iterations from `start` for `node` (fewer if the budget runs out);
    /// the improved mean goes to `self.improved`.
    fn improve(&mut self, node: NodeId, start: &[f32]) -> Result<(), RunError> {
        let state = &mut self.inner.state;
        let before = (state.recorder().env_steps(), state.recorder().episodes());
        self.trpo.start_from(start, node.index() as u64 * NOISE_ITERATIONS_PER_NODE);
        for _ in 0..self.iterations {
            if state.recorder().exhausted() {
                break;
            }
            let stats = self.trpo.iterate(state.recorder_mut())?;
            if let Some(step) = stats.step {
                state.rollout_counts.updates += 1;
                state.rollout_counts.rejected_updates += u64::from(!step.accepted);
            }
        }
        if let Some(b) = self.trpo.take_best() {
            let best = RolloutBest::Sampled {
                params: b.params,
                iteration: b.iteration,
                episode: b.episode,
            };
            state.note_rollout_best(node, best);
        }
        let episodes = state.recorder().episodes() - before.1;
        let env_steps = state.recorder().env_steps() - before.0;
        let counts = &mut state.rollout_counts;
        counts.leaves += u64::from(episodes > 0);
        counts.episodes += episodes;
        counts.env_steps += env_steps;
        self.improved.copy_from_slice(&self.trpo.params()[..start.len()]);
        Ok(())
    }
}

impl Evaluator for GradientEvaluator<'_, '_, '_> {
    fn has_budget(&self) -> bool {
        self.inner.has_budget()
    }

    /// The root as the paper evaluates it (its children are initialisations, which its
    /// parameters never reach); any other leaf by K TRPO iterations and a noise-free
    /// episode of the improved mean. The budget running out before that episode leaves
    /// the leaf its own episode's return (`value`) or unevaluated (`policy`): the run ends
    /// there either way.
    fn evaluate(
        &mut self,
        tree: &Tree,
        node: NodeId,
        seeds: &mut [u32],
    ) -> Result<Option<f64>, RunError> {
        if node == NodeId::ROOT || self.inner.state.recorder().exhausted() {
            return self.inner.evaluate(tree, node, seeds);
        }
        let mut start = std::mem::take(&mut self.inner.node_params);
        self.inner.state.child_params(tree, node, &mut start)?;
        let value = match self.keep {
            RolloutKeep::Value => {
                let ev = &mut self.inner;
                let own = evaluate_node(&mut ev.state, &mut ev.worker, node, &start, seeds)?;
                ev.state.cache_insert(node, &start);
                self.improve(node, &start)?;
                let ev = &mut self.inner;
                if ev.state.recorder().exhausted() {
                    Some(own)
                } else {
                    let r = ev.worker.rollout(&self.improved)?;
                    let best = RolloutBest::Improved(self.improved.clone());
                    if ev.state.count_rollout(node, r) {
                        ev.state.note_rollout_best(node, best);
                    }
                    Some(r.ret)
                }
            }
            RolloutKeep::Policy => {
                self.improve(node, &start)?;
                let ev = &mut self.inner;
                if ev.state.recorder().exhausted() {
                    None
                } else {
                    ev.state.pin(node, &self.improved);
                    let ret =
                        evaluate_node(&mut ev.state, &mut ev.worker, node, &self.improved, seeds)?;
                    ev.state.cache_insert(node, &self.improved);
                    Some(ret)
                }
            }
        };
        self.inner.node_params = start;
        Ok(value)
    }

    fn refill(&mut self, tree: &Tree, node: NodeId, seeds: &mut [u32]) -> Result<bool, RunError> {
        self.inner.refill(tree, node, seeds)
    }

    fn candidate(
        &mut self,
        tree: &Tree,
        parent: NodeId,
        seed: u32,
    ) -> Result<TreeAction, RunError> {
        self.inner.candidate(tree, parent, seed)
    }
}

/// The best policy of a run with gradient rollouts: its exact parameters in the side
/// file, and which policy and noise reproduce the best episode.
pub(crate) fn best_policy(
    ev: &mut PolicyEvaluator<'_, '_>,
    tree: &Tree,
) -> Result<Option<BestPolicy>, RunError> {
    let state = &mut ev.state;
    let Some(node) = state.best_node() else {
        return Ok(None);
    };
    let (params, policy, noise) = match state.rollout_best().cloned() {
        None => {
            let mut p = vec![0.0; state.shape().num_params()];
            state.rebuild(tree, node, &mut p)?;
            (p, RolloutPolicy::Deterministic, None)
        }
        Some(RolloutBest::Improved(p)) => (p, RolloutPolicy::Deterministic, None),
        Some(RolloutBest::Sampled { params, iteration, episode }) => {
            (params, RolloutPolicy::Gaussian, Some((iteration, episode)))
        }
    };
    let params_file = write_params_side_file(state.recorder(), &params)?;
    Ok(Some(BestPolicy::RolloutParamsFile {
        params_file,
        policy,
        node: node.index(),
        iteration: noise.map(|n| n.0),
        episode: noise.map(|n| n.1),
    }))
}

/// A Gaussian MLP that owns its parameters and its action-noise stream: the sampled best
/// episode's policy (the stream is consumed as the episode consumed it, so the first
/// episode after loading is that episode).
struct SampledPolicy {
    params: Vec<f32>,
    std: Vec<f64>,
    noise: ChaCha8Rng,
    mean: MeanRows,
}

impl Actor for SampledPolicy {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        let mu = self.mean.compute(&self.params, obs, 1);
        sample_action(mu, &self.std, Some(&mut self.noise), action);
    }
}

/// The record's best policy as an actor: the deterministic MLP, or the Gaussian one with
/// the recorded episode's noise stream.
pub(crate) fn best_actor(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<Box<dyn Actor + Send>, RunError> {
    let Some(BestPolicy::RolloutParamsFile { params_file, policy, iteration, episode, .. }) =
        &record.best_policy
    else {
        return Err(bad(path, "best_policy is not a gradient rollout's"));
    };
    if *policy == RolloutPolicy::Deterministic {
        return Ok(Box::new(params_file_mlp(path, params_file, env, hidden)?));
    }
    let (Some(iteration), Some(episode)) = (*iteration, *episode) else {
        return Err(bad(path, "a gaussian best_policy without its iteration and episode"));
    };
    let net = rollout_net(env.spec.obs_dim, env.spec.act_dim, hidden);
    let side = side_file(path, params_file)?;
    let bytes = std::fs::read(&side).map_err(|e| bad(path, format!("{}: {e}", side.display())))?;
    if bytes.len() != 4 * net.n_params() {
        return Err(bad(
            path,
            format!(
                "{} holds {} bytes; the Gaussian policy needs {}",
                side.display(),
                bytes.len(),
                4 * net.n_params()
            ),
        ));
    }
    let params = params_from_bytes(&bytes);
    Ok(Box::new(SampledPolicy {
        std: sampling_std(&net, &params),
        noise: action_noise(record.setup.seed, iteration, episode),
        mean: MeanRows::new(&net),
        params,
    }))
}

/// `mctspo replay` of a run with gradient rollouts: the best episode rerun through
/// [`best_actor`].
pub(crate) fn replay(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<ReplayOutcome, RunError> {
    replay_first_episode(record, env, path, || {
        best_actor(record, env, path, hidden).map(|a| a as Box<dyn Actor>)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::MlpShape;

    #[test]
    fn the_rollout_net_has_the_mlp_as_its_mean_network() {
        let env = EnvConfig::new("acrobot", &[], None).unwrap();
        for hidden in [Activation::Relu, Activation::Tanh] {
            let shape = MlpShape::paper(env.spec.obs_dim, env.spec.act_dim, hidden).unwrap();
            let net = rollout_net(env.spec.obs_dim, env.spec.act_dim, hidden);
            assert_eq!(net.log_std_offset(), shape.num_params());
            assert_eq!(net.hidden_activation(), hidden);
        }
    }
}
