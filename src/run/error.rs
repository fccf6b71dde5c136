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
    /// The env failed (model, parameters, stepping).
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The policy could not be built or evaluated.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The run's files could not be written.
    #[error(transparent)]
    Record(#[from] RecordWriteError),
    /// A run record could not be read.
    #[error(transparent)]
    ReadRecord(#[from] RecordReadError),
    /// An invalid setting.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The worker thread pool could not start.
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool {
        /// The thread count asked for.
        threads: usize,
        /// What went wrong.
        message: String,
    },
    /// A step budget of zero.
    #[error("the step budget must be at least 1 env step (got {0})")]
    ZeroBudget(u64),
    /// The algorithm needs a behaviour characteristic the task does not declare.
    #[error("--algo {algo} needs a behaviour characteristic, and task {env} declares none")]
    NoBehaviour {
        /// The task's name.
        env: String,
        /// The algorithm's name.
        algo: &'static str,
    },
    /// A horizon of zero steps.
    #[error("the horizon must be at least 1 step (got 0)")]
    ZeroHorizon,
    /// The record at `path` could not be replayed.
    #[error("cannot replay {path}: {message}")]
    Replay {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A worker task panicked (its message).
    #[error("a worker task panicked: {0}")]
    WorkerPanicked(String),
    /// The checkpoint could not be written or encoded.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A stop was requested (SIGTERM, SIGINT): the run saved its checkpoint, when
    /// checkpoints are on, and its record says `running`.
    #[error("{} stopped by {}; {}", record.display(), crate::stop::signal_name(*signal), match checkpoint {
        Some(c) => format!("checkpoint {} resumes it", c.display()),
        None => "checkpoints are off, a resume starts it from zero".to_string(),
    })]
    /// The run was stopped by a signal at a safe point; `checkpoint` resumes it, if any.
    Stopped {
        /// The signal's number.
        signal: i32,
        /// The run's record.
        record: PathBuf,
        /// The checkpoint that resumes the run, if one was written.
        checkpoint: Option<PathBuf>,
    },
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
