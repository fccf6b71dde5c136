//! What a run needs of the algorithm it runs. The algorithms sit above this layer
//! (docs/design.md §1): they implement [`RunnableAlgorithm`] for their checked settings
//! (`algos::AlgoConfig`, and one algorithm's typed settings through
//! `algos::run_algorithm::Configured`), and the run layer calls it without naming one.

use serde_json::{Map, Value};

use super::RunError;
use super::RunSpec;
use super::recorder::{Count, Progress, RunSummary};
use crate::envs::Family;

/// One algorithm with its settings, as the run layer sees it: the record's identity
/// fields and the search behind them.
pub trait RunnableAlgorithm: Sync {
    /// The record's `algo` and the run directory's prefix (`deep-ga`).
    fn name(&self) -> &'static str;
    /// The config label on a task of this family, without the run's `_count` suffix.
    fn label(&self, family: Family) -> String;
    /// The settings part of the record's `config` object (the spec adds the task's).
    fn settings_json(&self) -> Map<String, Value>;
    /// What one episode is charged under `count` (`None`: the steps that ran).
    fn charge(&self, count: Count, horizon: u64) -> Option<u64>;
    /// Runs the search to `spec`'s budget inside the pool [`super::run`] installed.
    fn search_run(&self, spec: &RunSpec, progress: &dyn Progress) -> Result<RunSummary, RunError>;
}
