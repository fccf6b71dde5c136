//! `mctspo run` of one registered algorithm: its identity, checkpoint and resume check
//! handed to the run layer's [`drive`], which owns the skeleton around the search; and
//! [`Configured`], one algorithm's typed settings as the run layer sees them; and
//! [`bench_by_running`], the `bench` line of an algorithm timed by whole runs.

use std::marker::PhantomData;

use serde_json::{Map, Value};

use super::algorithm::Algorithm;
use super::bench_error::BenchError;
use super::settings::{AlgoSettings, RawSettings};
use crate::envs::{EnvConfig, Family};
use crate::run::driver::drive;
use crate::run::recorder::{Count, Progress, RunSummary};
use crate::run::{RunError, RunSpec, RunnableAlgorithm};

/// Algorithm `A` with its checked settings, as the run layer asks for it.
pub(crate) struct Configured<'a, A: Algorithm> {
    settings: &'a A::Settings,
    // `fn() -> A`: the marker is Sync whatever `A` is; no `A` is held.
    algorithm: PhantomData<fn() -> A>,
}

impl<'a, A: Algorithm> Configured<'a, A> {
    pub(crate) fn new(settings: &'a A::Settings) -> Self {
        Configured { settings, algorithm: PhantomData }
    }
}

impl<A: Algorithm> RunnableAlgorithm for Configured<'_, A> {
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
pub(crate) fn run_algorithm<A: Algorithm>(
    spec: &RunSpec,
    settings: &A::Settings,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    let id = A::identity();
    let algo = Configured::<A>::new(settings);
    let checkpoints = spec.checkpointer(&algo, &id.noise, &id.forward_kernel)?;
    let info = spec.run_info(&algo, id);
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

/// A `bench` line for an algorithm without a measurement of its own: whole runs at its
/// default settings on one thread, the budget doubled until a run lasts `seconds`;
/// `steps_per_s` is charged env steps per second of the last run.
pub(crate) fn bench_by_running<A: Algorithm>(
    env: &EnvConfig,
    seconds: f64,
) -> Result<String, BenchError> {
    let run_err = |e: RunError| BenchError::Run(e.to_string());
    let settings = A::Settings::from_settings(env.spec.family, &RawSettings::new())
        .map_err(|e| run_err(e.into()))?;
    let algo = Configured::<A>::new(&settings);
    let out = std::env::temp_dir().join(format!("mctspo-bench-{}-{}", A::NAME, std::process::id()));
    // The noise table is built once per process: not part of the measurement.
    crate::policy::warm_up();
    let mut budget = 20 * env.horizon() as u64;
    loop {
        let spec = RunSpec::for_bench(env, budget, &out);
        let t0 = std::time::Instant::now();
        // `run::run` runs it on a pool of `spec.threads` = 1.
        let summary =
            crate::run::run(&spec, &algo, &crate::run::recorder::NoProgress).map_err(run_err)?;
        let wall = t0.elapsed().as_secs_f64();
        if wall >= seconds || budget >= 1 << 40 {
            let _ = std::fs::remove_dir_all(&out);
            return Ok(format!(
                "bench={} env={} steps_per_s={:.0} episodes={} budget={}",
                A::NAME,
                env.label(),
                summary.env_steps as f64 / wall,
                summary.episodes,
                budget
            ));
        }
        budget *= 2;
    }
}
