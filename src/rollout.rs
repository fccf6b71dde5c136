//! One episode of a policy on an env: reset, act, step until the task terminates or the
//! horizon is reached, keeping observations and actions in reusable buffers.
//!
//! The stored observations and actions are what the batched policy passes (safe
//! mutation's divergence and curvature, TRPO's gradients) read back, so they are kept
//! row-major in f32, one row per step. The buffers keep their capacity between episodes,
//! so a worker's steady state allocates nothing.

use crate::envs::{Env, EnvConfig, EnvError};

/// Anything that maps an observation to an action (the deterministic MLP, TRPO's Gaussian
/// sampler, a scripted test actor). `action` is the raw output the env receives (widened
/// to f64) and the episode records.
pub trait Actor {
    /// Writes the action for observation `obs` into `action`.
    fn act(&mut self, obs: &[f32], action: &mut [f32]);
}

/// The stored episode. Row t of `obs` is the observation the actor saw before action t.
#[derive(Clone, Debug, Default)]
pub struct Episode {
    pub(crate) obs_dim: usize,
    pub(crate) act_dim: usize,
    /// Observations, one row per step.
    pub obs: Vec<f32>,
    /// Actions, one row per step.
    pub actions: Vec<f32>,
    /// Rewards, one per step.
    pub rewards: Vec<f64>,
    /// Undiscounted sum of rewards.
    pub ret: f64,
    /// The task terminated (goal or failure) rather than hitting the horizon.
    pub terminated: bool,
    /// The episode ended on the task's goal.
    pub reached_goal: bool,
    /// The physics engine cut the episode short: it diverged and reset itself, or it
    /// warned (see `cut`). The last step is scored as a fall.
    pub diverged: bool,
    /// Why the engine cut the episode, if it did.
    pub cut: Option<Cut>,
    /// The task's behaviour characteristic of the state the episode ended in
    /// (`Env::behaviour`; garbage after a cut).
    pub behaviour: Vec<f64>,
}

/// Why the physics engine ended an episode early.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cut {
    /// A NaN or infinite state, which the engine reset.
    Diverged,
    /// Another engine warning (a full contact buffer, say).
    Warning,
}

impl Cut {
    /// The cut an env error means, if it is one (other errors end the run).
    pub(crate) fn of(e: &EnvError) -> Option<Cut> {
        match e {
            // A NaN action breaks the simulation as a NaN state does.
            EnvError::Diverged(_) | EnvError::NonFiniteAction { .. } => Some(Cut::Diverged),
            EnvError::Warning(_) => Some(Cut::Warning),
            _ => None,
        }
    }
}

impl Episode {
    /// Steps in the episode.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }
    /// Whether the episode has no step.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
    pub(crate) fn obs_row(&self, t: usize) -> &[f32] {
        &self.obs[t * self.obs_dim..(t + 1) * self.obs_dim]
    }
    /// The action of step `t`.
    pub fn action_row(&self, t: usize) -> &[f32] {
        &self.actions[t * self.act_dim..(t + 1) * self.act_dim]
    }
    /// Ends the episode on a step the engine cut short: the step ran (and is counted) but
    /// its state is garbage, so it is scored like a fall and a broken simulation never
    /// looks good.
    pub(crate) fn end_cut(&mut self, cut: Cut, fall_penalty: f64) {
        self.rewards.push(fall_penalty);
        self.ret += fall_penalty;
        self.diverged = true;
        self.cut = Some(cut);
    }

    pub(crate) fn clear(&mut self, obs_dim: usize, act_dim: usize) {
        self.obs_dim = obs_dim;
        self.act_dim = act_dim;
        self.obs.clear();
        self.actions.clear();
        self.rewards.clear();
        self.ret = 0.0;
        self.terminated = false;
        self.reached_goal = false;
        self.diverged = false;
        self.cut = None;
        self.behaviour.clear();
    }
}

/// An env with its horizon and the f64/f32 scratch buffers one worker reuses.
pub struct EpisodeRunner {
    env: Box<dyn Env>,
    horizon: usize,
    obs64: Vec<f64>,
    obs32: Vec<f32>,
    act32: Vec<f32>,
    act64: Vec<f64>,
}

impl EpisodeRunner {
    /// A runner for the env `config` describes.
    pub fn new(config: &EnvConfig) -> Result<Self, EnvError> {
        Ok(Self::from_env(config.build()?, config.horizon()))
    }

