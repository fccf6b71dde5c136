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

use serde_json::{Map, Value, json};

pub mod bench;
pub(crate) mod config;
pub mod conjugate_gradient;
pub(crate) mod gae;
pub(crate) mod learner;
pub(crate) mod linear_baseline;
pub mod lockstep;
pub(crate) mod noise;
pub(crate) mod replay;
pub mod surrogate;
pub mod trpo_step;

use super::ReplayOutcome;
use super::algorithm::{Algorithm, Identity, Outcome};
use super::params_file::write_best_params;
use super::settings::RawSettings;
use crate::algos::bench_error::BenchError;
use crate::envs::{Env, EnvConfig, EnvError, Family};
use crate::policy::gaussian_mlp::GaussianMlp;
use crate::run::RunError;
use crate::run::RunSpec;
use crate::run::checkpoint_file::Checkpointer;
use crate::run::driver::{Run, drive};
use crate::run::recorder::{Count, Progress, Recorder, RunInfo, RunRecord, RunSummary};
pub(crate) use config::TrpoConfig;
pub(crate) use learner::{IterationStats, Trpo, TrpoState};
pub use noise::{action_noise, forward_kernel, noise_json};
pub use replay::{MeanPolicy, mean_policy_actor, replay_params, replay_with_env};

/// Builds one env for one worker (the registry's `EnvConfig::build`, or a test task).
pub type EnvFactory<'a> = &'a (dyn Fn() -> Result<Box<dyn Env>, EnvError> + Sync);

/// Where sampled episodes are counted: the run's [`Recorder`], or a bench counter.
pub(crate) trait EpisodeSink {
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

/// A finished run: the recorder's summary and every iteration's statistics.
#[derive(Clone, Debug)]
pub struct TrpoRun {
    /// The recorder's summary.
    pub summary: RunSummary,
    /// Each iteration's statistics.
    pub iterations: Vec<IterationStats>,
}

/// Where a run writes: the output directory, and its checkpoint file.
pub struct RunOutput<'a> {
    /// The output directory.
    pub dir: &'a Path,
    /// Writes the checkpoint at safe points.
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
    let mut trpo = Trpo::new(make_env, horizon, cfg, rec.info().setup.seed)?;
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
