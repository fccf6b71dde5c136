//! TRPO (`--algo trpo`), rllab/garage style with the paper's settings.
//!
//! One iteration: sample a batch with the Gaussian MLP; compute returns and GAE
//! advantages with the linear baseline fitted on the previous batch, standardise them,
//! refit the baseline on this batch; then one natural-gradient step with a KL line search
//! ([`trpo_step`]).
//!
//! Sampling: episodes 0, 1, 2, ... of a batch are ordered by index; episode i runs iff the
//! env steps of the episodes before it are below min(batch, remaining budget). Episodes
//! run in waves: with `u` steps counted, the next ceil((limit - u) / horizon) episodes are
//! certain to run whatever their lengths, so exactly those start (batch / horizon envs at
//! first: 10 at horizon 100 and batch 1000). A wave's episodes are stepped in lockstep
//! ([`lockstep`]), one batched forward pass per step, in contiguous groups, one group per
//! worker thread. Episode i of iteration k draws its action noise from its own stream,
//! ChaCha8 keyed by (run seed, k, i), and a row's mean does not depend on its group, so a
//! batch is the same for any thread count, and results reach the recorder in index order.
//!
//! The best return is the best sampled (noisy) episode, as in the paper. Its policy
//! parameters go to `trial-<k>.params.bin` and the record's `best_policy` names the file,
//! the iteration and the episode index, so `replay` re-samples that exact episode.

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde_json::{Map, Value, json};

pub mod bench;
pub mod config;
pub mod conjugate_gradient;
pub mod gae;
pub mod linear_baseline;
pub mod lockstep;
pub mod surrogate;
pub mod trpo_step;

use super::ReplayOutcome;
use super::algorithm::{Algorithm, Identity, Outcome};
use super::params_file::{params_from_bytes, write_best_params};
use super::settings::RawSettings;
use crate::algos::bench_error::BenchError;
use crate::envs::{Env, EnvConfig, EnvError, Family};
use crate::policy::gaussian_mlp::{GaussianActor, GaussianMlp, SAMPLER_MIN_ROWS};
use crate::policy::{batched_kernel, single_step_kernel};
use crate::rollout::{Episode, EpisodeRunner};
use crate::run::RunError;
use crate::run::RunSpec;
use crate::run::checkpoint_file::Checkpointer;
use crate::run::driver::{Run, drive};
use crate::run::recorder::{BestPolicy, Count, Progress, Recorder, RunInfo, RunRecord, RunSummary};
pub use config::TrpoConfig;
use gae::{discount_cumsum, gae_advantages, standardize};
use linear_baseline::LinearBaseline;
use lockstep::GroupCost;
use surrogate::SurrogateBatch;
use trpo_step::{StepOutcome, trpo_step};

/// Builds one env for one worker (the registry's `EnvConfig::build`, or a test task).
pub type EnvFactory<'a> = &'a (dyn Fn() -> Result<Box<dyn Env>, EnvError> + Sync);

/// Where sampled episodes are counted: the run's [`Recorder`], or a bench counter.
pub trait EpisodeSink {
    /// Env steps left in the budget.
    fn remaining(&self) -> u64;
    /// Counts one episode (`reached_goal`: it ended on the task's goal); true when it is
    /// a new best.
    fn episode(&mut self, steps: u64, ret: f64, reached_goal: bool) -> bool;
    fn note_cut(&mut self, cut: crate::rollout::Cut);
}

impl EpisodeSink for Recorder<'_> {
    fn remaining(&self) -> u64 {
        Recorder::remaining(self)
    }
    fn episode(&mut self, steps: u64, ret: f64, reached_goal: bool) -> bool {
        Recorder::episode(self, steps, ret, reached_goal)
    }
    fn note_cut(&mut self, cut: crate::rollout::Cut) {
        Recorder::note_cut(self, cut)
    }
}

