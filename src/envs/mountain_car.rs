//! The continuous MountainCar as the MCTSPO paper ran it (docs/tasks.md §3,
//! docs/tasks.md §3.2-3.3).
//!
//! A car in a valley `height(x) = 0.45 sin(3x) + 0.55` must reach x >= 0.45 with an engine
//! too weak to climb directly. One step, in the reference's order: the velocity gains
//! `force·power - 0.0025 cos(3x)` (x before the update), is clamped to ±0.07, the position
//! moves by the new velocity and is clamped to [-1.2, 0.6], and the left wall is
//! inelastic (x = -1.2 with v < 0 sets v = 0). The start is (-0.5, 0), at rest; `power`
//! defaults to the paper's 0.0015. There is no velocity condition on the goal.
//!
//! Reward: `-|a|/1000` on the raw action (the dynamics see `clip(a, -1, 1)`), plus 1 on
//! the goal step; computed as the authors did, `(-|a|/10 + T·[goal]) / T` with T = 100.
//! All in f64 (`tests/data/golden/mountain-car-const-pos.csv`).

use super::acrobot::REWARD_T;
use super::registry::{EnvConfig, EnvSpec, Family, ObsBounds, ParamSpec};
use super::{Env, EnvError, Step};

pub(crate) const MIN_POSITION: f64 = -1.2;
pub(crate) const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
/// The goal: the car's position reaches this.
pub(crate) const GOAL_POSITION: f64 = 0.45;
const START_POSITION: f64 = -0.5;

/// Default engine power (the paper's).
pub(crate) const DEFAULT_POWER: f64 = 0.0015;

static PARAMS: [ParamSpec; 1] = [ParamSpec {
    name: "power",
    default: DEFAULT_POWER,
    min: 0.0,
    max: 1.0,
    integer: false,
    help: "velocity gained per step at full throttle",
}];

pub(crate) static SPEC: EnvSpec = EnvSpec {
    name: "mountain-car",
    obs_dim: 2,
    act_dim: 1,
    horizon: 100,
    family: Family::Classic,
    params: &PARAMS,
    accepts_model: false,
    // `T·[goal] / T` in the reward.
    goal_bonus: Some(1.0),
    obs_bounds: ObsBounds::Each(&[(MIN_POSITION, MAX_POSITION), (-MAX_SPEED, MAX_SPEED)]),
    behaviour: &["position"],
    build,
};

fn build(config: &EnvConfig) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(MountainCar::new(config.param("power"))))
}

/// The task. State (position, velocity), observed as is.
#[derive(Clone, Debug)]
pub struct MountainCar {
    position: f64,
    velocity: f64,
    power: f64,
}

impl MountainCar {
    /// A Mountain Car with engine power `power`.
    pub fn new(power: f64) -> Self {
        MountainCar { position: START_POSITION, velocity: 0.0, power }
    }

    /// The valley's height at `x` (what the car rides on).
    pub(crate) fn height(x: f64) -> f64 {
        0.45 * (3.0 * x).sin() + 0.55
    }

    /// The current (position, velocity).
    pub(crate) fn state(&self) -> [f64; 2] {
        [self.position, self.velocity]
    }

    /// Puts the car in an arbitrary state (tests; the task itself always resets to
    /// (-0.5, 0)) and writes its observation.
    pub fn set_state(&mut self, state: [f64; 2], obs: &mut [f64]) {
        [self.position, self.velocity] = state;
        obs[0] = self.position;
        obs[1] = self.velocity;
    }
}

impl Env for MountainCar {
    fn view(&self) -> crate::envs::View<'_> {
        crate::envs::View::MountainCar(self)
    }
    fn save_state(&self, out: &mut Vec<u8>) -> bool {
        super::push_floats(out, &[self.position, self.velocity]);
        true
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), EnvError> {
        [self.position, self.velocity] = super::read_floats("mountain-car", bytes)?;
        Ok(())
    }
    /// The car's position.
    fn behaviour(&self, out: &mut Vec<f64>) {
        out.push(self.position);
    }

    fn obs_dim(&self) -> usize {
        SPEC.obs_dim
    }

    fn act_dim(&self) -> usize {
        SPEC.act_dim
    }

    fn reset(&mut self, obs: &mut [f64]) {
        self.set_state([START_POSITION, 0.0], obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, EnvError> {
        crate::envs::reject_nan_action(SPEC.name, action)?;
        let a = action[0];
        let force = a.clamp(-1.0, 1.0);
        let mut position = self.position;
        let mut velocity = self.velocity;
        // `velocity += force*power - 0.0025*cos(3*position)`: the increment first.
        velocity += force * self.power - 0.0025 * (3.0 * position).cos();
        velocity = velocity.clamp(-MAX_SPEED, MAX_SPEED);
        position += velocity;
        position = position.clamp(MIN_POSITION, MAX_POSITION);
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        self.position = position;
        self.velocity = velocity;
        let done = position >= GOAL_POSITION;
        let reward = (-a.abs() / 10.0 + if done { REWARD_T } else { 0.0 }) / REWARD_T;
        obs[0] = position;
        obs[1] = velocity;
        Ok(Step { reward, done, goal: done })
    }
}
