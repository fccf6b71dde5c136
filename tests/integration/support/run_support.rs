//! Helpers shared by the end-to-end run tests: building a run, reading its files.

#![allow(dead_code)]

use std::path::Path;

use mctspo::algos::{Algo, AlgoConfig, RawSettings, RunError};
use mctspo::envs::EnvConfig;
use mctspo::run::RunSpec;
use mctspo::run::recorder::{Count, Progress, RunInfo, RunSummary};

/// A run's spec with its algorithm, as the library's callers carry them side by side.
#[derive(Clone, Debug)]
pub struct TestRun {
    pub spec: RunSpec,
    pub algo: AlgoConfig,
}

impl TestRun {
    /// The same run writing under `out`.
    pub fn with_out(&self, out: &Path) -> TestRun {
        let mut t = self.clone();
        t.spec.out = out.to_path_buf();
        t
    }

    /// The record's identity fields of a seed-chain run (MCTSPO, Deep GA).
    pub fn seed_chain_info(&self) -> RunInfo {
        mctspo::algos::mctspo::runner::run_info(&self.spec, &self.algo)
    }
}

/// `mctspo::run::run` of a test's run.
pub fn run(t: &TestRun, progress: &dyn Progress) -> Result<RunSummary, RunError> {
    mctspo::run::run(&t.spec, &t.algo, progress)
}

/// A run of `algo` on `env` with default env params.
pub fn run_spec(
    algo: Algo,
    env: &str,
    steps: u64,
    seed: u32,
    threads: usize,
    out: &Path,
    settings: RawSettings,
) -> TestRun {
    let env = EnvConfig::new(env, &[], None).unwrap();
    let algo = AlgoConfig::new(algo, env.spec.family, &settings).unwrap();
    let spec = RunSpec {
        env,
        steps,
        count: Count::Nominal,
        seed,
        trial: seed,
        threads,
        out: out.to_path_buf(),
        checkpoint_every: None,
    };
    TestRun { spec, algo }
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
