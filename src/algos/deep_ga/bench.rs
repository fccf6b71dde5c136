//! `bench --what deep-ga`: the share of a generation's time outside rollouts (env steps +
//! single-step forwards) and safe-mutation passes (JVP, line search), on one thread:
//! ranking, parent draws, chain copies, applying mutations, recording.

use std::time::Instant;

use super::config::DeepGaConfig;
use super::evolve;
use crate::algos::algorithm::Algorithm;
use crate::algos::bench_error::BenchError;
use crate::algos::run_algorithm::Configured;
use crate::algos::settings::RawSettings;
use crate::envs::EnvConfig;
use crate::run::recorder::{NoProgress, Recorder};
use crate::run::{RunError, RunSpec};

pub(crate) fn bench_deep_ga(config: &EnvConfig, seconds: f64) -> Result<String, BenchError> {
    let run = |e: RunError| BenchError::Run(e.to_string());
    let cfg = &DeepGaConfig::from_settings(config.spec.family, &RawSettings::new())
        .map_err(|e| run(e.into()))?;
    let algo = Configured::<super::DeepGaAlgorithm>::new(cfg);
    let out = std::env::temp_dir().join(format!("mctspo-bench-ga-{}", std::process::id()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| BenchError::Run(e.to_string()))?;
    crate::policy::warm_up();
    // Budget doubling until a run lasts about `seconds`; the last run is the measurement.
    let gen_steps = (cfg.population * config.horizon()) as u64;
    let mut generations = 2u64;
    loop {
        let spec = RunSpec::for_bench(config, generations * gen_steps, &out);
        let id = super::DeepGaAlgorithm::identity();
        let info = spec.run_info(&algo, id);
        let mut recorder = Recorder::start(&out, info, &NoProgress).map_err(|e| run(e.into()))?;
        let t0 = Instant::now();
        let (_, stats) = pool.install(|| evolve(config, cfg, 0, &mut recorder)).map_err(run)?;
        let wall = t0.elapsed().as_secs_f64();
        if wall >= seconds || generations >= 1 << 12 {
            let inside = (stats.rollout_time + stats.mutation_time).as_secs_f64();
            let _ = std::fs::remove_dir_all(&out);
            return Ok(format!(
                "bench=deep-ga env={} overhead_share={:.4} generations={} steps_per_s={:.0}",
                config.label(),
                (1.0 - inside / wall).max(0.0),
                stats.generations,
                recorder.env_steps() as f64 / wall
            ));
        }
        generations *= 2;
    }
}
