//! The TRPO learner: the Gaussian MLP, its baseline and one iteration (sample a batch,
//! advantages, one natural-gradient step), and the state a checkpoint saves.

use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use super::config::TrpoConfig;
use super::gae::{discount_cumsum, gae_advantages, standardize};
use super::linear_baseline::LinearBaseline;
use super::lockstep::GroupCost;
use super::noise::action_noise;
use super::surrogate::SurrogateBatch;
use super::trpo_step::{StepOutcome, trpo_step};
use super::{EnvFactory, EpisodeSink};
use crate::algos::parallel::items_certain_to_run;
use crate::envs::{Env, EnvError};
use crate::policy::gaussian_mlp::GaussianMlp;
use crate::rollout::Episode;
use crate::run::RunError;

/// What one iteration did.
#[derive(Clone, Debug, PartialEq)]
pub struct IterationStats {
    pub iteration: u64,
    pub episodes: usize,
    pub env_steps: u64,
    /// Mean undiscounted return of the batch's (noisy) episodes.
    pub mean_return: f64,
    /// The update; None when the budget ran out with this batch (no update is needed).
    pub step: Option<StepOutcome>,
    pub(crate) sampling_s: f64,
    /// Seconds in env.step while sampling: per wave, the mean over its parallel groups
    /// (so about the wall time the steps took).
    pub(crate) env_step_s: f64,
    /// Multiply-adds of the policy's matrix products in this iteration: the sampler's rows
    /// and the update's passes.
    pub(crate) policy_macs: u64,
    /// Baseline predictions, advantages and the baseline fit.
    pub(crate) baseline_s: f64,
}

/// The best sampled episode so far and the parameters that sampled it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct BestEpisode {
    pub(crate) iteration: u64,
    pub(crate) episode: u64,
    pub(crate) ret: f64,
    pub(crate) params: Vec<f32>,
}

/// The TRPO learner: policy, baseline, per-worker envs and episode buffers.
pub(crate) struct Trpo<'f> {
    cfg: TrpoConfig,
    net: GaussianMlp,
    params: Vec<f32>,
    seed: u32,
    iteration: u64,
    baseline: LinearBaseline,
    make_env: EnvFactory<'f>,
    horizon: usize,
    /// Idle envs; a lockstep group takes (or builds) one per episode.
    envs: Mutex<Vec<Box<dyn Env>>>,
    episodes: Vec<Episode>,
    best: Option<BestEpisode>,
    rejected: u64,
    non_finite: u64,
    /// A batch of this many episodes instead of `cfg.batch` env steps (MCTSPO's gradient
    /// rollout, whose episodes are charged as MCTSPO's own).
    batch_episodes: Option<usize>,
}

fn widen(p: &[f32]) -> Vec<f64> {
    p.iter().map(|&v| f64::from(v)).collect()
}

impl<'f> Trpo<'f> {
    pub(crate) fn new(
        make_env: EnvFactory<'f>,
        horizon: usize,
        cfg: &TrpoConfig,
        seed: u32,
    ) -> Result<Self, RunError> {
        if horizon == 0 {
            return Err(RunError::ZeroHorizon);
        }
        let env = make_env()?;
        let net = GaussianMlp::trpo(env.obs_dim(), env.act_dim());
        Ok(Trpo {
            cfg: cfg.clone(),
            params: net.init(seed),
            baseline: LinearBaseline::new(net.obs_dim()),
            net,
            seed,
            iteration: 0,
            make_env,
            horizon,
            envs: Mutex::new(vec![env]),
            episodes: Vec::new(),
            best: None,
            rejected: 0,
            non_finite: 0,
            batch_episodes: None,
        })
    }

    /// A learner of `net` for MCTSPO's gradient rollouts (docs/algorithms.md §2.9): each
    /// batch is `episodes` episodes; [`Trpo::start_from`] sets the point each rollout
    /// starts at.
    pub(crate) fn for_rollouts(
        make_env: EnvFactory<'f>,
        horizon: usize,
        cfg: &TrpoConfig,
        seed: u32,
        net: GaussianMlp,
        episodes: usize,
    ) -> Result<Self, RunError> {
        let mut t = Self::new(make_env, horizon, cfg, seed)?;
        debug_assert_eq!((net.obs_dim(), net.act_dim()), (t.net.obs_dim(), t.net.act_dim()));
        t.params = vec![0.0; net.n_params()];
        t.baseline = LinearBaseline::new(net.obs_dim());
        t.net = net;
        t.batch_episodes = Some(episodes);
        Ok(t)
    }

