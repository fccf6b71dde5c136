//! `mctspo bench`: throughput measurements printed as `key=value` lines (docs/design.md §6).
//!
//! [`run`] validates the request and emits each line as soon as its measurement ends.
//! `env_lines` picks the env measurement for a task: tasks with their own bench (extra
//! keys such as the engine's share) get an arm there, every other task the generic
//! `env::bench_env`.

pub(crate) mod env;
pub(crate) mod mujoco_env;
pub(crate) mod policy;
pub(crate) mod render;
pub(crate) mod walker_env;

// Each algorithm's own measurement lives in its folder (`Algorithm::bench`); the error
// they all return sits beside the contract that names it.
pub(crate) use crate::algos::bench_error::{BenchError, MAX_SECONDS};
use crate::envs::{EnvConfig, registry};

/// What `bench` can measure (`--what`): the env, the policy and the frames, then every
/// registered algorithm.
pub fn whats() -> Vec<&'static str> {
    let mut w = vec!["env", "policy", "render"];
    w.extend_from_slice(&crate::algos::config::ALGO_NAMES);
    w
}

/// Runs the measurements `what` (all built ones if `None`) on task `env` (every
/// registered task if `None`), each bounded by `seconds`, passing each line to `emit`.
pub fn run(
    what: Option<&str>,
    env: Option<&str>,
    seconds: f64,
    emit: &mut dyn FnMut(&str),
) -> Result<(), BenchError> {
    if !(seconds > 0.0 && seconds <= MAX_SECONDS) {
        return Err(BenchError::BadSeconds { value: seconds });
    }
    let known = whats();
    let whats: Vec<&str> = match what {
        Some(w) if known.contains(&w) => vec![w],
        Some(w) => {
            return Err(BenchError::UnknownWhat { what: w.to_string(), known: known.join(", ") });
        }
        None => known,
    };
    let configs = match env {
        Some(name) => vec![EnvConfig::new(name, &[], None)?],
        None => registry::all()
            .iter()
            .map(|s| EnvConfig::new(s.name, &[], None))
            .collect::<Result<Vec<_>, _>>()?,
    };
    for w in whats {
        match w {
            "env" => {
                for config in &configs {
                    for line in env_lines(config, seconds)? {
                        emit(&line);
                    }
                }
            }
            "render" => {
                for config in &configs {
                    for line in render::bench_render(config, seconds)? {
                        emit(&line);
                    }
                }
            }
            "policy" => {
                policy::run(env, seconds, emit).map_err(|e| BenchError::Run(e.to_string()))?
            }
            other => match crate::algos::Algo::parse(other) {
                // Each algorithm's own measurement (`Algorithm::bench`).
                Some(algo) => {
                    for config in &configs {
                        algo.bench(config, seconds, emit)?;
                    }
                }
                None if what.is_some() => {
                    return Err(BenchError::NotBuilt { what: other.into() });
                }
                None => {}
            },
        }
    }
    Ok(())
}

/// The `bench=env ...` line(s) for one task, each measurement bounded by `seconds`.
pub(crate) fn env_lines(config: &EnvConfig, seconds: f64) -> Result<Vec<String>, BenchError> {
    match config.name() {
        // bench:env-dispatch: one arm per task with its own env bench.
        "bipedal-walker" => Ok(vec![
            walker_env::bench_walker_env(config, seconds)
                .map_err(|e| BenchError::Run(e.to_string()))?,
        ]),
        _ if config.spec.family == crate::envs::Family::Mujoco => Ok(vec![
            mujoco_env::bench_mujoco_env(config, seconds)
                .map_err(|e| BenchError::Run(e.to_string()))?,
        ]),
        _ => Ok(vec![env::bench_env(config, seconds)?.to_string()]),
    }
}
