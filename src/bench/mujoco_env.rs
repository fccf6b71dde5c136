//! `bench --what env` for the MuJoCo tasks: env steps per second against a raw loop of
//! the same physics, measured in the same process.
//!
//! The env run steps the task with uniform random actions from a fixed seed, resetting
//! on termination, divergence and at the horizon. The raw loop replays that run's own
//! ctrl sequence and reset schedule (mj_resetData and the same initial qpos before the
//! same steps) with `FRAME_SKIP` x mj_step per step and nothing else: no observation,
//! reward or contact code. The two alternate in `BLOCKS` timed blocks of the same length;
//! the printed ratio is the median of the per-block ratios (env rate / raw rate), the
//! rates the medians of the block rates.

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::envs::mujoco::Data;
use crate::envs::mujoco::locomotion::{FRAME_SKIP, Locomotion};
use crate::envs::mujoco::robots;
use crate::envs::{Env, EnvConfig, EnvError};

/// Timed block pairs (env, raw); at least 5 by the issue, odd for a clean median.
pub(crate) const BLOCKS: usize = 7;
/// Seed of the benchmark's random actions.
pub(crate) const ACTION_SEED: u64 = 12345;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// What the env run did, for the raw loop to replay.
struct Schedule {
    ctrl: Vec<f64>,
    /// `reset_before[i]`: a reset happens before step i.
    reset_before: Vec<bool>,
}

/// Steps the env through `actions` (rows of act_dim), resetting as a rollout would;
/// records the ctrl rows and resets if `record` is given.
fn env_run(
    env: &mut Locomotion,
    actions: &[f64],
    horizon: usize,
    obs: &mut [f64],
    mut record: Option<&mut Schedule>,
) -> Result<(), EnvError> {
    let na = env.act_dim();
    let mut t = 0;
    env.reset(obs);
    let mut reset_pending = false;
    for (i, a) in actions.chunks_exact(na).enumerate() {
        if reset_pending {
            env.reset(obs);
            t = 0;
        }
        if let Some(r) = record.as_deref_mut() {
            r.reset_before[i] = reset_pending || i == 0;
        }
        let done = match env.step(a, obs) {
            Ok(s) => s.done,
            Err(EnvError::Diverged(_) | EnvError::Warning(_)) => true,
            Err(e) => return Err(e),
        };
        if let Some(r) = record.as_deref_mut() {
            r.ctrl[i * na..(i + 1) * na].copy_from_slice(env.data().ctrl());
        }
        t += 1;
        reset_pending = done || t >= horizon;
    }
    Ok(())
}

fn raw_run(data: &mut Data, init_qpos: &[f64], s: &Schedule) -> Result<(), EnvError> {
    let nu = data.model().nu();
    for (i, row) in s.ctrl.chunks_exact(nu).enumerate() {
        if s.reset_before[i] {
            data.reset()?;
            data.qpos_mut().copy_from_slice(init_qpos);
        }
        data.ctrl_mut().copy_from_slice(row);
        data.step_bare(FRAME_SKIP)?;
    }
    Ok(())
}

/// Runs the measurement for a MuJoCo task and returns the `bench=env ...` line.
/// `seconds` bounds the whole measurement (roughly).
pub(crate) fn bench_mujoco_env(config: &EnvConfig, seconds: f64) -> Result<String, EnvError> {
    if !seconds.is_finite() || seconds <= 0.0 {
        return Err(EnvError::ParamOutOfRange {
            env: config.label(),
            key: "seconds".into(),
            value: seconds,
            expected: "a positive number of seconds".into(),
        });
    }
    let mut env = robots::locomotion(config)?;
    let horizon = config.horizon();
    let na = env.act_dim();
    let mut obs = vec![0.0; env.obs_dim()];
    let mut rng = ChaCha8Rng::seed_from_u64(ACTION_SEED);

    // Calibrate the block length so the whole run (1 recording + 2 x BLOCKS) takes about
    // `seconds`.
    let probe: Vec<f64> = (0..200 * na).map(|_| rng.random_range(-1.0..1.0)).collect();
    let t0 = Instant::now();
    env_run(&mut env, &probe, horizon, &mut obs, None)?;
    let per_step = t0.elapsed().as_secs_f64() / 200.0;
    let steps = ((seconds / (1 + 2 * BLOCKS) as f64 / per_step) as usize).clamp(100, 2_000_000);

    let actions: Vec<f64> = (0..steps * na).map(|_| rng.random_range(-1.0..1.0)).collect();
    let nu = env.model().nu();
    let mut sched = Schedule { ctrl: vec![0.0; steps * nu], reset_before: vec![false; steps] };
    env_run(&mut env, &actions, horizon, &mut obs, Some(&mut sched))?;

    let mut data = Data::new(env.model().clone())?;
    let init_qpos = env.initial_qpos().to_vec();
    let (mut env_rates, mut raw_rates, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..BLOCKS {
        let t = Instant::now();
        env_run(&mut env, &actions, horizon, &mut obs, None)?;
        let env_rate = steps as f64 / t.elapsed().as_secs_f64();
        let t = Instant::now();
        raw_run(&mut data, &init_qpos, &sched)?;
        let raw_rate = steps as f64 / t.elapsed().as_secs_f64();
        env_rates.push(env_rate);
        raw_rates.push(raw_rate);
        ratios.push(env_rate / raw_rate);
    }
    let raw = median(&mut raw_rates);
    Ok(format!(
        "bench=env env={} steps_per_s={:.0} raw_steps_per_s={:.0} raw_mj_steps_per_s={:.0} ratio={:.3}",
        config.label(),
        median(&mut env_rates),
        raw,
        raw * FRAME_SKIP as f64,
        median(&mut ratios)
    ))
}