    /// A fresh learner at `mean` (the mean network's parameters) with log-std 0, as TRPO
    /// starts, and a zero baseline; its iterations are numbered from `iteration` (which
    /// keys their action noise). Counters go on.
    pub(crate) fn start_from(&mut self, mean: &[f32], iteration: u64) {
        let at = self.net.log_std_offset();
        self.params[..at].copy_from_slice(mean);
        self.params[at..].fill(0.0);
        self.baseline = LinearBaseline::new(self.net.obs_dim());
        self.iteration = iteration;
        self.best = None;
    }

    /// The best episode since [`Trpo::start_from`], taken out.
    pub(crate) fn take_best(&mut self) -> Option<BestEpisode> {
        self.best.take()
    }

    pub(crate) fn net(&self) -> &GaussianMlp {
        &self.net
    }
    /// The current policy parameters (network, then log-std).
    pub(crate) fn params(&self) -> &[f32] {
        &self.params
    }
    /// The next iteration's index.
    pub(crate) fn iteration(&self) -> u64 {
        self.iteration
    }
    pub(crate) fn best(&self) -> Option<&BestEpisode> {
        self.best.as_ref()
    }
    /// Updates whose line search found no acceptable step.
    pub(crate) fn rejected_updates(&self) -> u64 {
        self.rejected
    }
    /// Of the rejected updates, those whose batch had a non-finite loss or gradient.
    pub(crate) fn non_finite_updates(&self) -> u64 {
        self.non_finite
    }

    /// What a checkpoint saves: parameters, baseline, iteration, best episode and the
    /// count of rejected updates. (The action noise needs no state: each episode's
    /// stream is keyed by seed, iteration and episode.)
    pub(crate) fn saved_state(&self) -> TrpoState {
        TrpoState {
            params: self.params.clone(),
            baseline: self.baseline.clone(),
            iteration: self.iteration,
            best: self.best.clone(),
            rejected: self.rejected,
            non_finite: self.non_finite,
        }
    }

    /// Goes on from a saved state of a run of the same settings.
    pub(crate) fn restore(&mut self, saved: TrpoState) {
        self.params = saved.params;
        self.baseline = saved.baseline;
        self.iteration = saved.iteration;
        self.best = saved.best;
        self.rejected = saved.rejected;
        self.non_finite = saved.non_finite;
    }

    /// Samples one batch, then updates the policy (unless the budget is spent).
    pub(crate) fn iterate(
        &mut self,
        sink: &mut dyn EpisodeSink,
    ) -> Result<IterationStats, RunError> {
        let t0 = Instant::now();
        let (n, cost) = self.sample(sink)?;
        let sampling_s = t0.elapsed().as_secs_f64();
        let mut policy_macs = cost.policy_rows * self.net.macs_per_row() as u64;
        let eps = &self.episodes[..n];
        let env_steps = eps.iter().map(|e| e.len() as u64).sum();
        let mean_return =
            if n == 0 { f64::NAN } else { eps.iter().map(|e| e.ret).sum::<f64>() / n as f64 };
        let (step, baseline_s) = if n > 0 && sink.remaining() > 0 {
            let (s, b) = self.update(n);
            policy_macs += s.policy_macs;
            if !s.accepted {
                self.rejected += 1;
            }
            if s.non_finite {
                self.non_finite += 1;
            }
            (Some(s), b)
        } else {
            (None, 0.0)
        };
        let stats = IterationStats {
            iteration: self.iteration,
            episodes: n,
            env_steps,
            mean_return,
            step,
            sampling_s,
            env_step_s: cost.env_step_s,
            policy_macs,
            baseline_s,
        };
        self.iteration += 1;
        Ok(stats)
    }

    /// Runs the batch's episodes in waves and counts them in index order; returns how many
    /// and what sampling cost. A batch of a fixed number of episodes (MCTSPO's gradient
    /// rollout) is one wave: those of them the budget is certain to cover.
    fn sample(&mut self, sink: &mut dyn EpisodeSink) -> Result<(usize, GroupCost), RunError> {
        let mut total = GroupCost::default();
        if let Some(episodes) = self.batch_episodes {
            let wave = items_certain_to_run(sink.remaining(), self.horizon as u64, episodes);
            if wave > 0 {
                self.run_wave(sink, 0, wave, &mut total)?;
            }
            return Ok((wave, total));
        }
        let limit = (self.cfg.batch as u64).min(sink.remaining());
        let (mut used, mut n) = (0u64, 0usize);
        while used < limit {
            let wave = (limit - used).div_ceil(self.horizon as u64) as usize;
            used += self.run_wave(sink, n, wave, &mut total)?;
            n += wave;
        }
        Ok((n, total))
    }

