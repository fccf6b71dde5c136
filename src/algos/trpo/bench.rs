//! `mctspo bench --what trpo`: where a TRPO iteration's time goes, as fractions of the
//! iteration's wall time: sampling the batch, the baseline (advantages and fit), the
//! natural gradient (forward at theta_old, gradient, CG and step size) and the line search.
//! The rest (batch assembly, bookkeeping) is what the four shares leave.
//!
//! Throughput: `steps_per_s` (env steps over the iterations' wall time); `policy_gflops`,
//! 2 x the policy's multiply-adds (counted from the layer sizes: the sampler's rows and
//! every pass of the update) over the iterations' time minus their env.step time;
//! `batched_gflops`, the same mean network's batched forward over 100 rows on one thread,
//! measured in this process; and `gemm_efficiency` = policy_gflops / batched_gflops (the
//! iterations use every thread of the pool, `threads`, so it may exceed 1).
//!
//! The floor: the same iterations again on one thread, with the FLOPs an iteration must
//! do counted by pass (`gflop_sampling`: the sampler's per-step forwards; `gflop_build`:
//! the forward at theta_old and the mean's sensitivities; `gflop_gradient`; `gflop_fisher`:
//! CG's Fisher-vector products and the step size's; `gflop_line_search`: the candidates'
//! forward passes), all per iteration. `floor_s` is their sum at `batched_gflops`, the
//! time an iteration would take if every product ran at the batched rate;
//! `one_thread_s` the iteration's time on one thread without its env steps, and
//! `floor_share` = floor_s / one_thread_s (1 would be at the floor).

use std::hint::black_box;
use std::time::Instant;

use super::config::TrpoConfig;
use super::surrogate::PassMacs;
use super::{EnvFactory, EpisodeSink, Trpo};
use crate::algos::settings::RawSettings;
use crate::envs::EnvConfig;
use crate::policy::gaussian_mlp::GaussianMlp;
use crate::policy::{Workspace, forward_batched};
use crate::run::RunError;
use crate::timing::{BATCH_ROWS, time_per_call};

/// The env `bench --what trpo` uses without `--env`.
pub(crate) const DEFAULT_ENV: &str = "acrobot";

/// Summed phase times over the measured iterations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrpoTimes {
    /// Iterations measured.
    pub iterations: usize,
    /// Env steps sampled.
    pub env_steps: u64,
    pub(crate) sampling_s: f64,
    pub(crate) baseline_s: f64,
    pub(crate) cg_s: f64,
    pub(crate) linesearch_s: f64,
    pub(crate) total_s: f64,
    /// env.step seconds (about wall time: the mean over each wave's parallel groups).
    pub(crate) env_step_s: f64,
    /// Policy multiply-adds.
    pub policy_macs: u64,
    /// Line-search candidates tried.
    pub tries: u64,
    /// Fisher-vector products taken (CG's and the step size's).
    pub fisher_products: u64,
    /// The sampler's multiply-adds (per-step forwards).
    pub(crate) sampling_macs: u64,
    /// The updates' multiply-adds, by pass.
    pub(crate) pass_macs: PassMacs,
}

impl TrpoTimes {
    fn share(&self, x: f64) -> f64 {
        if self.total_s > 0.0 { x / self.total_s } else { 0.0 }
    }
    /// Sampling's share of the total time.
    pub fn sampling_share(&self) -> f64 {
        self.share(self.sampling_s)
    }
    /// The baseline fit's share of the total time.
    pub fn baseline_share(&self) -> f64 {
        self.share(self.baseline_s)
    }
    /// Conjugate gradient's share of the total time.
    pub fn cg_share(&self) -> f64 {
        self.share(self.cg_s)
    }
    /// The line search's share of the total time.
    pub fn linesearch_share(&self) -> f64 {
        self.share(self.linesearch_s)
    }
    pub(crate) fn steps_per_s(&self) -> f64 {
        if self.total_s > 0.0 { self.env_steps as f64 / self.total_s } else { 0.0 }
    }
    /// 2 x multiply-adds over the time not spent in env.step, in GFLOP/s.
    pub(crate) fn policy_gflops(&self) -> f64 {
        let t = self.total_s - self.env_step_s;
        if t > 0.0 { 2.0 * self.policy_macs as f64 / t / 1e9 } else { 0.0 }
    }
}

/// Counts steps without a budget.
struct Unbounded(u64);

impl EpisodeSink for Unbounded {
    fn remaining(&self) -> u64 {
        u64::MAX
    }
    fn episode(&mut self, steps: u64, _ret: f64, _reached_goal: bool) -> bool {
        self.0 += steps;
        false
    }
    fn note_cut(&mut self, _cut: crate::rollout::Cut) {}
}