    pub(crate) fn from_env(env: Box<dyn Env>, horizon: usize) -> Self {
        let (o, a) = (env.obs_dim(), env.act_dim());
        EpisodeRunner {
            env,
            horizon,
            obs64: vec![0.0; o],
            obs32: vec![0.0; o],
            act32: vec![0.0; a],
            act64: vec![0.0; a],
        }
    }

    pub(crate) fn obs_dim(&self) -> usize {
        self.obs64.len()
    }
    pub(crate) fn act_dim(&self) -> usize {
        self.act64.len()
    }
    pub(crate) fn horizon(&self) -> usize {
        self.horizon
    }
    /// The env, to reset or set its state.
    pub fn env_mut(&mut self) -> &mut dyn Env {
        self.env.as_mut()
    }

    /// Runs one episode into `ep` and returns the number of env steps taken. A diverged
    /// physics state or an engine warning ends the episode with `ep.diverged` set
    /// (counted by the caller's recorder) and its last step scored as the task's fall;
    /// any other env error is returned.
    pub fn run(&mut self, actor: &mut dyn Actor, ep: &mut Episode) -> Result<usize, EnvError> {
        let (o, a) = (self.obs_dim(), self.act_dim());
        ep.clear(o, a);
        ep.obs.reserve(self.horizon * o);
        ep.actions.reserve(self.horizon * a);
        ep.rewards.reserve(self.horizon);
        self.env.reset(&mut self.obs64);
        for _ in 0..self.horizon {
            for (d, s) in self.obs32.iter_mut().zip(&self.obs64) {
                *d = *s as f32;
            }
            actor.act(&self.obs32, &mut self.act32);
            for (d, s) in self.act64.iter_mut().zip(&self.act32) {
                *d = f64::from(*s);
            }
            let step = match self.env.step(&self.act64, &mut self.obs64) {
                Ok(s) => s,
                Err(e) => match Cut::of(&e) {
                    Some(cut) => {
                        ep.obs.extend_from_slice(&self.obs32);
                        ep.actions.extend_from_slice(&self.act32);
                        ep.end_cut(cut, self.env.fall_penalty());
                        self.env.behaviour(&mut ep.behaviour);
                        return Ok(ep.len());
                    }
                    None => return Err(e),
                },
            };
            ep.obs.extend_from_slice(&self.obs32);
            ep.actions.extend_from_slice(&self.act32);
            ep.rewards.push(step.reward);
            ep.ret += step.reward;
            if step.done {
                ep.terminated = true;
                ep.reached_goal = step.goal;
                break;
            }
        }
        self.env.behaviour(&mut ep.behaviour);
        Ok(ep.len())
    }
}

/// An actor that always outputs the same action (tests, benches).
pub struct ConstantActor(pub Vec<f32>);

impl Actor for ConstantActor {
    fn act(&mut self, _obs: &[f32], action: &mut [f32]) {
        action.copy_from_slice(&self.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Step;

    /// Rewards -0.25 a step; the engine fails on step `fail_at` with `error`.
    struct Failing {
        t: usize,
        fail_at: usize,
        warn: bool,
    }

    impl Env for Failing {
        fn obs_dim(&self) -> usize {
            1
        }
        fn act_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, obs: &mut [f64]) {
            self.t = 0;
            obs[0] = 0.0;
        }
        fn step(&mut self, _a: &[f64], obs: &mut [f64]) -> Result<Step, EnvError> {
            self.t += 1;
            obs[0] = self.t as f64;
            if self.t == self.fail_at {
                return Err(if self.warn {
                    EnvError::Warning("contact buffer full".into())
                } else {
                    EnvError::Diverged("nan".into())
                });
            }
            Ok(Step { reward: -0.25, done: false, goal: false })
        }
        fn fall_penalty(&self) -> f64 {
            -1.0
        }
        fn behaviour(&self, out: &mut Vec<f64>) {
            out.push(self.t as f64);
        }
    }

    #[test]
    fn an_episode_the_engine_cuts_short_scores_like_a_fall() {
        for (warn, cut) in [(false, Cut::Diverged), (true, Cut::Warning)] {
            let mut runner =
                EpisodeRunner::from_env(Box::new(Failing { t: 0, fail_at: 4, warn }), 100);
            let mut ep = Episode::default();
            let steps = runner.run(&mut ConstantActor(vec![0.0]), &mut ep).unwrap();
            assert_eq!(steps, 4);
            // Three steps of -0.25, then the fall's -1 on the step that failed.
            assert_eq!(ep.ret, -0.75 - 1.0);
            assert!(ep.diverged);
            assert_eq!(ep.cut, Some(cut));
        }
    }
}