    /// Runs episodes `n..n + wave` of the batch in lockstep groups, one per thread, and
    /// counts them in index order; adds their cost to `total` and returns their env steps.
    fn run_wave(
        &mut self,
        sink: &mut dyn EpisodeSink,
        n: usize,
        wave: usize,
        total: &mut GroupCost,
    ) -> Result<u64, RunError> {
        let (net, envs, make_env, params) = (&self.net, &self.envs, self.make_env, &self.params);
        let (horizon, seed, it) = (self.horizon, self.seed, self.iteration);
        let threads = rayon::current_num_threads().max(1);
        if self.episodes.len() < n + wave {
            self.episodes.resize_with(n + wave, Episode::default);
        }
        let group = wave.div_ceil(threads.min(wave));
        let results: Vec<Result<GroupCost, EnvError>> = self.episodes[n..n + wave]
            .par_chunks_mut(group)
            .enumerate()
            .map(|(g, eps)| {
                let first = n + g * group;
                let mut mine = {
                    let mut idle = envs.lock().unwrap_or_else(|e| e.into_inner());
                    let take = idle.len().min(eps.len());
                    let at = idle.len() - take;
                    idle.split_off(at)
                };
                while mine.len() < eps.len() {
                    mine.push(make_env()?);
                }
                let noise =
                    (0..eps.len()).map(|j| action_noise(seed, it, (first + j) as u64)).collect();
                let r = super::lockstep::run_group(&mut mine, horizon, net, params, noise, eps);
                envs.lock().unwrap_or_else(|e| e.into_inner()).extend(mine);
                r
            })
            .collect();
        let groups = results.len() as f64;
        for r in results {
            let c = r?;
            total.env_step_s += c.env_step_s / groups;
            total.policy_rows += c.policy_rows;
        }
        let mut used = 0;
        for j in n..n + wave {
            let ep = &self.episodes[j];
            if let Some(cut) = ep.cut {
                sink.note_cut(cut);
            }
            if sink.episode(ep.len() as u64, ep.ret, ep.reached_goal) {
                self.best = Some(BestEpisode {
                    iteration: it,
                    episode: j as u64,
                    ret: ep.ret,
                    params: self.params.clone(),
                });
            }
            used += ep.len() as u64;
        }
        Ok(used)
    }

    /// Advantages, baseline fit and one TRPO step on the first `n` episodes.
    fn update(&mut self, n: usize) -> (StepOutcome, f64) {
        let t0 = Instant::now();
        let (gamma, lambda) = (self.cfg.discount, self.cfg.gae_lambda);
        let eps = &self.episodes[..n];
        let total: usize = eps.iter().map(Episode::len).sum();
        let mut adv = Vec::with_capacity(total);
        let mut returns = Vec::with_capacity(total);
        let (mut b, mut tmp) = (Vec::new(), Vec::new());
        for ep in eps {
            self.baseline.predict(ep, &mut b);
            tmp.clear();
            tmp.resize(ep.len(), 0.0);
            gae_advantages(&ep.rewards, &b, gamma, lambda, &mut tmp);
            adv.extend_from_slice(&tmp);
            discount_cumsum(&ep.rewards, gamma, &mut tmp);
            returns.extend_from_slice(&tmp);
        }
        standardize(&mut adv);
        self.baseline.fit(eps, &returns);
        let baseline_s = t0.elapsed().as_secs_f64();

        let t1 = Instant::now();
        let mut obs = Vec::with_capacity(total * self.net.obs_dim());
        let mut actions = Vec::with_capacity(total * self.net.act_dim());
        for ep in eps {
            obs.extend_from_slice(&ep.obs);
            actions.extend_from_slice(&ep.actions);
        }
        let theta_old = widen(&self.params);
        let mut batch = SurrogateBatch::new(&self.net, &theta_old, &obs, &actions, &adv);
        let build_s = t1.elapsed().as_secs_f64();
        let mut step = trpo_step(&mut batch, &mut self.params, self.cfg.max_kl, self.cfg.cg_iters);
        step.cg_s += build_s;
        (step, baseline_s)
    }
}

/// The learner's part of a TRPO checkpoint.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TrpoState {
    params: Vec<f32>,
    baseline: LinearBaseline,
    iteration: u64,
    best: Option<BestEpisode>,
    rejected: u64,
    non_finite: u64,
}

impl TrpoState {
    /// Whether a learner of `n_params` parameters over `obs_dim` observations can go on
    /// from this state: the parameters', the best episode's and the baseline's sizes.
    pub(crate) fn check_restored(&self, n_params: usize, obs_dim: usize) -> Result<(), String> {
        if self.params.len() != n_params
            || self.best.as_ref().is_some_and(|b| b.params.len() != n_params)
        {
            return Err(format!(
                "{} parameters where the policy has {n_params}",
                self.params.len()
            ));
        }
        self.baseline.check_restored(obs_dim)
    }
}
