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
pub(crate) use crate::algos::es::{Adam, centred_ranks};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use serde_json::{Map, json};

use crate::algos::RunError;
use crate::algos::algorithm::{Algorithm, Outcome};
use crate::algos::es::antithetic_step;
use crate::algos::es::es_step_settings;
use crate::algos::es::perturbation::{EsRollout, perturbation};
use crate::algos::es::search::{
    BestEpisode, EsSearch, Perturbed, best_params_file, count_episode, es_algorithm_methods,
};
use crate::algos::settings::{
    Check, ConfigError, RawSettings, algo_settings, hidden_activation_setting,
};
use crate::envs::Family;
use crate::policy::{MlpShape, glorot_init, mutate_into};
use crate::run::RunSpec;
use crate::run::checkpoint_file::RngState;
use crate::run::driver::Run;
use crate::run::recorder::Recorder;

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

/// An ES run's own part of a checkpoint, between two waves: the mean, Adam's moments,
/// the generation's directions and the returns evaluated so far, and the seed stream.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OpenAiEsState {
    theta: Vec<f32>,
    adam: Adam,
    seeds: Vec<u32>,
    returns: Vec<f64>,
    rng: RngState,
    /// The best perturbed episode; `episode` is its index in its generation.
    best: Option<BestEpisode>,
    generations: u64,
    nan_returns: u64,
}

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

    es_algorithm_methods!();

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
        let Run { recorder, points } = run;
        let es = EsSearch::new(spec, cfg.hidden_activation, cfg.pairs, cfg.sigma)?;
        let mut state = match resume {
            Some(saved) => saved,
            None => OpenAiEsState::first(spec.seed, cfg, &es.shape)?,
        };
        recorder.mark_search_start();
        loop {
            let whole = es.perturbations(
                recorder,
                points,
                &mut state,
                |s| Perturbed { theta: &s.theta, seeds: &s.seeds, done: s.returns.len() },
                |w, theta, m| w.evaluate(&es.shape, theta, Some(m)),
                |recorder, state, j, r: EsRollout| {
                    let (theta, seeds) = (&state.theta, &state.seeds);
                    count_episode(
                        recorder,
                        &mut state.best,
                        &r,
                        state.generations,
                        j as u64,
                        || {
                            let mut params = vec![0.0f32; es.np];
                            mutate_into(
                                &es.shape,
                                theta,
                                perturbation(seeds, es.sigma, j),
                                &mut params,
                            )?;
                            Ok(params)
                        },
                    )?;
                    if r.ret.is_nan() {
                        state.nan_returns += 1;
                    }
                    state.returns.push(r.ret);
                    Ok(())
                },
            )?;
            if !whole {
                break;
            }
            update(&mut state, cfg, &es.shape);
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
}

impl OpenAiEsState {
    /// The start: init and directions from one stream of the run seed.
    fn first(seed: u32, cfg: &OpenAiEsConfig, shape: &MlpShape) -> Result<Self, RunError> {
        let np = shape.num_params();
        let mut rng = ChaCha8Rng::seed_from_u64(0x6f70_656e_6169_6573 ^ u64::from(seed));
        let mut theta = vec![0.0f32; np];
        glorot_init(shape, rng.random::<u32>(), &mut theta)?;
        let seeds = (0..cfg.pairs).map(|_| rng.random::<u32>()).collect();
        Ok(OpenAiEsState {
            theta,
            adam: Adam::new(np, cfg.learning_rate),
            seeds,
            returns: Vec::with_capacity(2 * cfg.pairs),
            rng: RngState::of(&rng),
            best: None,
            generations: 0,
            nan_returns: 0,
        })
    }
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
    let best_policy = best_params_file(recorder, &state.best)?;
    let mut extra = Map::new();
    extra.insert("generations".into(), json!(state.generations));
    extra.insert("adam_steps".into(), json!(state.adam.steps()));
    extra.insert("nan_returns".into(), json!(state.nan_returns));
    let norm: f64 = state.theta.iter().map(|&t| f64::from(t) * f64::from(t)).sum::<f64>().sqrt();
    extra.insert("final_mean_norm".into(), json!(norm));
    Ok(Outcome { best_policy, extra })
}
