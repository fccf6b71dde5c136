//! What the algorithms' replays share (`Algorithm::replay`, `Algorithm::best_actor`): the
//! task a record ran on, its side file, and the rebuild of a seed chain or a parameter
//! file into the policy the search ran. `best_policy.rs` picks the record's algorithm.
//!
//! Seed-chain algorithms (MCTSPO, Deep GA) store the chain; the policy is rebuilt by the
//! same fold the search used, so the rerun's return equals the record bit for bit as long
//! as the direction source is the same (`noise` must match) and the forward kernel gives
//! the same floats (`forward_kernel`; another CPU may take another SIMD path). TRPO stores
//! its parameters in a side file beside the record and re-samples the recorded episode.
//!
//! The env comes from the record alone: the task name of its label, every parameter from
//! `config`, and `config.model`, an absolute path fixed when the run started, so a replay
//! works from any working directory.

use std::path::{Path, PathBuf};

use super::ReplayOutcome;
use crate::envs::{EnvConfig, registry};
use crate::policy::{
    Activation, MlpActor, MlpShape, Mutation, build_policy, first_non_finite_link, noise_identity,
};
use crate::rollout::{Actor, Episode, EpisodeRunner};
use crate::run::RunError;
use crate::run::record::{BestPolicy, RunRecord};

/// A record that cannot be replayed, with why.
pub(crate) fn bad(path: &Path, message: impl Into<String>) -> RunError {
    RunError::Replay { path: path.to_path_buf(), message: message.into() }
}

/// The record's `best_return`, which a replay reruns.
fn recorded_best_return(record: &RunRecord, path: &Path) -> Result<f64, RunError> {
    record.best_return.ok_or_else(|| bad(path, "a complete record without best_return"))
}

/// What a replay found: the rerun `episode` beside the record's `recorded` return and
/// forward kernel.
fn outcome(record: &RunRecord, recorded: f64, episode: Episode) -> ReplayOutcome {
    ReplayOutcome {
        ret: episode.ret,
        recorded,
        mean_policy_return: None,
        forward_kernel: crate::policy::forward_kernel(),
        recorded_kernel: record.identity.forward_kernel.clone(),
        episode,
    }
}

/// The replay of a record whose best episode is the first episode of the actor
/// `make_actor` builds (after the record's `best_return` is read).
pub(crate) fn replay_first_episode<'a>(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    make_actor: impl FnOnce() -> Result<Box<dyn Actor + 'a>, RunError>,
) -> Result<ReplayOutcome, RunError> {
    let recorded = recorded_best_return(record, path)?;
    let mut actor = make_actor()?;
    let mut runner = EpisodeRunner::new(env)?;
    let mut episode = Episode::default();
    runner.run(actor.as_mut(), &mut episode)?;
    Ok(outcome(record, recorded, episode))
}

/// The env a record ran on: the base name of its label plus the params in `config`.
pub(crate) fn env_from_record(record: &RunRecord) -> Result<EnvConfig, RunError> {
    let label = record.setup.env.as_str();
    let name = label.split('@').next().unwrap_or(label);
    let spec = registry::find(name)?;
    let params: Vec<(String, f64)> = spec
        .all_params()
        .iter()
        .filter_map(|p| {
            record
                .setup
                .config
                .get(p.name)
                .and_then(|v| v.as_f64())
                .map(|v| (p.name.to_string(), v))
        })
        .collect();
    let model = record.setup.config.get("model").and_then(|v| v.as_str()).map(PathBuf::from);
    let env = EnvConfig::new(name, &params, model)?;
    // A record of a `--model` run names its file's digest: replaying on a file that has
    // changed since would rerun another body.
    if let Some(recorded) = registry::label_model_digest(label)
        && env.model_digest() != Some(recorded)
    {
        return Err(RunError::Replay {
            path: PathBuf::from(
                record.setup.config.get("model").and_then(|v| v.as_str()).unwrap_or(""),
            ),
            message: format!(
                "the run's model had SHA-256 {recorded}..., the file now has {}...: it changed \
                 since the run",
                env.model_digest().unwrap_or("none")
            ),
        });
    }
    Ok(env)
}

/// The side file a record names, which must be a plain file name in the record's own
/// directory (a record cannot make replay read anything else).
pub(crate) fn side_file(path: &Path, name: &str) -> Result<PathBuf, RunError> {
    let plain =
        Path::new(name).file_name().is_some_and(|f| f == name) && name != ".." && name != ".";
    if !plain {
        return Err(bad(
            path,
            format!("best_policy.params_file `{name}` is not a file name in the run's directory"),
        ));
    }
    Ok(path.parent().unwrap_or(Path::new("")).join(name))
}

