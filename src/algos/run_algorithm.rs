//! `mctspo run` of one registered algorithm: its identity, checkpoint and resume check
//! handed to the run layer's [`drive`], which owns the skeleton around the search; and
//! [`Configured`], one algorithm's typed settings as the run layer sees them.

use std::marker::PhantomData;

use serde_json::{Map, Value};

use super::algorithm::Algorithm;
use super::settings::AlgoSettings;
use crate::envs::Family;
use crate::run::driver::drive;
use crate::run::recorder::{Count, Progress, RunSummary};
use crate::run::{RunError, RunSpec, RunnableAlgorithm};

/// Algorithm `A` with its checked settings, as the run layer asks for it.
pub struct Configured<'a, A: Algorithm> {
    settings: &'a A::Settings,
    // `fn() -> A`: the marker is Sync whatever `A` is; no `A` is held.
    algorithm: PhantomData<fn() -> A>,
}

impl<'a, A: Algorithm> Configured<'a, A> {
    pub fn new(settings: &'a A::Settings) -> Self {
        Configured { settings, algorithm: PhantomData }
    }
}

impl<A: Algorithm> RunnableAlgorithm for Configured<'_, A>
where
    A::Settings: Sync,
{
    fn name(&self) -> &'static str {
        A::NAME
    }

    fn label(&self, family: Family) -> String {
        self.settings.label_parts(family).join("_")
    }

    fn settings_json(&self) -> Map<String, Value> {
        A::config_json(self.settings)
    }

    fn charge(&self, count: Count, horizon: u64) -> Option<u64> {
        A::charge(count, horizon)
    }

    fn search_run(&self, spec: &RunSpec, progress: &dyn Progress) -> Result<RunSummary, RunError> {
        run_algorithm::<A>(spec, self.settings, progress)
    }
}

/// `mctspo run` of algorithm `A`, inside the pool [`crate::run::run`] installed.
pub fn run_algorithm<A: Algorithm>(
    spec: &RunSpec,
    settings: &A::Settings,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError>
where
    A::Settings: Sync,
{
    let id = A::identity();
    let algo = Configured::<A>::new(settings);
    let checkpoints = spec.checkpointer(&algo, &id.noise, &id.forward_kernel)?;
    let info = spec.run_info(&algo, id.noise, id.forward_kernel);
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
