//! `mctspo bench --what trpo`: where a TRPO iteration's time goes, as fractions of the
//! iteration's wall time: sampling the batch, the baseline (advantages and fit), the
//! natural gradient (forward at theta_old, gradient, CG and step size) and the line search.
//! The rest (batch assembly, bookkeeping) is what the four shares leave.

use std::time::Instant;

use crate::algos::RunError;
use crate::algos::config::{Algo, AlgoConfig, TrpoConfig};
use crate::algos::settings::RawSettings;
use crate::algos::trpo::{EnvFactory, EpisodeSink, Trpo};
use crate::envs::EnvConfig;

/// The env `bench --what trpo` uses without `--env`.
pub const DEFAULT_ENV: &str = "acrobot";

/// Summed phase times over the measured iterations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrpoTimes {
    pub iterations: usize,
    pub env_steps: u64,
    pub sampling_s: f64,
    pub baseline_s: f64,
    pub cg_s: f64,
    pub linesearch_s: f64,
    pub total_s: f64,
}

impl TrpoTimes {
    fn share(&self, x: f64) -> f64 {
        if self.total_s > 0.0 { x / self.total_s } else { 0.0 }
    }
    pub fn sampling_share(&self) -> f64 {
        self.share(self.sampling_s)
    }
    pub fn baseline_share(&self) -> f64 {
        self.share(self.baseline_s)
    }
    pub fn cg_share(&self) -> f64 {
        self.share(self.cg_s)
    }
    pub fn linesearch_share(&self) -> f64 {
        self.share(self.linesearch_s)
    }
}

/// Counts steps without a budget.
struct Unbounded(u64);

impl EpisodeSink for Unbounded {
    fn remaining(&self) -> u64 {
        u64::MAX
    }
    fn episode(&mut self, steps: u64, _ret: f64) -> bool {
        self.0 += steps;
        false
    }
    fn note_divergence(&mut self) {}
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
        if let Some(step) = &s.step {
            t.cg_s += step.cg_s;
            t.linesearch_s += step.linesearch_s;
        }
        if start.elapsed().as_secs_f64() >= seconds {
            break;
        }
    }
    t.env_steps = sink.0;
    Ok(t)
}

/// The bench line for `env` (default [`DEFAULT_ENV`]) with TRPO's defaults for its family.
pub fn run(env: Option<&str>, seconds: f64) -> Result<String, RunError> {
    let name = env.unwrap_or(DEFAULT_ENV);
    let env = EnvConfig::new(name, &[], None)?;
    let cfg = match AlgoConfig::new(Algo::Trpo, env.spec.family, &RawSettings::new())? {
        AlgoConfig::Trpo(c) => c,
        _ => unreachable!("`trpo` gives a TRPO config"),
    };
    let make_env = || env.build();
    let t = measure(&make_env, env.horizon(), &cfg, seconds)?;
    Ok(line(name, &t))
}

/// `bench=trpo env=NAME sampling_share=... baseline_share=... cg_share=... linesearch_share=...`
pub fn line(env: &str, t: &TrpoTimes) -> String {
    format!(
        "bench=trpo env={env} sampling_share={:.4} baseline_share={:.4} cg_share={:.4} \
         linesearch_share={:.4} iterations={} env_steps={} iter_s={:.4}",
        t.sampling_share(),
        t.baseline_share(),
        t.cg_share(),
        t.linesearch_share(),
        t.iterations,
        t.env_steps,
        if t.iterations > 0 { t.total_s / t.iterations as f64 } else { 0.0 },
    )
}
