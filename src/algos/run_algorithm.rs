//! `mctspo run` of one registered algorithm: its identity, checkpoint and resume check
//! handed to the run layer's [`drive`], which owns the skeleton around the search.

use serde_json::Map;

use super::algorithm::Algorithm;
use crate::run::driver::drive;
use crate::run::recorder::{Progress, RunSummary};
use crate::run::{RunError, RunSpec};

/// `mctspo run` of algorithm `A`, inside the pool [`crate::run::run`] installed.
pub fn run_algorithm<A: Algorithm>(
    spec: &RunSpec,
    settings: &A::Settings,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    let id = A::identity();
    let checkpoints = spec.checkpointer(&id.noise, &id.forward_kernel)?;
    let info = spec.run_info(id.noise, id.forward_kernel);
    let check = |state: &A::State| A::check_resume(spec, settings, state);
    drive::<A::State, _>(
        info,
        &spec.out,
        checkpoints,
        progress,
        Map::new(),
        &check,
        |run, resume| A::search(spec, settings, run, resume),
    )
}
