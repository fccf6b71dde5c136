//! `mctspo bench --env bipedal-walker --what env`: walker steps per second and the share
//! of that time spent inside Box2D (world steps and lidar ray casts).

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::envs::bipedal_walker::{ACT_DIM, BipedalWalker, OBS_DIM};
use crate::envs::{Env, EnvConfig, EnvError};

/// Runs episodes of uniformly random actions in [-1, 1] (seeded, so every run steps the
/// same episodes) for about `seconds`, resets included, and prints
/// `bench=env env=<label> steps_per_s=<n> box2d_share=<fraction>`.
pub(crate) fn bench_walker_env(config: &EnvConfig, seconds: f64) -> Result<String, EnvError> {
    let mut env = BipedalWalker::from_config(config)?;
    let horizon = config.horizon();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut obs = [0.0; OBS_DIM];
    let mut action = [0.0; ACT_DIM];

    // Warm-up episode (page faults, caches), not timed.
    env.reset(&mut obs);
    for _ in 0..horizon {
        action.iter_mut().for_each(|a| *a = rng.random_range(-1.0..=1.0));
        if env.step(&action, &mut obs)?.done {
            break;
        }
    }

    env.set_profiling(true);
    let before = env.box2d_seconds();
    let start = Instant::now();
    let mut steps: u64 = 0;
    let budget = seconds.max(0.0);
    loop {
        env.reset(&mut obs);
        for _ in 0..horizon {
            action.iter_mut().for_each(|a| *a = rng.random_range(-1.0..=1.0));
            steps += 1;
            if env.step(&action, &mut obs)?.done {
                break;
            }
        }
        if start.elapsed().as_secs_f64() >= budget {
            break;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let inside = env.box2d_seconds() - before;
    Ok(format!(
        "bench=env env={} steps_per_s={:.0} box2d_share={:.3}",
        config.label(),
        steps as f64 / wall,
        inside / wall
    ))
}
