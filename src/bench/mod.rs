//! `mctspo bench`: throughput measurements printed as `key=value` lines (design.md §6).
//!
//! [`env_lines`] picks the env measurement for a task: tasks with their own bench (extra
//! keys such as the engine's share) get an arm there, every other task the generic
//! [`env::bench_env`].

pub mod env;

use anyhow::Result;

use crate::envs::EnvConfig;

/// What `bench` can measure (`--what`).
pub const WHATS: &[&str] = &["env", "policy", "mctspo", "deep-ga", "trpo"];

/// The `bench=env ...` line(s) for one task, each measurement bounded by `seconds`.
pub fn env_lines(config: &EnvConfig, seconds: f64) -> Result<Vec<String>> {
    #[allow(clippy::match_single_binding)]
    match config.name() {
        // bench:env-dispatch: one arm per task with its own env bench, e.g.
        //   "bipedal-walker" => walker_env::bench_walker_env(config, seconds),
        //   _ if config.spec.family == Family::Mujoco => mujoco_env::bench_mujoco_env(..),
        _ => Ok(vec![env::bench_env(config, seconds)?.to_string()]),
    }
}
