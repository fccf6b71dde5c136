//! Replay of a TRPO record: its best sampled episode re-sampled from the side file and
//! its noise stream, and its mean (noise-free) policy as an actor.

use std::path::Path;

use super::EnvFactory;
use super::noise::{action_noise, forward_kernel, noise_json};
use crate::algos::ReplayOutcome;
use crate::algos::params_file::params_from_bytes;
use crate::envs::EnvConfig;
use crate::policy::gaussian_mlp::{GaussianActor, GaussianMlp};
use crate::rollout::{Episode, EpisodeRunner};
use crate::run::RunError;
use crate::run::recorder::{BestPolicy, RunRecord};

/// The mean (noise-free) action of a TRPO record's best parameters: the Gaussian
/// policy's deterministic part, which owns its parameters.
pub struct MeanPolicy {
    net: GaussianMlp,
    params: Vec<f32>,
}

impl crate::rollout::Actor for MeanPolicy {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        GaussianActor::new(&self.net, &self.params, None).act(obs, action);
    }
}

/// A TRPO record's best policy as its mean action (the sampled episode that scored the
/// record's best return drew noise on top of it; `replay` re-samples that one).
pub fn mean_policy_actor(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
    let err = |m: String| RunError::Replay { path: path.to_path_buf(), message: m };
    let Some(BestPolicy::ParamsFile { params_file, .. }) = &record.best_policy else {
        return Err(err(format!("best_policy {:?} names no params_file", record.best_policy)));
    };
    let side = crate::algos::replay::side_file(path, params_file)?;
    let bytes = std::fs::read(&side).map_err(|e| err(format!("{}: {e}", side.display())))?;
    let net = GaussianMlp::trpo(env.spec.obs_dim, env.spec.act_dim);
    if bytes.len() != 4 * net.n_params() {
        return Err(err(format!(
            "{} holds {} bytes; the policy needs {}",
            side.display(),
            bytes.len(),
            4 * net.n_params()
        )));
    }
    let params = params_from_bytes(&bytes);
    Ok(Box::new(MeanPolicy { net, params }))
}

/// `mctspo replay` of a TRPO record on the envs `make_env` builds: the side file the
/// record names, beside it.
pub fn replay_with_env(
    path: &Path,
    record: &RunRecord,
    make_env: EnvFactory,
    horizon: usize,
) -> Result<ReplayOutcome, RunError> {
    let err = |m: String| RunError::Replay { path: path.to_path_buf(), message: m };
    match &record.best_policy {
        Some(BestPolicy::ParamsFile { params_file, iteration, episode }) => {
            let side = crate::algos::replay::side_file(path, params_file)?;
            replay_params(path, record, &side, *iteration, *episode, make_env, horizon)
        }
        other => Err(err(format!("best_policy {other:?} names no params_file"))),
    }
}

/// Re-samples the record's best episode (its parameters from the side file `side`, its
/// noise stream from (seed, iteration, episode)) on the envs `make_env` builds, and runs
/// the mean policy once.
pub fn replay_params(
    path: &Path,
    record: &RunRecord,
    side: &Path,
    iteration: u64,
    episode: u64,
    make_env: EnvFactory,
    horizon: usize,
) -> Result<ReplayOutcome, RunError> {
    let err = |m: String| RunError::Replay { path: path.to_path_buf(), message: m };
    if record.identity.noise != noise_json() {
        return Err(err(format!(
            "the record's noise stream {} is not this build's {}",
            record.identity.noise,
            noise_json()
        )));
    }
    let seed = record.setup.seed;
    let recorded =
        record.best_return.ok_or_else(|| err("the record has no best_return".to_string()))?;
    let bytes = std::fs::read(side).map_err(|e| err(format!("{}: {e}", side.display())))?;
    let env = make_env()?;
    let net = GaussianMlp::trpo(env.obs_dim(), env.act_dim());
    if bytes.len() != 4 * net.n_params() {
        return Err(err(format!(
            "{} holds {} bytes; a {}->{} Gaussian MLP needs {} ({} f32)",
            side.display(),
            bytes.len(),
            net.obs_dim(),
            net.act_dim(),
            4 * net.n_params(),
            net.n_params()
        )));
    }
    let params = params_from_bytes(&bytes);
    let mut runner = EpisodeRunner::from_env(env, horizon);
    let mut ep = Episode::default();
    let noise = action_noise(seed, iteration, episode);
    runner.run(&mut GaussianActor::new(&net, &params, Some(noise)), &mut ep)?;
    let episode = std::mem::take(&mut ep);
    runner.run(&mut GaussianActor::new(&net, &params, None), &mut ep)?;
    Ok(ReplayOutcome {
        ret: episode.ret,
        recorded,
        mean_policy_return: Some(ep.ret),
        forward_kernel: forward_kernel(),
        recorded_kernel: record.identity.forward_kernel.clone(),
        episode,
    })
}