/// The action-noise stream of episode `episode` of iteration `iteration`.
pub fn action_noise(seed: u32, iteration: u64, episode: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(b"trpo-act");
    key[8..12].copy_from_slice(&seed.to_le_bytes());
    key[12..20].copy_from_slice(&iteration.to_le_bytes());
    key[20..28].copy_from_slice(&episode.to_le_bytes());
    ChaCha8Rng::from_seed(key)
}

/// The record's `noise`: the identity of the action-noise streams and of the init.
pub fn noise_json() -> Value {
    json!({
        "kind": "trpo-action-noise",
        "generator": "ChaCha8Rng (rand_chacha 0.10)",
        "key": "b\"trpo-act\" ++ seed u32 LE ++ iteration u64 LE ++ episode u64 LE ++ 4 zero bytes",
        "normal": "rand_distr 0.6 StandardNormal (f64), act_dim draws per step",
        "init": "ChaCha8Rng key b\"trpo-ini\" ++ seed u32 LE ++ zeros; Glorot-uniform, zero biases, log-std 0",
    })
}

/// The record's `forward_kernel`: every policy pass is f32 through the crate's kernels
/// (the single-row kernel for products with a side of 5 or less, sgemm otherwise, whose
/// SIMD path follows the CPU); the sampler pads its row groups to at least
/// [`SAMPLER_MIN_ROWS`] rows, so replay (one episode alone) gives the sampled bits on the
/// same machine.
pub fn forward_kernel() -> String {
    format!(
        "single={} batched={} sampler=lockstep-f32-min-rows-{}",
        single_step_kernel(),
        batched_kernel(),
        SAMPLER_MIN_ROWS
    )
}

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
    pub sampling_s: f64,
    /// Seconds in env.step while sampling: per wave, the mean over its parallel groups
    /// (so about the wall time the steps took).
    pub env_step_s: f64,
    /// Multiply-adds of the policy's matrix products in this iteration: the sampler's rows
    /// and the update's passes.
    pub policy_macs: u64,
    /// Baseline predictions, advantages and the baseline fit.
    pub baseline_s: f64,
}

/// The best sampled episode so far and the parameters that sampled it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BestEpisode {
    pub iteration: u64,
    pub episode: u64,
    pub ret: f64,
    pub params: Vec<f32>,
}

/// The TRPO learner: policy, baseline, per-worker envs and episode buffers.
pub struct Trpo<'f> {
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
}

fn widen(p: &[f32]) -> Vec<f64> {
    p.iter().map(|&v| f64::from(v)).collect()
}

