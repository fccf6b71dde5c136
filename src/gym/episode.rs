//! One task stepped an action at a time, with the horizon applied: what a gymnasium env
//! is. The task's own end (goal or fall) is `terminated`; the horizon is `truncated`; an
//! episode the engine cuts (a NaN action, a diverged state, an engine warning) ends as
//! [`crate::rollout::EpisodeRunner`] ends it: terminated, its step scored as the task's
//! fall, with the cut named.

use thiserror::Error;

use super::state::{Kind, SavedEnv, StateError};
use crate::envs::{Env, EnvConfig, EnvError};
use crate::rollout::Cut;

/// Why a step was refused.
#[derive(Debug, Error)]
pub enum StepError {
    /// `step` before any `reset`.
    #[error("step() before reset(): call reset() first")]
    NotReset,
    /// `step` after the episode ended.
    #[error("step() after the episode ended (terminated or truncated): call reset() first")]
    Ended,
    /// An action of the wrong length.
    #[error("the action has {got} values, expected {expected} (the task's action dimension)")]
    ActionLength {
        /// What was expected.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Env(#[from] EnvError),
}

/// What one step gives back besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// The step's reward.
    pub reward: f64,
    /// The task ended the episode (goal, fall) or the engine cut it.
    pub terminated: bool,
    /// The horizon ended it, and the task did not on the same step.
    pub truncated: bool,
    /// This step reached the task's goal.
    pub goal: bool,
    /// The engine cut the episode on this step.
    pub cut: Option<Cut>,
}

