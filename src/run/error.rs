//! Why a run (or a replay) stopped: the one error the run layer and every layer above it
//! pass on.

use std::path::PathBuf;

use thiserror::Error;

use super::checkpoint_file::CheckpointError;
use super::config_error::ConfigError;
use super::record::RecordReadError;
use super::recorder::RecordWriteError;
use crate::envs::EnvError;
use crate::policy::PolicyError;

/// Why a run (or a replay) stopped. Each source keeps its own variant, so a caller can
/// tell a policy error from an engine error from an I/O error.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error(transparent)]
    Record(#[from] RecordWriteError),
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
    Checkpoint(#[from] CheckpointError),
    /// A stop was requested (SIGTERM, SIGINT): the run saved its checkpoint, when
    /// checkpoints are on, and its record says `running`.
    #[error("{} stopped by {}; {}", record.display(), crate::stop::signal_name(*signal), match checkpoint {
        Some(c) => format!("checkpoint {} resumes it", c.display()),
        None => "checkpoints are off, a resume starts it from zero".to_string(),
    })]
    Stopped { signal: i32, record: PathBuf, checkpoint: Option<PathBuf> },
}

impl RunError {
    /// The error for a caught panic, with its message when it has one.
    pub(crate) fn from_panic(payload: &(dyn std::any::Any + Send)) -> RunError {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".to_string());
        RunError::WorkerPanicked(message)
    }
}
