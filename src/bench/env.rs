//! Generic env throughput: `bench=env env=NAME steps_per_s=...` for any registered task.
//!
//! The actions are drawn ahead of time (uniform in [-1, 1] from a fixed seed), so the
//! timed loop does nothing but `reset` and `step`: episodes run to the task's termination
//! or the horizon, over and over, until `seconds` have passed (checked every few hundred
//! steps, and at least one batch always runs).

use std::fmt;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::envs::{EnvConfig, EnvError};

/// Action rows drawn ahead of the timed loop (cycled).
const ACTION_ROWS: usize = 4096;
/// Steps between clock reads.
const CHECK_EVERY: u64 = 256;
/// Seed of the pre-drawn actions.
const ACTION_SEED: u64 = 0x6d63_7473;

/// One env measurement.
#[derive(Clone, Debug)]
pub(crate) struct EnvBench {
    pub(crate) env: String,
    pub(crate) steps: u64,
    // Counted with the steps; no report prints it yet.
    #[allow(dead_code)]
    pub(crate) episodes: u64,
    pub(crate) elapsed: Duration,
}

impl EnvBench {
    pub(crate) fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

impl fmt::Display for EnvBench {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "bench=env env={} steps_per_s={:.0}", self.env, self.steps_per_s())
    }
}

/// Deterministic pseudo-random actions in [-1, 1], `rows` x `act_dim`, row-major.
pub(crate) fn random_actions(act_dim: usize, rows: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..rows * act_dim).map(|_| rng.random_range(-1.0..=1.0)).collect()
}

/// Steps `config`'s task with pre-drawn random actions for about `seconds` (at least one
/// batch of 256 steps).
pub(crate) fn bench_env(config: &EnvConfig, seconds: f64) -> Result<EnvBench, EnvError> {
    let mut env = config.build()?;
    let (obs_dim, act_dim) = (env.obs_dim(), env.act_dim());
    let horizon = config.horizon();
    let actions = random_actions(act_dim, ACTION_ROWS, ACTION_SEED);
    let mut obs = vec![0.0; obs_dim];
    // Never panics: NaN or a negative bound measures one batch, +inf runs on.
    let budget = Duration::try_from_secs_f64(seconds).unwrap_or(if seconds > 0.0 {
        Duration::MAX
    } else {
        Duration::ZERO
    });

    let (mut steps, mut episodes, mut row) = (0u64, 0u64, 0usize);
    let mut t = horizon; // forces a reset first
    let start = Instant::now();
    loop {
        for _ in 0..CHECK_EVERY {
            if t >= horizon {
                env.reset(&mut obs);
                episodes += 1;
                t = 0;
            }
            let a = &actions[row * act_dim..(row + 1) * act_dim];
            row = (row + 1) % ACTION_ROWS;
            let done = match env.step(a, &mut obs) {
                Ok(s) => s.done,
                // A diverged physics state ends the episode, as in a real run.
                Err(EnvError::Diverged(_) | EnvError::Warning(_)) => true,
                Err(e) => return Err(e),
            };
            steps += 1;
            t = if done { horizon } else { t + 1 };
        }
        if start.elapsed() >= budget {
            break;
        }
    }
    Ok(EnvBench { env: config.label(), steps, episodes, elapsed: start.elapsed() })
}
