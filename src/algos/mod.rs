//! Policy search algorithms, one folder (or file) each, listed in [`registry`]; the
//! contract they implement is [`algorithm::Algorithm`] (docs/extending.md).
//!
//! [`crate::run::run`] is the one entry point the CLI and the sweep call: it builds the
//! run's thread pool and hands over to the algorithm through the driver
//! ([`crate::run::driver`]), which owns the recorder and the checkpoint. [`replay`]
//! rebuilds a recorded best policy and reruns it.

pub mod algorithm;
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

use thiserror::Error;

pub use config::{Algo, AlgoConfig};
pub use settings::{ConfigError, RawSettings};

use crate::envs::EnvError;
use crate::policy::PolicyError;
use crate::run::record::RecordReadError;
use crate::run::recorder::RecordError;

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
    Checkpoint(#[from] crate::run::checkpoint_file::CheckpointError),
    /// A stop was requested (SIGTERM, SIGINT): the run saved its checkpoint, when
    /// checkpoints are on, and its record says `running`.
    #[error("{} stopped by {}; {}", record.display(), crate::run::stop::signal_name(*signal), match checkpoint {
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
    let record = crate::run::record::RunRecord::read(path)?;
    replay::replay_record(&record, path)
}
