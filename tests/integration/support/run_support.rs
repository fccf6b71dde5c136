//! Helpers shared by the end-to-end run tests: building a run, reading its files.

#![allow(dead_code)]

use std::path::Path;

use mctspo::algos::{Algo, AlgoConfig, RawSettings};
use mctspo::envs::EnvConfig;
use mctspo::run::RunSpec;
use mctspo::run::recorder::Count;

/// A run of `algo` on `env` with default env params.
pub fn run_spec(
    algo: Algo,
    env: &str,
    steps: u64,
    seed: u32,
    threads: usize,
    out: &Path,
    settings: RawSettings,
) -> RunSpec {
    let env = EnvConfig::new(env, &[], None).unwrap();
    let algo = AlgoConfig::new(algo, env.spec.family, &settings).unwrap();
    RunSpec {
        env,
        algo,
        steps,
        count: Count::Nominal,
        seed,
        trial: seed,
        threads,
        out: out.to_path_buf(),
        checkpoint_every: None,
    }
}

/// A curve file without its last (wall-clock) column.
pub fn curve_without_wall(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect()
}

pub fn read_record(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