/// The replay of a seed-chain record (MCTSPO, Deep GA): the chain folded into the
/// deterministic MLP of `hidden` activation, rerun once.
pub(crate) fn replay_seed_chain_record(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<ReplayOutcome, RunError> {
    let recorded = recorded_best_return(record, path)?;
    let Some(BestPolicy::SeedChain { chain, .. }) = &record.best_policy else {
        return Err(bad(
            path,
            format!("best_policy is not of the kind --algo {} writes", record.setup.algo),
        ));
    };
    let episode = replay_seed_chain(record, chain, env, path, hidden)?;
    Ok(outcome(record, recorded, episode))
}

/// The episode of the seed-chain policy `chain`.
fn replay_seed_chain(
    record: &RunRecord,
    chain: &[(u32, f64)],
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<Episode, RunError> {
    if record.identity.noise != noise_identity() {
        return Err(bad(
            path,
            "the record's noise table differs from this build's; its seed chain means other directions",
        ));
    }
    let mut actor = seed_chain_mlp(chain, env, path, hidden)?;
    let mut runner = EpisodeRunner::new(env)?;
    let mut ep = Episode::default();
    runner.run(&mut actor, &mut ep)?;
    Ok(ep)
}

/// The deterministic MLP a seed chain folds into, on `env`'s dimensions. A chain whose
/// folded parameters are not all finite is refused, naming its first bad link: every
/// action of such a policy is NaN, its episode is cut and would score whatever the record
/// says, and no search keeps such a policy as its best.
fn seed_chain_mlp(
    record_chain: &[(u32, f64)],
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<MlpActor, RunError> {
    let chain: Vec<Mutation> =
        record_chain.iter().map(|&(s, m)| Mutation::new(s, m as f32)).collect();
    let shape = MlpShape::paper(env.spec.obs_dim, env.spec.act_dim, hidden)?;
    let mut params = vec![0.0; shape.num_params()];
    build_policy(&shape, &chain, &mut params)?;
    if !params.iter().all(|v| v.is_finite())
        && let Some(i) = first_non_finite_link(&shape, &chain)?
    {
        let (seed, magnitude) = record_chain[i];
        return Err(bad(
            path,
            format!(
                "best_policy.chain[{i}] (seed {seed}, magnitude {}) makes the folded parameters \
                 non-finite: not a policy a run could have kept",
                crate::number_text::shortest(magnitude)
            ),
        ));
    }
    Ok(MlpActor::new(shape, params)?)
}

/// The best policy of a seed-chain record (MCTSPO, Deep GA) as an actor.
pub(crate) fn seed_chain_actor(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
    let Some(BestPolicy::SeedChain { chain, .. }) = &record.best_policy else {
        return Err(bad(
            path,
            format!("best_policy is not of the kind --algo {} writes", record.setup.algo),
        ));
    };
    if record.identity.noise != noise_identity() {
        return Err(bad(
            path,
            "the record's noise table differs from this build's; its seed chain means other directions",
        ));
    }
    Ok(Box::new(seed_chain_mlp(chain, env, path, hidden)?))
}

/// The replay of a record whose best policy is a deterministic MLP's parameters in a
/// side file (little-endian f32, as `params_file::params_bytes` writes them): one episode.
pub(crate) fn replay_params_file(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<ReplayOutcome, RunError> {
    replay_first_episode(record, env, path, || {
        let Some(BestPolicy::ParamsFile { params_file, .. }) = &record.best_policy else {
            return Err(bad(
                path,
                format!("best_policy is not of the kind --algo {} writes", record.setup.algo),
            ));
        };
        Ok(Box::new(params_file_mlp(path, params_file, env, hidden)?))
    })
}

/// The best policy of a record whose parameters sit in a side file (OpenAI-ES, novelty
/// search) as an actor.
pub(crate) fn params_file_actor(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
    hidden: Activation,
) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
    let Some(BestPolicy::ParamsFile { params_file, .. }) = &record.best_policy else {
        return Err(bad(
            path,
            format!("best_policy is not of the kind --algo {} writes", record.setup.algo),
        ));
    };
    Ok(Box::new(params_file_mlp(path, params_file, env, hidden)?))
}

/// The deterministic MLP whose little-endian f32 parameters the side file `params_file`
/// beside the record at `path` holds.
pub(crate) fn params_file_mlp(
    path: &Path,
    params_file: &str,
    env: &EnvConfig,
    hidden: Activation,
) -> Result<MlpActor, RunError> {
    let side = side_file(path, params_file)?;
    let bytes = std::fs::read(&side).map_err(|e| bad(path, format!("{}: {e}", side.display())))?;
    let shape = MlpShape::paper(env.spec.obs_dim, env.spec.act_dim, hidden)?;
    if bytes.len() != 4 * shape.num_params() {
        return Err(bad(
            path,
            format!(
                "{} holds {} bytes; the policy needs {} ({} f32)",
                side.display(),
                bytes.len(),
                4 * shape.num_params(),
                shape.num_params()
            ),
        ));
    }
    let params = super::params_file::params_from_bytes(&bytes);
    Ok(MlpActor::new(shape, params)?)
}
