//! The search loop the ES family shares: the setup (policy shape, one perturbation worker
//! per thread, the sizes of a generation and a wave), a generation's perturbation episodes
//! in waves with a safe point before each, the best episode and its side file. What an
//! algorithm keeps is its state, how it weights an episode and what it does between
//! generations.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::perturbation::{EsRollout, PerturbationWorker, perturbation};
use crate::algos::parallel::{Workers, items_certain_to_run};
use crate::algos::params_file::write_best_params;
use crate::policy::{Activation, MlpShape, Mutation};
use crate::rollout::EpisodeRunner;
use crate::run::RunError;
use crate::run::RunSpec;
use crate::run::driver::SafePoints;
use crate::run::recorder::{BestPolicy, Recorder};

/// Episodes per wave and thread: the waves are where a checkpoint can be taken (they
/// never change a result: episodes reach the recorder in index order).
const WAVE_PER_THREAD: usize = 16;

/// What stays fixed through an ES run.
pub(crate) struct EsSearch {
    pub(crate) shape: MlpShape,
    pub(crate) workers: Workers<PerturbationWorker>,
    /// The policy's parameter count.
    pub(crate) np: usize,
    /// Episodes a generation: two per antithetic pair.
    pub(crate) episodes: usize,
    pub(crate) sigma: f32,
    /// The most steps one episode may take.
    pub(crate) horizon: u64,
    /// The most episodes in one wave.
    pub(crate) wave_cap: usize,
}

/// The generation in progress as [`EsSearch::perturbations`] reads it from a state: the
/// mean its perturbations move, their directions, and how many episodes are done.
pub(crate) struct Perturbed<'s> {
    pub(crate) theta: &'s [f32],
    pub(crate) seeds: &'s [u32],
    pub(crate) done: usize,
}

impl EsSearch {
    /// The workers and sizes of a run of `pairs` antithetic pairs a generation.
    pub(crate) fn new(
        spec: &RunSpec,
        activation: Activation,
        pairs: usize,
        sigma: f64,
    ) -> Result<Self, RunError> {
        let probe = EpisodeRunner::new(&spec.env)?;
        let shape = MlpShape::paper(probe.obs_dim(), probe.act_dim(), activation)?;
        drop(probe);
        crate::policy::warm_up();
        let workers = Workers::for_current_pool(|| PerturbationWorker::new(&spec.env, &shape))?;
        Ok(EsSearch {
            np: shape.num_params(),
            shape,
            workers,
            episodes: 2 * pairs,
            sigma: sigma as f32,
            horizon: spec.env.horizon() as u64,
            wave_cap: WAVE_PER_THREAD * rayon::current_num_threads().max(1),
        })
    }

    /// Runs the episodes of the generation in `state` not yet done, in waves of those
    /// certain to run under the budget, a safe point (saving `state`) before each wave.
    /// Episode `j` is `evaluate` of its perturbation on a worker; `record` takes each
    /// one's result in index order. False when the budget ended before the last episode.
    pub(crate) fn perturbations<S, R>(
        &self,
        recorder: &mut Recorder<'_>,
        points: &mut SafePoints,
        state: &mut S,
        generation: impl for<'s> Fn(&'s S) -> Perturbed<'s>,
        evaluate: impl Fn(&mut PerturbationWorker, &[f32], Mutation) -> Result<R, RunError> + Sync,
        mut record: impl FnMut(&mut Recorder<'_>, &mut S, usize, R) -> Result<(), RunError>,
    ) -> Result<bool, RunError>
    where
        S: Clone + Serialize,
        R: Send,
    {
        while generation(state).done < self.episodes {
            points.reach(recorder, || state.clone())?;
            let Perturbed { theta, seeds, done: start } = generation(state);
            let n = items_certain_to_run(recorder.remaining(), self.horizon, self.episodes - start)
                .min(self.wave_cap);
            if n == 0 {
                return Ok(false);
            }
            let wave: Vec<Result<R, RunError>> = (start..start + n)
                .into_par_iter()
                .map(|j| {
                    self.workers.with(|w| evaluate(w, theta, perturbation(seeds, self.sigma, j)))
                })
                .collect();
            for (j, r) in (start..).zip(wave) {
                record(recorder, state, j, r?)?;
            }
        }
        Ok(true)
    }
}

/// The best episode so far and its parameters: `episode` numbers it inside its
/// generation (each algorithm says how).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct BestEpisode {
    pub(crate) generation: u64,
    pub(crate) episode: u64,
    pub(crate) params: Vec<f32>,
}

/// Counts one episode; a new best keeps `params()` as the best policy.
pub(crate) fn count_episode(
    recorder: &mut Recorder<'_>,
    best: &mut Option<BestEpisode>,
    r: &EsRollout,
    generation: u64,
    episode: u64,
    params: impl FnOnce() -> Result<Vec<f32>, RunError>,
) -> Result<(), RunError> {
    if let Some(cut) = r.cut {
        recorder.note_cut(cut);
    }
    if recorder.episode(r.steps, r.ret, r.reached_goal) {
        *best = Some(BestEpisode { generation, episode, params: params()? });
    }
    Ok(())
}

/// The best episode's parameters written to the run's side file, if there was one.
pub(crate) fn best_params_file(
    recorder: &Recorder<'_>,
    best: &Option<BestEpisode>,
) -> Result<Option<BestPolicy>, RunError> {
    best.as_ref()
        .map(|best| write_best_params(recorder, &best.params, best.generation, best.episode))
        .transpose()
}

/// The [`Algorithm`](crate::algos::algorithm::Algorithm) methods the ES family shares,
/// inside its `impl`: each episode charged like Deep GA's (a full horizon under
/// `nominal`), the shared noise table's identity, the best policy from the params side
/// file, and a bench that times a run.
macro_rules! es_algorithm_methods {
    () => {
        fn charge(count: $crate::run::recorder::Count, horizon: u64) -> Option<u64> {
            $crate::algos::algorithm::horizon_when_nominal(count, horizon)
        }

        fn identity() -> $crate::algos::algorithm::Identity {
            $crate::algos::algorithm::Identity::shared_noise_table()
        }

        fn replay(
            record: &$crate::run::record::RunRecord,
            cfg: &Self::Settings,
            env: &$crate::envs::EnvConfig,
            path: &std::path::Path,
        ) -> Result<$crate::algos::ReplayOutcome, $crate::run::RunError> {
            $crate::algos::replay::replay_params_file(record, env, path, cfg.hidden_activation)
        }

        fn best_actor(
            record: &$crate::run::record::RunRecord,
            cfg: &Self::Settings,
            env: &$crate::envs::EnvConfig,
            path: &std::path::Path,
        ) -> Result<Box<dyn $crate::rollout::Actor + Send>, $crate::run::RunError> {
            $crate::algos::replay::params_file_actor(record, env, path, cfg.hidden_activation)
        }

        fn bench(
            env: &$crate::envs::EnvConfig,
            seconds: f64,
            emit: &mut dyn FnMut(&str),
        ) -> Result<(), $crate::algos::bench_error::BenchError> {
            emit(&$crate::algos::run_algorithm::bench_by_running::<Self>(env, seconds)?);
            Ok(())
        }
    };
}
pub(crate) use es_algorithm_methods;
