//! Policy search algorithms, one folder (or file) each, listed in [`registry`]; the
//! contract they implement is [`algorithm::Algorithm`] (docs/extending.md).
//!
//! [`run`] is the one entry point the CLI and the sweep call: it builds the run's thread
//! pool and hands over to the algorithm through the driver, which owns the recorder and
//! the checkpoint. [`replay`] rebuilds a recorded best policy and reruns it.

pub mod algorithm;
pub mod checkpointing;
pub mod config;
pub mod deep_ga;
pub mod mctspo;
pub mod parallel;
pub mod registry;
pub mod replay;
pub mod safe_mutation;
pub mod settings;
pub mod trpo;

use std::path::{Path, PathBuf};

use serde_json::Value;
use thiserror::Error;

pub use config::{Algo, AlgoConfig};
pub use settings::{ConfigError, RawSettings};

use crate::envs::{EnvConfig, EnvError, Family};
use crate::policy::PolicyError;
use crate::record::{Count, Progress, RecordError, RunInfo, RunSummary};
use crate::run_record::{RecordReadError, Status};

/// Why a run (or a replay) stopped. Each source keeps its own variant, so a caller can
/// tell a policy error from an engine error from an I/O error.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error(transparent)]
    ReadRecord(#[from] RecordReadError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool { threads: usize, message: String },
    #[error("the step budget must be at least 1 env step (got {0})")]
    ZeroBudget(u64),
    #[error("--algo {algo} needs a behaviour characteristic, and task {env} declares none")]
    NoBehaviour { env: String, algo: &'static str },
    #[error("the horizon must be at least 1 step (got 0)")]
    ZeroHorizon,
    #[error("cannot replay {path}: {message}")]
    Replay { path: PathBuf, message: String },
    #[error("a worker task panicked: {0}")]
    WorkerPanicked(String),
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
    /// A stop was requested (SIGTERM, SIGINT): the run saved its checkpoint, when
    /// checkpoints are on, and its record says `running`.
    #[error("{} stopped by {}; {}", record.display(), crate::checkpoint::signal_name(*signal), match checkpoint {
        Some(c) => format!("checkpoint {} resumes it", c.display()),
        None => "checkpoints are off, a resume starts it from zero".to_string(),
    })]
    Stopped { signal: i32, record: PathBuf, checkpoint: Option<PathBuf> },
}

impl RunError {
    /// The error for a caught panic, with its message when it has one.
    pub fn from_panic(payload: &(dyn std::any::Any + Send)) -> RunError {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".to_string());
        RunError::WorkerPanicked(message)
    }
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
    /// The env-step cap, checked between episodes, in charged steps.
    pub steps: u64,
    /// How episodes are charged against `steps`.
    pub count: Count,
    pub seed: u32,
    pub trial: u32,
    pub threads: usize,
    pub out: PathBuf,
    /// Search time between checkpoints; `None` turns them off. Run-level: in no label,
    /// config or settings hash.
    pub checkpoint_every: Option<std::time::Duration>,
}

impl RunSpec {
    /// The algorithm's label, with `_countreal` when the count is not the default.
    pub fn config_label(&self) -> String {
        let mut label = self.algo.label(self.env.spec.family);
        if self.count != Count::Nominal {
            label.push_str("_count");
            label.push_str(self.count.name());
        }
        label
    }

    /// What one episode is charged: each algorithm states it (`Algorithm::charge`);
    /// `None` charges the steps that ran.
    pub fn charge_per_episode(&self) -> Option<u64> {
        self.algo.algo().charge(self.count, self.env.horizon() as u64)
    }

    /// Where this run's files go.
    pub fn location(&self) -> crate::record::RunLocation {
        crate::record::RunLocation::new(
            &self.env.label(),
            self.algo.algo_name(),
            &self.config_label(),
            self.trial,
        )
    }

    /// The SHA-256 of everything that decides this run's numbers (docs/design.md §5
    /// "Checkpoints"): a checkpoint written under another hash is refused.
    pub fn settings_hash(&self, noise: &Value, forward_kernel: &str) -> Result<[u8; 32], RunError> {
        let mut h = crate::checkpoint::SettingsHash::default();
        let config = Value::Object(self.config_json()).to_string();
        let model = self.env.model_bytes()?;
        h.part("env", self.env.label().as_bytes())
            .part("algo", self.algo.algo().name().as_bytes())
            .part("config", config.as_bytes())
            .part("model", model.as_deref().unwrap_or(b""))
            .part("seed", &self.seed.to_le_bytes())
            .part("trial", &self.trial.to_le_bytes())
            .part("budget", &self.steps.to_le_bytes())
            .part("count", self.count.name().as_bytes())
            .part("noise", noise.to_string().as_bytes())
            .part("forward_kernel", forward_kernel.as_bytes());
        Ok(h.finish())
    }

