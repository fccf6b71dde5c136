//! OpenAI-ES (`--algo openai-es`; Salimans et al. 2017, "Evolution Strategies as a
//! Scalable Alternative to Reinforcement Learning"; docs/algorithms.md §8), as the
//! authors' `evolution-strategies-starter` computes it.
//!
//! A generation: `pairs` directions eps_i, each a window of the shared noise table
//! (`policy::noise`, the one Deep GA and MCTSPO draw from), and two episodes per
//! direction, of theta + sigma eps_i and theta - sigma eps_i (antithetic sampling),
//! one episode per perturbation. The 2n returns become centred ranks in [-0.5, 0.5]
//! ([`centred_ranks`]); the estimate is g = sum_i (R+_i - R-_i) eps_i / (2n), and Adam
//! ([`Adam`]) steps theta along -g + weight_decay theta (the starter's `l2coeff`). Its
//! defaults are the starter's: sigma 0.02, Adam step size 0.01, l2coeff 0.005.
//!
//! Episodes run in waves on the run's pool, recorded in index order; a generation whose
//! episodes the budget does not cover ends the run without an update. The best return is
//! the best perturbed episode (the harness's best-so-far, as for the other algorithms);
//! its parameters go to `trial-<k>.params.bin`, which `replay` reruns.

// Where the ES family's shared parts were found before they moved to `algos::es`.
pub use crate::algos::es::{Adam, MAX_PAIRS, centred_ranks, perturbation};

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Map, json};

use crate::algos::algorithm::{Algorithm, Identity, Outcome, horizon_when_nominal};
use crate::algos::bench_error::BenchError;
use crate::algos::es::antithetic_step;
use crate::algos::es::es_step_settings;
use crate::algos::es::perturbation::{EsRollout, PerturbationWorker, perturbation};
use crate::algos::parallel::{Workers, items_certain_to_run};
use crate::algos::params_file::write_best_params;
use crate::algos::settings::{
    Check, ConfigError, RawSettings, algo_settings, hidden_activation_setting,
};
use crate::algos::{ReplayOutcome, RunError};
use crate::envs::{EnvConfig, Family};
use crate::policy::{MlpShape, glorot_init, mutate_into};
use crate::rollout::EpisodeRunner;
use crate::run::RunSpec;
use crate::run::checkpoint_file::RngState;
use crate::run::driver::Run;
use crate::run::record::RunRecord;
use crate::run::recorder::{Count, Recorder};

algo_settings! {
    /// OpenAI-ES (`--algo openai-es`).
    pub struct OpenAiEsConfig for "openai-es" {
        sigma: f64 = |_| 0.02, flag "sigma", label Label::Grid("sigma"), check Check::Positive,
            default_help "0.02 (the starter's noise_stdev)", help "ES perturbation standard deviation sigma.";
        shared es_step_settings;
        shared hidden_activation_setting;
    }
}

impl OpenAiEsConfig {
    fn check_together(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// The best perturbed episode so far and its parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BestPerturbation {
    generation: u64,
    episode: u64,
    params: Vec<f32>,
}

/// An ES run's own part of a checkpoint, between two waves: the mean, Adam's moments,
/// the generation's directions and the returns evaluated so far, and the seed stream.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OpenAiEsState {
    theta: Vec<f32>,
    adam: Adam,
    seeds: Vec<u32>,
    returns: Vec<f64>,
    rng: RngState,
    best: Option<BestPerturbation>,
    generations: u64,
    nan_returns: u64,
}

/// Episodes per wave and thread: the waves are where a checkpoint can be taken (they
/// never change a result: episodes reach the recorder in index order).
const WAVE_PER_THREAD: usize = 16;

/// OpenAI-ES in the registry.
pub struct OpenAiEsAlgorithm;

impl OpenAiEsState {
    fn check_restored(&self, np: usize, pairs: usize) -> Result<(), String> {
        if self.theta.len() != np || self.best.as_ref().is_some_and(|b| b.params.len() != np) {
            return Err(format!(
                "a mean of {} parameters where the policy has {np}",
                self.theta.len()
            ));
        }
        self.adam.check_dim(np)?;
        if self.seeds.len() != pairs || self.returns.len() > 2 * pairs {
            return Err(format!(
                "{} directions and {} returns for {pairs} pairs",
                self.seeds.len(),
                self.returns.len()
            ));
        }
        Ok(())
    }
}

impl Algorithm for OpenAiEsAlgorithm {
    const NAME: &'static str = "openai-es";
    const DISPLAY_NAME: &'static str = "OpenAI-ES";
    const COLOUR: (u8, u8, u8) = (230, 140, 0);
    type Settings = OpenAiEsConfig;
    type State = OpenAiEsState;

    /// Charged like Deep GA: one episode per perturbation, a full horizon each under
    /// `nominal`.
    fn charge(count: Count, horizon: u64) -> Option<u64> {
        horizon_when_nominal(count, horizon)
    }

    fn identity() -> Identity {
        Identity::shared_noise_table()
    }

    /// sigma in {0.02 (the starter's), 0.1}.
    fn table1_grid(_: Family) -> Vec<RawSettings> {
        ["0.02", "0.1"].map(|s| RawSettings::from_pairs(&[("sigma", s)])).to_vec()
    }

    fn quick_grid(_: Family) -> Vec<RawSettings> {
        vec![RawSettings::new()]
    }

    fn check_resume(
        spec: &RunSpec,
        cfg: &OpenAiEsConfig,
        state: &OpenAiEsState,
    ) -> Result<(), String> {
        let (obs, act) = (spec.env.spec.obs_dim, spec.env.spec.act_dim);
        let shape = MlpShape::paper(obs, act, cfg.hidden_activation).map_err(|e| e.to_string())?;
        state.check_restored(shape.num_params(), cfg.pairs)
    }