/// Runs TRPO iterations (at least one) until `seconds` have passed, on the current
/// rayon pool.
pub fn measure(
    make_env: EnvFactory,
    horizon: usize,
    cfg: &TrpoConfig,
    seconds: f64,
) -> Result<TrpoTimes, RunError> {
    let mut trpo = Trpo::new(make_env, horizon, cfg, 0)?;
    let mut sink = Unbounded(0);
    let mut t = TrpoTimes::default();
    let start = Instant::now();
    loop {
        let t0 = Instant::now();
        let s = trpo.iterate(&mut sink)?;
        t.total_s += t0.elapsed().as_secs_f64();
        t.iterations += 1;
        t.sampling_s += s.sampling_s;
        t.baseline_s += s.baseline_s;
        t.env_step_s += s.env_step_s;
        t.policy_macs += s.policy_macs;
        t.sampling_macs += s.policy_macs - s.step.as_ref().map_or(0, |step| step.policy_macs);
        if let Some(step) = &s.step {
            t.pass_macs += step.pass_macs;
            t.cg_s += step.cg_s;
            t.linesearch_s += step.linesearch_s;
            t.tries += step.tries as u64;
            t.fisher_products += step.cg_products as u64 + 1;
        }
        if start.elapsed().as_secs_f64() >= seconds {
            break;
        }
    }
    t.env_steps = sink.0;
    Ok(t)
}

/// The bench line for `env` (default [`DEFAULT_ENV`]) with TRPO's defaults for its family.
pub(crate) fn run(env: Option<&str>, seconds: f64) -> Result<String, RunError> {
    let name = env.unwrap_or(DEFAULT_ENV);
    let env = EnvConfig::new(name, &[], None)?;
    let cfg = TrpoConfig::from_settings(env.spec.family, &RawSettings::new())?;
    let make_env = || env.build();
    let t = measure(&make_env, env.horizon(), &cfg, seconds)?;
    let net = GaussianMlp::trpo(env.spec.obs_dim, env.spec.act_dim);
    let batched = batched_gflops(&net, (seconds / 4.0).max(0.2))?;
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| RunError::ThreadPool { threads: 1, message: e.to_string() })?;
    let t1 = one_thread.install(|| measure(&make_env, env.horizon(), &cfg, seconds))?;
    Ok(format!("{} {}", line(name, &t, batched), floor_fields(&t1, batched)))
}

/// The one-thread iterations `t1` against the floor of their FLOPs at `batched_gflops`.
pub(crate) fn floor_fields(t1: &TrpoTimes, batched_gflops: f64) -> String {
    let per_iter = |macs: u64| 2.0 * macs as f64 / t1.iterations.max(1) as f64 / 1e9;
    let p = t1.pass_macs;
    let gflop = per_iter(t1.sampling_macs + p.total());
    let floor_s = if batched_gflops > 0.0 { gflop / batched_gflops } else { 0.0 };
    let one_thread_s = (t1.total_s - t1.env_step_s) / t1.iterations.max(1) as f64;
    format!(
        "gflop_sampling={:.4} gflop_build={:.4} gflop_gradient={:.4} gflop_fisher={:.4} \
         gflop_line_search={:.4} floor_s={:.5} one_thread_s={:.5} floor_share={:.3}",
        per_iter(t1.sampling_macs),
        per_iter(p.build),
        per_iter(p.gradient),
        per_iter(p.fisher),
        per_iter(p.line_search),
        floor_s,
        one_thread_s,
        if one_thread_s > 0.0 { floor_s / one_thread_s } else { 0.0 },
    )
}

/// GFLOP/s of the mean network's batched forward over [`BATCH_ROWS`] rows on this thread.
pub(crate) fn batched_gflops(net: &GaussianMlp, seconds: f64) -> Result<f64, RunError> {
    let shape = net.mean_shape();
    let params = net.init(1);
    let params = &params[..net.log_std_offset()];
    let obs: Vec<f32> =
        (0..BATCH_ROWS * net.obs_dim()).map(|i| ((i * 37 % 19) as f32 - 9.0) * 0.1).collect();
    let mut y = vec![0.0f32; BATCH_ROWS * net.act_dim()];
    let mut ws = Workspace::new();
    let mut failed = None;
    let per_call = time_per_call(seconds, || {
        if let Err(e) =
            forward_batched(&shape, params, black_box(&obs), BATCH_ROWS, &mut y, &mut ws)
        {
            failed = Some(e);
        }
        black_box(&y);
    });
    if let Some(e) = failed {
        return Err(RunError::Policy(e));
    }
    Ok(2.0 * (net.macs_per_row() * BATCH_ROWS) as f64 / per_call / 1e9)
}

/// `bench=trpo env=NAME sampling_share=... baseline_share=... cg_share=... linesearch_share=...
/// ... steps_per_s=... policy_gflops=... batched_gflops=... gemm_efficiency=...`
pub fn line(env: &str, t: &TrpoTimes, batched_gflops: f64) -> String {
    let per_iter = |x: f64| if t.iterations > 0 { x / t.iterations as f64 } else { 0.0 };
    let policy = t.policy_gflops();
    format!(
        "bench=trpo env={env} sampling_share={:.4} baseline_share={:.4} cg_share={:.4} \
         linesearch_share={:.4} iterations={} env_steps={} iter_s={:.4} env_step_share={:.4} \
         linesearch_tries_mean={:.2} threads={} steps_per_s={:.0} policy_gflops={:.2} \
         batched_gflops={:.2} gemm_efficiency={:.3}",
        t.sampling_share(),
        t.baseline_share(),
        t.cg_share(),
        t.linesearch_share(),
        t.iterations,
        t.env_steps,
        per_iter(t.total_s),
        t.share(t.env_step_s),
        per_iter(t.tries as f64),
        rayon::current_num_threads(),
        t.steps_per_s(),
        policy,
        batched_gflops,
        if batched_gflops > 0.0 { policy / batched_gflops } else { 0.0 },
    )
}