    /// This run's checkpoint file, at `--checkpoint-every`.
    pub fn checkpointer(
        &self,
        noise: &Value,
        forward_kernel: &str,
    ) -> Result<crate::checkpoint::Checkpointer, RunError> {
        Ok(crate::checkpoint::Checkpointer::new(
            self.location().checkpoint_path(&self.out),
            self.settings_hash(noise, forward_kernel)?,
            self.checkpoint_every,
        ))
    }

    /// The run record's identity fields, with the algorithm's direction or noise source
    /// and forward kernel.
    pub fn run_info(&self, noise: Value, forward_kernel: String) -> RunInfo {
        RunInfo {
            env: self.env.label(),
            algo: self.algo.algo(),
            config_label: self.config_label(),
            config: self.config_json(),
            trial: self.trial,
            seed: self.seed,
            budget: self.steps,
            threads: self.threads,
            noise,
            forward_kernel,
            count: self.count,
            charge_per_episode: self.charge_per_episode(),
        }
    }

    /// The JSON `config` object: every algorithm setting plus the env params, and the
    /// model file's absolute path for a run on another MJCF file.
    pub fn config_json(&self) -> serde_json::Map<String, Value> {
        let mut m = self.algo.to_json();
        for (k, v) in self.env.params() {
            m.insert(k.clone(), serde_json::json!(v));
        }
        if let Some(model) = &self.env.model {
            m.insert("model".into(), serde_json::json!(model.display().to_string()));
        }
        m
    }
}

/// Runs one (env, algo, config, trial) to its budget, writing the curve and the record.
pub fn run(spec: &RunSpec, progress: &dyn Progress) -> Result<RunSummary, RunError> {
    if spec.steps == 0 {
        return Err(RunError::ZeroBudget(0));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.threads.max(1))
        .build()
        .map_err(|e| RunError::ThreadPool { threads: spec.threads, message: e.to_string() })?;
    let result = pool.install(|| spec.algo.run(spec, progress));
    if let Err(e) = &result
        && !matches!(e, RunError::Stopped { .. })
    {
        mark_failed(&spec.location().json_path(&spec.out), &e.to_string());
    }
    result
}

/// Rewrites the record a run left behind when it ended on an error: `failed`, with the
/// error's message, so no sweep takes it for a run in flight. The checkpoint and curve
/// stay (`--retry-failed` resumes from them). Best effort: the error itself is what the
/// caller reports, and a record that cannot be rewritten still says `running`.
fn mark_failed(json_path: &Path, message: &str) {
    let Ok(mut record) = crate::run_record::RunRecord::read(json_path) else { return };
    let unexplained_failure = record.status == Status::Failed && record.error.is_none();
    if record.status != Status::Running && !unexplained_failure {
        return;
    }
    record.status = Status::Failed;
    // A failed run states no result (as the recorder writes it).
    record.best_return = None;
    record.error = Some(message.to_string());
    let _ = crate::record::write_atomic(json_path, record.to_json_pretty().as_bytes());
}

/// What `mctspo replay` found.
#[derive(Clone, Debug)]
pub struct ReplayOutcome {
    /// The rerun's return, to compare with the record's `best_return`.
    pub ret: f64,
    pub recorded: f64,
    /// TRPO: the return of the mean (noise-free) policy.
    pub mean_policy_return: Option<f64>,
    /// The forward kernel the replay ran and the one the record states: replay is exact
    /// only where they agree (another CPU's SIMD path, or another release's arithmetic,
    /// gives other floats).
    pub forward_kernel: String,
    pub recorded_kernel: String,
}

/// Rebuilds the best policy of the run record at `path` and reruns it. Only a complete
/// record replays, and its side file must sit beside it.
pub fn replay(path: &Path) -> Result<ReplayOutcome, RunError> {
    let record = crate::run_record::RunRecord::read(path)?;
    replay::replay_record(&record, path)
}
