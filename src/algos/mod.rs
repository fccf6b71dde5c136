//! Policy search algorithms: MCTSPO, Deep GA with safe mutation, TRPO.
//!
//! [`run`] is the one entry point the CLI and the sweep call: it builds the run's thread
//! pool, starts the recorder and hands over to the algorithm. [`replay`] rebuilds a
//! recorded best policy and reruns it.

pub mod config;
pub mod deep_ga;
pub mod mctspo;
pub mod parallel;
pub mod replay;
pub mod safe_mutation;
pub mod trpo;

use std::path::{Path, PathBuf};

use serde_json::Value;
use thiserror::Error;

pub use config::{AlgoConfig, AlgoSettings, ConfigError};

use crate::envs::{EnvConfig, EnvError, Family};
use crate::record::{Progress, RecordError, RunSummary};

#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool { threads: usize, message: String },
    #[error("cannot replay {path}: {message}")]
    Replay { path: PathBuf, message: String },
    #[error("{0}")]
    Other(String),
}

/// The paper's budgets (its figure axes): 5e6 env steps classic, 2e7 MuJoCo.
pub fn default_budget(family: Family) -> u64 {
    match family {
        Family::Classic => 5_000_000,
        Family::Mujoco => 20_000_000,
    }
}

/// Everything one run needs: (env, algo, config, trial) plus run-level settings that never
/// enter the config label.
#[derive(Clone, Debug)]
pub struct RunSpec {
    pub env: EnvConfig,
    pub algo: AlgoConfig,
    /// The env-step cap, checked between episodes.
    pub steps: u64,
    pub seed: u32,
    pub trial: u32,
    pub threads: usize,
    pub out: PathBuf,
}

impl RunSpec {
    pub fn config_label(&self) -> String {
        self.algo.label(self.env.spec.family)
    }

    /// The run record's identity fields, with the algorithm's direction or noise source
    /// and forward kernel.
    pub fn run_info(&self, noise: Value, forward_kernel: String) -> crate::record::RunInfo {
        crate::record::RunInfo {
            env: self.env.label(),
            algo: self.algo.algo_name().to_string(),
            config_label: self.config_label(),
            config: self.config_json(),
            trial: self.trial,
            seed: self.seed,
            budget: self.steps,
            threads: self.threads,
            noise,
            forward_kernel,
        }
    }

    /// The JSON `config` object: every algorithm setting plus the env params.
    pub fn config_json(&self) -> serde_json::Map<String, Value> {
        let mut m = self.algo.to_json();
        for (k, v) in self.env.params() {
            m.insert(k.clone(), serde_json::json!(v));
        }
        if let Some(model) = &self.env.model {
            let abs = std::path::absolute(model).unwrap_or_else(|_| model.clone());
            m.insert("model".into(), serde_json::json!(abs.display().to_string()));
        }
        m
    }
}

/// Runs one (env, algo, config, trial) to its budget, writing the curve and the record.
pub fn run(spec: &RunSpec, progress: &dyn Progress) -> Result<RunSummary, RunError> {
    if spec.steps == 0 {
        return Err(RunError::Other("the step budget must be at least 1 (got --steps 0)".into()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.threads.max(1))
        .build()
        .map_err(|e| RunError::ThreadPool { threads: spec.threads, message: e.to_string() })?;
    pool.install(|| match &spec.algo {
        AlgoConfig::Mctspo(cfg) => mctspo::runner::run_mctspo(spec, cfg, progress),
        AlgoConfig::DeepGa(cfg) => deep_ga::run_deep_ga(spec, cfg, progress),
        AlgoConfig::Trpo(cfg) => trpo::run(spec, cfg, progress),
    })
}

/// What `mctspo replay` found.
#[derive(Clone, Debug)]
pub struct ReplayOutcome {
    /// The rerun's return, to compare with the record's `best_return`.
    pub ret: f64,
    pub recorded: f64,
    /// TRPO: the return of the mean (noise-free) policy.
    pub mean_policy_return: Option<f64>,
}

/// Rebuilds the best policy of the run record at `path` and reruns it.
pub fn replay(path: &Path) -> Result<ReplayOutcome, RunError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RunError::Replay { path: path.to_path_buf(), message: e.to_string() })?;
    let record: Value = serde_json::from_str(&text)
        .map_err(|e| RunError::Replay { path: path.to_path_buf(), message: e.to_string() })?;
    match record["algo"].as_str().unwrap_or("") {
        "mctspo" | "deep-ga" => replay::replay_seed_chain(&record, path),
        "trpo" => trpo::replay(path, &record),
        algo => Err(RunError::Replay {
            path: path.to_path_buf(),
            message: format!("the record's algo `{algo}` is not one of mctspo, deep-ga, trpo"),
        }),
    }
}
