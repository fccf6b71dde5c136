//! `mctspo replay`: rebuild a recorded best policy and rerun it.
//!
//! Seed-chain algorithms (MCTSPO, Deep GA) store the chain; the policy is rebuilt by the
//! same fold the search used, so the rerun's return equals the record bit for bit as long
//! as the direction source is the same (`noise` must match) and the forward kernel gives
//! the same floats (`forward_kernel`; another CPU may take another SIMD path).

use std::path::Path;

use serde_json::Value;

use super::{ReplayOutcome, RunError};
use crate::envs::{EnvConfig, registry};
use crate::policy::{Activation, MlpActor, MlpShape, Mutation, build_policy, noise_identity};
use crate::rollout::{Episode, EpisodeRunner};

fn bad(path: &Path, message: impl Into<String>) -> RunError {
    RunError::Replay { path: path.to_path_buf(), message: message.into() }
}

/// The env a record ran on: the base name of its label plus the params in `config`.
pub fn env_from_record(record: &Value, path: &Path) -> Result<EnvConfig, RunError> {
    let label = record["env"].as_str().ok_or_else(|| bad(path, "no `env` in the record"))?;
    let name = label.split('@').next().unwrap_or(label);
    let spec = registry::find(name)?;
    let config = &record["config"];
    let mut params = Vec::new();
    for p in spec.all_params() {
        if let Some(v) = config[p.name].as_f64() {
            params.push((p.name.to_string(), v));
        }
    }
    let model = config["model"].as_str().map(std::path::PathBuf::from);
    Ok(EnvConfig::new(name, &params, model)?)
}

/// Reads a seed chain `[[seed, magnitude], ...]`.
pub fn chain_from_json(v: &Value, path: &Path) -> Result<Vec<Mutation>, RunError> {
    let arr = v.as_array().ok_or_else(|| bad(path, "best_policy.chain is not an array"))?;
    arr.iter()
        .map(|e| {
            let seed = e[0].as_u64().and_then(|s| u32::try_from(s).ok());
            let mag = e[1].as_f64();
            match (seed, mag) {
                (Some(s), Some(m)) => Ok(Mutation::new(s, m as f32)),
                _ => Err(bad(path, format!("bad chain entry {e}"))),
            }
        })
        .collect()
}

/// Reruns the seed-chain policy of an MCTSPO or Deep GA record.
pub fn replay_seed_chain(record: &Value, path: &Path) -> Result<ReplayOutcome, RunError> {
    if record["noise"] != noise_identity() {
        return Err(bad(
            path,
            "the record's noise table differs from this build's; its seed chain means other directions",
        ));
    }
    let recorded = record["best_return"]
        .as_f64()
        .ok_or_else(|| bad(path, "the record has no best_return (was the run complete?)"))?;
    let policy = &record["best_policy"];
    let chain = chain_from_json(&policy["chain"], path)?;
    let env = env_from_record(record, path)?;
    let hidden = match record["config"]["hidden_activation"].as_str() {
        Some("tanh") => Activation::Tanh,
        _ => Activation::Relu,
    };
    let mut runner = EpisodeRunner::new(&env)?;
    let shape = MlpShape::paper(runner.obs_dim(), runner.act_dim(), hidden)
        .map_err(|e| bad(path, e.to_string()))?;
    let mut params = vec![0.0; shape.num_params()];
    build_policy(&shape, &chain, &mut params).map_err(|e| bad(path, e.to_string()))?;
    let mut actor = MlpActor::new(shape, params).map_err(|e| bad(path, e.to_string()))?;
    let mut ep = Episode::default();
    runner.run(&mut actor, &mut ep)?;
    Ok(ReplayOutcome { ret: ep.ret, recorded, mean_policy_return: None })
}
