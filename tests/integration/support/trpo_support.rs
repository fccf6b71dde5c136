//! A dense-reward task for the TRPO tests: a point on a line starts at x = 0 and moves by
//! 0.1 clip(a, -1, 1) a step; the reward is -|x - 1| after the step. Closed forms: standing
//! still for 50 steps returns -50; the best policy (full speed to the target, then stop)
//! returns -(0.9 + 0.8 + ... + 0.1) = -4.5. The terminating variant ends the episode once
//! |x - 1| < 0.05, so episodes have different lengths.
#![allow(dead_code)]

use mctspo::algos::RawSettings;
use mctspo::algos::config::{AlgoConfig, TrpoConfig};
use mctspo::envs::{Env, EnvError, Family, Step};
use mctspo::run::recorder::{Identity, RunInfo, RunSetup};
use serde_json::Map;

pub const HORIZON: usize = 50;
pub const STAND_STILL_RETURN: f64 = -50.0;
pub const BEST_RETURN: f64 = -4.5;

pub struct PointEnv {
    x: f64,
    terminate: bool,
}

impl Env for PointEnv {
    fn behaviour(&self, out: &mut Vec<f64>) {
        out.push(self.x);
    }
    fn obs_dim(&self) -> usize {
        1
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, obs: &mut [f64]) {
        self.x = 0.0;
        obs[0] = self.x;
    }
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, EnvError> {
        self.x += 0.1 * action[0].clamp(-1.0, 1.0);
        obs[0] = self.x;
        let d = (self.x - 1.0).abs();
        let done = self.terminate && d < 0.05;
        Ok(Step { reward: -d, done, goal: done })
    }
}

pub fn point_env(terminate: bool) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(PointEnv { x: 0.0, terminate }))
}

pub fn trpo_config(batch: usize, max_kl: f64) -> TrpoConfig {
    let s =
        RawSettings::from_pairs(&[("batch", &batch.to_string()), ("max-kl", &max_kl.to_string())]);
    match AlgoConfig::new(mctspo::algos::Algo::Trpo, Family::Classic, &s).unwrap() {
        AlgoConfig::Trpo(c) => c,
        _ => unreachable!(),
    }
}

pub fn run_info(budget: u64, seed: u32, threads: usize) -> RunInfo {
    RunInfo {
        setup: RunSetup {
            env: "point".into(),
            algo: "trpo".into(),
            config_label: "test".into(),
            config: Map::new(),
            trial: seed,
            seed,
            budget,
            threads,
        },
        identity: Identity {
            noise: mctspo::algos::trpo::noise_json(),
            forward_kernel: mctspo::algos::trpo::forward_kernel(),
        },
        count: mctspo::run::recorder::Count::Nominal,
        charge_per_episode: None,
    }
}

pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}
