//! `mctspo replay`: rebuild a recorded best policy and rerun it, for all three algorithms.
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

use super::config::Algo;
use super::{ReplayOutcome, RunError};
use crate::envs::{EnvConfig, registry};
use crate::policy::{MlpActor, MlpShape, Mutation, build_policy, noise_identity};
use crate::rollout::{Episode, EpisodeRunner};
use crate::run_record::{BestPolicy, RunRecord, Status};

fn bad(path: &Path, message: impl Into<String>) -> RunError {
    RunError::Replay { path: path.to_path_buf(), message: message.into() }
}

/// The env a record ran on: the base name of its label plus the params in `config`.
pub fn env_from_record(record: &RunRecord) -> Result<EnvConfig, RunError> {
    let label = record.env.as_str();
    let name = label.split('@').next().unwrap_or(label);
    let spec = registry::find(name)?;
    let params: Vec<(String, f64)> = spec
        .all_params()
        .iter()
        .filter_map(|p| {
            record.config.get(p.name).and_then(|v| v.as_f64()).map(|v| (p.name.to_string(), v))
        })
        .collect();
    let model = record.config.get("model").and_then(|v| v.as_str()).map(PathBuf::from);
    let env = EnvConfig::new(name, &params, model)?;
    // A record of a `--model` run names its file's digest: replaying on a file that has
    // changed since would rerun another body.
    if let Some(recorded) = registry::label_model_digest(label)
        && env.model_digest() != Some(recorded)
    {
        return Err(RunError::Replay {
            path: PathBuf::from(record.config.get("model").and_then(|v| v.as_str()).unwrap_or("")),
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
pub fn side_file(path: &Path, name: &str) -> Result<PathBuf, RunError> {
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

/// Reruns the best policy of a complete record read from `path`.
pub fn replay_record(record: &RunRecord, path: &Path) -> Result<ReplayOutcome, RunError> {
    if record.status != Status::Complete {
        return Err(bad(
            path,
            format!(
                "its status is `{}`: only a complete run has a best policy to replay",
                record.status.name()
            ),
        ));
    }
    let recorded =
        record.best_return.ok_or_else(|| bad(path, "a complete record without best_return"))?;
    let env = env_from_record(record)?;
    match (&record.best_policy, record.algo) {
        (Some(BestPolicy::SeedChain { chain, .. }), Algo::Mctspo | Algo::DeepGa) => {
            let ret = replay_seed_chain(record, chain, &env, path)?;
            Ok(ReplayOutcome {
                ret,
                recorded,
                mean_policy_return: None,
                forward_kernel: crate::policy::forward_kernel(),
                recorded_kernel: record.forward_kernel.clone(),
            })
        }
        (Some(BestPolicy::ParamsFile { params_file, iteration, episode }), Algo::Trpo) => {
            let side = side_file(path, params_file)?;
            super::trpo::replay_params(
                path,
                record,
                &side,
                *iteration,
                *episode,
                &|| env.build(),
                env.horizon(),
            )
        }
        (None, _) => Err(bad(path, "the record has no best_policy")),
        (Some(_), algo) => {
            Err(bad(path, format!("best_policy is not of the kind --algo {algo} writes")))
        }
    }
}

/// The return of the seed-chain policy of an MCTSPO or Deep GA record.
fn replay_seed_chain(
    record: &RunRecord,
    chain: &[(u32, f64)],
    env: &EnvConfig,
    path: &Path,
) -> Result<f64, RunError> {
    if record.noise != noise_identity() {
        return Err(bad(
            path,
            "the record's noise table differs from this build's; its seed chain means other directions",
        ));
    }
    let chain: Vec<Mutation> = chain.iter().map(|&(s, m)| Mutation::new(s, m as f32)).collect();
    let family = env.spec.family;
    let hidden = match super::AlgoConfig::from_record(record.algo, family, &record.config)? {
        super::AlgoConfig::Mctspo(m) => m.hidden_activation,
        super::AlgoConfig::DeepGa(g) => g.hidden_activation,
        super::AlgoConfig::Trpo(_) => unreachable!("matched on the algorithm above"),
    };
    let mut runner = EpisodeRunner::new(env)?;
    let shape = MlpShape::paper(runner.obs_dim(), runner.act_dim(), hidden)?;
    let mut params = vec![0.0; shape.num_params()];
    build_policy(&shape, &chain, &mut params)?;
    let mut actor = MlpActor::new(shape, params)?;
    let mut ep = Episode::default();
    runner.run(&mut actor, &mut ep)?;
    Ok(ep.ret)
}