impl Transition {
    /// Whether the episode ended here (terminated or truncated).
    pub fn ended(&self) -> bool {
        self.terminated || self.truncated
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    NotReset,
    Running,
    Ended,
}

/// A task with its horizon and where the current episode stands.
pub struct EpisodeEnv {
    name: &'static str,
    /// The task and its parameters (what a saved state must match).
    label: String,
    env: Box<dyn Env>,
    /// The actions of the current episode, in order: what a task that cannot save its
    /// state exactly replays (`super::state`).
    actions: Vec<f64>,
    horizon: usize,
    /// Steps taken in the current episode.
    t: usize,
    phase: Phase,
}

impl EpisodeEnv {
    /// The env `config` describes, not yet reset.
    pub fn new(config: &EnvConfig) -> Result<Self, EnvError> {
        Ok(EpisodeEnv {
            name: config.spec.name,
            label: config.label(),
            env: config.build()?,
            actions: Vec::new(),
            horizon: config.horizon(),
            t: 0,
            phase: Phase::NotReset,
        })
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }
    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.env.act_dim()
    }
    /// The episode length cap.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// The task's registry name.
    pub fn task_name(&self) -> &'static str {
        self.name
    }
    /// The task itself, read-only (what a renderer draws).
    pub(crate) fn task(&self) -> &dyn Env {
        self.env.as_ref()
    }
    /// Steps taken in the current episode.
    pub fn steps(&self) -> usize {
        self.t
    }
    /// The episode ended (terminated or truncated) and no reset followed.
    pub fn ended(&self) -> bool {
        self.phase == Phase::Ended
    }
    /// An episode has started and not ended.
    pub fn in_episode(&self) -> bool {
        self.phase == Phase::Running
    }

    /// Gives the episode in progress up: the next step needs a reset.
    pub(crate) fn abandon(&mut self) {
        self.phase = Phase::NotReset;
    }

    /// The task's fixed initial state (the paper's tasks have no random start).
    pub fn reset(&mut self, obs: &mut [f64]) {
        self.env.reset(obs);
        self.t = 0;
        self.actions.clear();
        self.phase = Phase::Running;
    }

    /// The env's whole state as self-describing bytes ([`super::state`]).
    pub fn save_state(&self) -> Vec<u8> {
        let mut task = Vec::new();
        let kind = if self.env.save_state(&mut task) {
            Kind::Exact
        } else {
            task.clear();
            Kind::Replay
        };
        let phase = match self.phase {
            Phase::NotReset => 0,
            Phase::Running => 1,
            Phase::Ended => 2,
        };
        SavedEnv {
            label: self.label.clone(),
            phase,
            steps: self.t as u64,
            kind,
            task,
            actions: self.actions.clone(),
        }
        .encode()
    }

    /// Puts back a state [`EpisodeEnv::save_state`] wrote for this task and parameters;
    /// on any error the env is left as it was, or (after a failed replay) not reset.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), StateError> {
        let saved = SavedEnv::decode(bytes)?;
        if saved.label != self.label {
            return Err(StateError::OtherTask { state: saved.label, env: self.label.clone() });
        }
        let a = self.act_dim();
        let steps = saved.steps as usize;
        if saved.actions.len() != steps * a {
            return Err(StateError::Field {
                field: "action count",
                value: saved.actions.len() as u64,
            });
        }
        let phase = match saved.phase {
            0 => Phase::NotReset,
            1 => Phase::Running,
            _ => Phase::Ended,
        };
        match saved.kind {
            Kind::Exact => self.env.restore_state(&saved.task)?,
            Kind::Replay => {
                let mut obs = vec![0.0; self.obs_dim()];
                self.reset(&mut obs);
                for (t, action) in saved.actions.chunks_exact(a.max(1)).take(steps).enumerate() {
                    if let Err(e) = self.step(action, &mut obs) {
                        self.phase = Phase::NotReset;
                        return Err(StateError::Replay { step: t + 1, cause: e.to_string() });
                    }
                }
            }
        }
        self.t = steps;
        self.actions = saved.actions;
        self.phase = phase;
        Ok(())
    }

    /// Applies `action` (unclipped, as `mctspo rollout` passes it) and writes the next
    /// observation. After a cut, `obs` holds whatever the engine left: not a state.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Transition, StepError> {
        match self.phase {
            Phase::NotReset => return Err(StepError::NotReset),
            Phase::Ended => return Err(StepError::Ended),
            Phase::Running => {}
        }
        let expected = self.act_dim();
        if action.len() != expected {
            return Err(StepError::ActionLength { expected, got: action.len() });
        }
        self.actions.extend_from_slice(action);
        let transition = match self.env.step(action, obs) {
            Ok(step) => {
                self.t += 1;
                Transition {
                    reward: step.reward,
                    terminated: step.done,
                    truncated: !step.done && self.t >= self.horizon,
                    goal: step.goal,
                    cut: None,
                }
            }
            Err(e) => match Cut::of(&e) {
                Some(cut) => {
                    self.t += 1;
                    Transition {
                        reward: self.env.fall_penalty(),
                        terminated: true,
                        truncated: false,
                        goal: false,
                        cut: Some(cut),
                    }
                }
                None => {
                    self.phase = Phase::Ended;
                    return Err(e.into());
                }
            },
        };
        if transition.ended() {
            self.phase = Phase::Ended;
        }
        Ok(transition)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(name: &str, horizon: f64) -> EpisodeEnv {
        EpisodeEnv::new(&EnvConfig::new(name, &[("horizon".into(), horizon)], None).unwrap())
            .unwrap()
    }

    #[test]
    fn the_horizon_truncates_and_a_step_after_the_end_is_refused() {
        let mut e = env("mountain-car", 3.0);
        let mut obs = vec![0.0; 2];
        assert!(matches!(e.step(&[0.0], &mut obs), Err(StepError::NotReset)));
        e.reset(&mut obs);
        for t in 1..=3 {
            let tr = e.step(&[0.0], &mut obs).unwrap();
            assert_eq!((tr.terminated, tr.truncated), (false, t == 3));
        }
        assert!(matches!(e.step(&[0.0], &mut obs), Err(StepError::Ended)));
        assert!(matches!(e.step(&[0.0, 1.0], &mut obs), Err(StepError::Ended)));
        e.reset(&mut obs);
        assert!(matches!(
            e.step(&[0.0, 1.0], &mut obs),
            Err(StepError::ActionLength { expected: 1, got: 2 })
        ));
    }

    #[test]
    fn a_nan_action_ends_the_episode_as_the_rollout_scores_it() {
        let mut e = env("hopper", 500.0);
        let mut obs = vec![0.0; e.obs_dim()];
        e.reset(&mut obs);
        e.step(&[0.1, 0.2, 0.3], &mut obs).unwrap();
        let tr = e.step(&[0.0, f64::NAN, 0.0], &mut obs).unwrap();
        assert_eq!(tr.cut, Some(Cut::Diverged));
        assert!(tr.terminated && !tr.truncated && !tr.goal);
        // The same action through the harness's episode runner: the same score.
        let config = EnvConfig::new("hopper", &[], None).unwrap();
        let fall = config.build().unwrap().fall_penalty();
        assert_eq!(tr.reward, fall);
        assert_eq!(e.steps(), 2);
    }
}