impl<'f> Trpo<'f> {
    pub fn new(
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
        })
    }

    pub fn net(&self) -> &GaussianMlp {
        &self.net
    }
    /// The current policy parameters (network, then log-std).
    pub fn params(&self) -> &[f32] {
        &self.params
    }
    /// The next iteration's index.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }
    pub fn best(&self) -> Option<&BestEpisode> {
        self.best.as_ref()
    }
    /// Updates whose line search found no acceptable step.
    pub fn rejected_updates(&self) -> u64 {
        self.rejected
    }
    /// Of the rejected updates, those whose batch had a non-finite loss or gradient.
    pub fn non_finite_updates(&self) -> u64 {
        self.non_finite
    }
    /// The episodes of the last batch (buffers beyond it are stale).
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// What a checkpoint saves: parameters, baseline, iteration, best episode and the
    /// count of rejected updates. (The action noise needs no state: each episode's
    /// stream is keyed by seed, iteration and episode.)
    pub fn saved_state(&self) -> TrpoState {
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
    pub fn restore(&mut self, saved: TrpoState) {
        self.params = saved.params;
        self.baseline = saved.baseline;
        self.iteration = saved.iteration;
        self.best = saved.best;
        self.rejected = saved.rejected;
        self.non_finite = saved.non_finite;
    }

    /// Samples one batch, then updates the policy (unless the budget is spent).
    pub fn iterate(&mut self, sink: &mut dyn EpisodeSink) -> Result<IterationStats, RunError> {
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
    /// and what sampling cost.
    fn sample(&mut self, sink: &mut dyn EpisodeSink) -> Result<(usize, GroupCost), RunError> {
        let limit = (self.cfg.batch as u64).min(sink.remaining());
        let (net, envs, make_env, params) = (&self.net, &self.envs, self.make_env, &self.params);
        let (horizon, seed, it) = (self.horizon, self.seed, self.iteration);
        let threads = rayon::current_num_threads().max(1);
        let (mut used, mut n) = (0u64, 0usize);
        let mut total = GroupCost::default();
        while used < limit {
            let wave = (limit - used).div_ceil(horizon as u64) as usize;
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
                    let noise = (0..eps.len())
                        .map(|j| action_noise(seed, it, (first + j) as u64))
                        .collect();
                    let r = lockstep::run_group(&mut mine, horizon, net, params, noise, eps);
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
            n += wave;
        }
        Ok((n, total))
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
    pub fn check_restored(&self, n_params: usize, obs_dim: usize) -> Result<(), String> {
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

/// A finished run: the recorder's summary and every iteration's statistics.
#[derive(Clone, Debug)]
pub struct TrpoRun {
    pub summary: RunSummary,
    pub iterations: Vec<IterationStats>,
}

/// Where a run writes: the output directory, and its checkpoint file.
pub struct RunOutput<'a> {
    pub dir: &'a Path,
    pub checkpoints: Checkpointer,
}

/// Runs TRPO on the envs `make_env` builds until `info.budget` env steps are counted,
/// writing the curve, the record and the best policy's side file under `output.dir`.
/// `extra` adds keys to the record.
pub fn run_with_env(
    make_env: EnvFactory,
    horizon: usize,
    cfg: &TrpoConfig,
    info: RunInfo,
    output: RunOutput<'_>,
    progress: &dyn Progress,
    extra: Map<String, Value>,
) -> Result<TrpoRun, RunError> {
    let RunOutput { dir: out, checkpoints: ck } = output;
    let mut iterations = Vec::new();
    let probe = make_env()?;
    let (obs, act) = (probe.obs_dim(), probe.act_dim());
    drop(probe);
    let check =
        |state: &TrpoState| state.check_restored(GaussianMlp::trpo(obs, act).n_params(), obs);
    let summary = drive::<TrpoState, _>(info, out, ck, progress, extra, &check, |run, resume| {
        let (outcome, its) = search(make_env, horizon, cfg, run, resume)?;
        iterations = its;
        Ok(outcome)
    })?;
    Ok(TrpoRun { summary, iterations })
}

/// The TRPO loop: one iteration between two safe points; then the best episode's
/// parameters go to the side file the record names.
fn search(
    make_env: EnvFactory,
    horizon: usize,
    cfg: &TrpoConfig,
    run: &mut Run<'_>,
    resume: Option<TrpoState>,
) -> Result<(Outcome, Vec<IterationStats>), RunError> {
    let Run { recorder: rec, points } = run;
    let mut trpo = Trpo::new(make_env, horizon, cfg, rec.info().seed)?;
    if let Some(saved) = resume {
        trpo.restore(saved);
    }
    rec.mark_search_start();
    let mut iterations = Vec::new();
    while !rec.exhausted() {
        points.reach(rec, || trpo.saved_state())?;
        iterations.push(trpo.iterate(rec)?);
    }
    let best_policy = match trpo.best() {
        Some(best) => Some(write_best_params(rec, &best.params, best.iteration, best.episode)?),
        None => None,
    };
    let log_std: Vec<f64> =
        trpo.net().log_std(trpo.params()).iter().map(|&v| f64::from(v)).collect();
    let mut extra = Map::new();
    extra.insert("iterations".into(), json!(trpo.iteration()));
    extra.insert("rejected_updates".into(), json!(trpo.rejected_updates()));
    extra.insert("non_finite_updates".into(), json!(trpo.non_finite_updates()));
    extra.insert("final_log_std".into(), json!(log_std));
    Ok((Outcome { best_policy, extra }, iterations))
}

/// TRPO in the registry (docs/algorithms.md §5).
pub struct TrpoAlgorithm;

impl Algorithm for TrpoAlgorithm {
    const NAME: &'static str = "trpo";
    const DISPLAY_NAME: &'static str = "TRPO";
    const COLOUR: (u8, u8, u8) = (0, 0, 255);
    type Settings = TrpoConfig;
    type State = TrpoState;

    /// A batch is a number of env steps: TRPO is charged the steps that ran under
    /// either count.
    fn charge(_: Count, _: u64) -> Option<u64> {
        None
    }

    fn identity() -> Identity {
        Identity { noise: noise_json(), forward_kernel: forward_kernel() }
    }

    /// The paper's max KL {0.1, 1.0}.
    fn table1_grid(_: Family) -> Vec<RawSettings> {
        ["0.1", "1.0"].map(|kl| RawSettings::from_pairs(&[("max-kl", kl)])).to_vec()
    }

    fn quick_grid(_: Family) -> Vec<RawSettings> {
        vec![RawSettings::from_pairs(&[("max-kl", "0.1")])]
    }

    /// The registry's env, inside the pool `run::run` installed.
    fn check_resume(spec: &RunSpec, _: &TrpoConfig, state: &TrpoState) -> Result<(), String> {
        let (obs, act) = (spec.env.spec.obs_dim, spec.env.spec.act_dim);
        state.check_restored(GaussianMlp::trpo(obs, act).n_params(), obs)
    }

    fn search(
        spec: &RunSpec,
        cfg: &TrpoConfig,
        run: &mut Run<'_>,
        resume: Option<TrpoState>,
    ) -> Result<Outcome, RunError> {
        let env = &spec.env;
        let make_env = || env.build();
        let (mut outcome, _) = search(&make_env, env.horizon(), cfg, run, resume)?;
        // Kept for readers of older records; the same absolute path as `config.model`.
        if let Some(m) = &env.model {
            outcome.extra.insert("env_model".into(), json!(m.display().to_string()));
        }
        Ok(outcome)
    }

    fn replay(
        record: &RunRecord,
        _: &TrpoConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<ReplayOutcome, RunError> {
        replay_with_env(path, record, &|| env.build(), env.horizon())
    }

    fn best_actor(
        record: &RunRecord,
        _: &TrpoConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
        mean_policy_actor(record, env, path)
    }

    fn bench(env: &EnvConfig, seconds: f64, emit: &mut dyn FnMut(&str)) -> Result<(), BenchError> {
        let line =
            bench::run(Some(env.name()), seconds).map_err(|e| BenchError::Run(e.to_string()))?;
        emit(&line);
        Ok(())
    }
}

/// The mean (noise-free) action of a TRPO record's best parameters: the Gaussian
/// policy's deterministic part, which owns its parameters.
pub struct MeanPolicy {
    net: GaussianMlp,
    params: Vec<f32>,
}

impl crate::rollout::Actor for MeanPolicy {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        GaussianActor::new(&self.net, &self.params, None).act(obs, action);
    }
}

/// A TRPO record's best policy as its mean action (the sampled episode that scored the
/// record's best return drew noise on top of it; `replay` re-samples that one).
pub fn mean_policy_actor(
    record: &RunRecord,
    env: &EnvConfig,
    path: &Path,
) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
    let err = |m: String| RunError::Replay { path: path.to_path_buf(), message: m };
    let Some(BestPolicy::ParamsFile { params_file, .. }) = &record.best_policy else {
        return Err(err(format!("best_policy {:?} names no params_file", record.best_policy)));
    };
    let side = super::replay::side_file(path, params_file)?;
    let bytes = std::fs::read(&side).map_err(|e| err(format!("{}: {e}", side.display())))?;
    let net = GaussianMlp::trpo(env.spec.obs_dim, env.spec.act_dim);
    if bytes.len() != 4 * net.n_params() {
        return Err(err(format!(
            "{} holds {} bytes; the policy needs {}",
            side.display(),
            bytes.len(),
            4 * net.n_params()
        )));
    }
    let params = params_from_bytes(&bytes);
    Ok(Box::new(MeanPolicy { net, params }))
}

/// `mctspo replay` of a TRPO record on the envs `make_env` builds: the side file the
/// record names, beside it.
pub fn replay_with_env(
    path: &Path,
    record: &RunRecord,
    make_env: EnvFactory,
    horizon: usize,
) -> Result<ReplayOutcome, RunError> {
    let err = |m: String| RunError::Replay { path: path.to_path_buf(), message: m };
    match &record.best_policy {
        Some(BestPolicy::ParamsFile { params_file, iteration, episode }) => {
            let side = super::replay::side_file(path, params_file)?;
            replay_params(path, record, &side, *iteration, *episode, make_env, horizon)
        }
        other => Err(err(format!("best_policy {other:?} names no params_file"))),
    }
}

/// Re-samples the record's best episode (its parameters from the side file `side`, its
/// noise stream from (seed, iteration, episode)) on the envs `make_env` builds, and runs
/// the mean policy once.
pub fn replay_params(
    path: &Path,
    record: &RunRecord,
    side: &Path,
    iteration: u64,
    episode: u64,
    make_env: EnvFactory,
    horizon: usize,
) -> Result<ReplayOutcome, RunError> {
    let err = |m: String| RunError::Replay { path: path.to_path_buf(), message: m };
    if record.noise != noise_json() {
        return Err(err(format!(
            "the record's noise stream {} is not this build's {}",
            record.noise,
            noise_json()
        )));
    }
    let seed = record.seed;
    let recorded =
        record.best_return.ok_or_else(|| err("the record has no best_return".to_string()))?;
    let bytes = std::fs::read(side).map_err(|e| err(format!("{}: {e}", side.display())))?;
    let env = make_env()?;
    let net = GaussianMlp::trpo(env.obs_dim(), env.act_dim());
    if bytes.len() != 4 * net.n_params() {
        return Err(err(format!(
            "{} holds {} bytes; a {}->{} Gaussian MLP needs {} ({} f32)",
            side.display(),
            bytes.len(),
            net.obs_dim(),
            net.act_dim(),
            4 * net.n_params(),
            net.n_params()
        )));
    }
    let params = params_from_bytes(&bytes);
    let mut runner = EpisodeRunner::from_env(env, horizon);
    let mut ep = Episode::default();
    let noise = action_noise(seed, iteration, episode);
    runner.run(&mut GaussianActor::new(&net, &params, Some(noise)), &mut ep)?;
    let ret = ep.ret;
    runner.run(&mut GaussianActor::new(&net, &params, None), &mut ep)?;
    Ok(ReplayOutcome {
        ret,
        recorded,
        mean_policy_return: Some(ep.ret),
        forward_kernel: forward_kernel(),
        recorded_kernel: record.forward_kernel.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn first_draws(mut r: ChaCha8Rng) -> [u64; 4] {
        [r.random(), r.random(), r.random(), r.random()]
    }

    #[test]
    fn each_episode_has_its_own_reproducible_noise_stream() {
        let base = first_draws(action_noise(3, 10, 4));
        assert_eq!(base, first_draws(action_noise(3, 10, 4)));
        for other in [action_noise(4, 10, 4), action_noise(3, 11, 4), action_noise(3, 10, 5)] {
            assert_ne!(base, first_draws(other));
        }
    }
}
