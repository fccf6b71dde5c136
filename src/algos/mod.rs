//! Policy search algorithms, one folder each, listed in [`registry`]; the
//! contract they implement is [`algorithm::Algorithm`] (docs/extending.md).
//!
//! [`crate::run::run`] is the one entry point the CLI and the sweep call: it builds the
//! run's thread pool and hands over to the algorithm through the driver
//! (`crate::run::driver`), which owns the recorder and the checkpoint. [`replay`]
//! rebuilds a recorded best policy and reruns it.

pub mod algorithm;
pub(crate) mod bench_error;
pub mod best_policy;
pub mod config;
pub mod deep_ga;
pub(crate) mod es;
pub mod mctspo;
pub(crate) mod novelty_search;
pub(crate) mod openai_es;
pub mod parallel;
pub(crate) mod params_file;
pub mod registry;
pub(crate) mod replay;
pub(crate) mod run_algorithm;
pub mod safe_mutation;
pub mod settings;
pub mod trpo;

use std::path::Path;

pub use config::{Algo, AlgoConfig};
pub use settings::{ConfigError, RawSettings};

// Where the callers of the algorithms found it before it moved down to the run layer.
pub use crate::run::RunError;

/// What `mctspo replay` found.
#[derive(Clone, Debug)]
pub struct ReplayOutcome {
    /// The rerun's return, to compare with the record's `best_return`.
    pub ret: f64,
    /// The record's `best_return`.
    pub recorded: f64,
    /// TRPO: the return of the mean (noise-free) policy.
    pub mean_policy_return: Option<f64>,
    /// The forward kernel the replay ran and the one the record states: replay is exact
    /// only where they agree (another CPU's SIMD path, or another release's arithmetic,
    /// gives other floats).
    pub forward_kernel: String,
    /// The forward kernel the record states.
    pub recorded_kernel: String,
    /// The rerun best episode itself: its observations, the actions the task received
    /// (widened to f64 they step it again to the same return: `mctspo video`) and its
    /// rewards.
    pub episode: crate::rollout::Episode,
}

/// Rebuilds the best policy of the run record at `path` and reruns it. Only a complete
/// record replays, and its side file must sit beside it.
pub fn replay(path: &Path) -> Result<ReplayOutcome, RunError> {
    let record = crate::run::record::RunRecord::read(path)?;
    best_policy::replay_record(&record, path)
}