    fn search(
        spec: &RunSpec,
        cfg: &OpenAiEsConfig,
        run: &mut Run<'_>,
        resume: Option<OpenAiEsState>,
    ) -> Result<Outcome, RunError> {
        search(spec, cfg, run, resume)
    }

    fn replay(
        record: &RunRecord,
        cfg: &OpenAiEsConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<ReplayOutcome, RunError> {
        crate::algos::replay::replay_params_file(record, env, path, cfg.hidden_activation)
    }

    fn best_actor(
        record: &RunRecord,
        cfg: &OpenAiEsConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
        crate::algos::replay::params_file_actor(record, env, path, cfg.hidden_activation)
    }

    fn bench(env: &EnvConfig, seconds: f64, emit: &mut dyn FnMut(&str)) -> Result<(), BenchError> {
        emit(&crate::algos::run_algorithm::bench_by_running::<Self>(env, seconds)?);
        Ok(())
    }
}

fn search(
    spec: &RunSpec,
    cfg: &OpenAiEsConfig,
    run: &mut Run<'_>,
    resume: Option<OpenAiEsState>,
) -> Result<Outcome, RunError> {
    let Run { recorder, points } = run;
    let probe = EpisodeRunner::new(&spec.env)?;
    let shape = MlpShape::paper(probe.obs_dim(), probe.act_dim(), cfg.hidden_activation)?;
    drop(probe);
    crate::policy::warm_up();
    let workers = Workers::for_current_pool(|| PerturbationWorker::new(&spec.env, &shape))?;
    let np = shape.num_params();
    let episodes = 2 * cfg.pairs;
    let sigma = cfg.sigma as f32;
    let mut state = match resume {
        Some(saved) => saved,
        None => {
            // Init and directions: one stream of the run seed.
            let mut rng = ChaCha8Rng::seed_from_u64(0x6f70_656e_6169_6573 ^ u64::from(spec.seed));
            let mut theta = vec![0.0f32; np];
            glorot_init(&shape, rng.random::<u32>(), &mut theta)?;
            let seeds = (0..cfg.pairs).map(|_| rng.random::<u32>()).collect();
            OpenAiEsState {
                theta,
                adam: Adam::new(np, cfg.learning_rate),
                seeds,
                returns: Vec::with_capacity(episodes),
                rng: RngState::of(&rng),
                best: None,
                generations: 0,
                nan_returns: 0,
            }
        }
    };
    let wave_cap = WAVE_PER_THREAD * rayon::current_num_threads().max(1);
    let max_steps = spec.env.horizon() as u64;
    recorder.mark_search_start();
    'generations: loop {
        while state.returns.len() < episodes {
            points.reach(recorder, || state.clone())?;
            let start = state.returns.len();
            let n = items_certain_to_run(recorder.remaining(), max_steps, episodes - start)
                .min(wave_cap);
            if n == 0 {
                break 'generations;
            }
            let (theta, seeds) = (&state.theta, &state.seeds);
            let wave: Vec<Result<EsRollout, RunError>> = (start..start + n)
                .into_par_iter()
                .map(|j| {
                    workers.with(|w| w.evaluate(&shape, theta, Some(perturbation(seeds, sigma, j))))
                })
                .collect();
            for (j, r) in (start..).zip(wave) {
                let r = r?;
                if let Some(cut) = r.cut {
                    recorder.note_cut(cut);
                }
                if recorder.episode(r.steps, r.ret, r.reached_goal) {
                    let mut params = vec![0.0f32; np];
                    mutate_into(
                        &shape,
                        &state.theta,
                        perturbation(&state.seeds, sigma, j),
                        &mut params,
                    )?;
                    state.best = Some(BestPerturbation {
                        generation: state.generations,
                        episode: j as u64,
                        params,
                    });
                }
                if r.ret.is_nan() {
                    state.nan_returns += 1;
                }
                state.returns.push(r.ret);
            }
        }
        update(&mut state, cfg, &shape);
        state.generations += 1;
        recorder.progress().on_message(&format!(
            "best {:.4}  generation {}",
            recorder.best_return(),
            state.generations
        ));
        if recorder.exhausted() {
            break;
        }
        let mut rng = state.rng.restore();
        state.seeds = (0..cfg.pairs).map(|_| rng.random::<u32>()).collect();
        state.rng = RngState::of(&rng);
        state.returns.clear();
    }
    finish(recorder, state)
}

/// The generation's update: centred ranks of the 2n returns, the antithetic estimate,
/// weight decay, one Adam step on the mean.
fn update(state: &mut OpenAiEsState, cfg: &OpenAiEsConfig, shape: &MlpShape) {
    let ranks = centred_ranks(&state.returns);
    let np = shape.num_params();
    antithetic_step(&mut state.theta, &mut state.adam, &state.seeds, &ranks, cfg.weight_decay, np);
}

/// The best perturbation's side file and the record's counters.
fn finish(recorder: &Recorder<'_>, state: OpenAiEsState) -> Result<Outcome, RunError> {
    let best_policy = match &state.best {
        Some(best) => {
            Some(write_best_params(recorder, &best.params, best.generation, best.episode)?)
        }
        None => None,
    };
    let mut extra = Map::new();
    extra.insert("generations".into(), json!(state.generations));
    extra.insert("adam_steps".into(), json!(state.adam.steps()));
    extra.insert("nan_returns".into(), json!(state.nan_returns));
    let norm: f64 = state.theta.iter().map(|&t| f64::from(t) * f64::from(t)).sum::<f64>().sqrt();
    extra.insert("final_mean_norm".into(), json!(norm));
    Ok(Outcome { best_policy, extra })
}
