//! The tasks: the [`Env`] contract every task implements, and the [`registry`] that maps a
//! name to a constructor, its dimensions, default horizon and parameters.
//!
//! Contract (docs/design.md §1): an env is built once per worker thread (`Send`, never shared),
//! observations and actions are `f64` in caller-owned buffers, and `step` allocates
//! nothing. The horizon belongs to the rollout, not to the env; `done` is the task's own
//! termination (goal or failure).

pub mod acrobot;
pub mod bipedal_walker;
pub(crate) mod error;
pub mod mountain_car;
pub mod mujoco;
pub mod registry;

pub use error::EnvError;

/// The authors' tasks clip every action to the action box (`np.clip`), so an infinite
/// value acts as the box's bound and only a NaN has no meaning: it ends the episode as a
/// cut (a [`EnvError::NonFiniteAction`]), scored like a diverged state.
pub(crate) fn reject_nan_action(env: &'static str, action: &[f64]) -> Result<(), EnvError> {
    match action.iter().position(|a| a.is_nan()) {
        Some(index) => Err(EnvError::NonFiniteAction { env, index, value: f64::NAN }),
        None => Ok(()),
    }
}
pub use registry::{ACTION_BOUND, EnvConfig, EnvSpec, Family, ObsBounds, ParamSpec};

/// What one environment step reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The step's reward.
    pub reward: f64,
    /// The task terminated on this step (goal reached or failure), not the horizon.
    pub done: bool,
    /// This step reached the task's goal (then `done` is set too). Success is read from
    /// here, never guessed from the return.
    pub goal: bool,
}

/// What a renderer may read of a task's current state (`src/render/` draws it): the
/// task itself, read-only, so drawing a frame cannot change an episode.
#[derive(Clone, Copy)]
pub enum View<'a> {
    /// Acrobot.
    Acrobot(&'a acrobot::Acrobot),
    /// Mountain Car.
    MountainCar(&'a mountain_car::MountainCar),
    /// Bipedal Walker.
    BipedalWalker(&'a bipedal_walker::BipedalWalker),
    /// A MuJoCo locomotion task.
    Locomotion(&'a mujoco::Locomotion),
    /// A task with nothing to draw (a test double).
    Nothing,
}

/// One task. Built once per worker thread; `step` must not allocate.
pub trait Env: Send {
    /// Observation length.
    fn obs_dim(&self) -> usize;
    /// Action length.
    fn act_dim(&self) -> usize;
    /// Restores the task's fixed initial state and writes the first observation.
    fn reset(&mut self, obs: &mut [f64]);
    /// Applies `action` (length `act_dim`, unclipped) and writes the next observation.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, EnvError>;
    /// The reward of the step on which the task fails (a fall), which an episode that
    /// the physics engine cuts short is scored with too: such an episode never scores
    /// better than a fall. Tasks without a failure reward 0.
    fn fall_penalty(&self) -> f64 {
        0.0
    }
    /// The behaviour characteristic of the current state: the coordinates the spec's
    /// `behaviour` names, in that order, pushed onto `out` (the runner calls it once an
    /// episode has ended).
    fn behaviour(&self, out: &mut Vec<f64>);
    /// The task's current state for a renderer.
    fn view(&self) -> View<'_> {
        View::Nothing
    }
    /// Appends the task's whole state (what its next step reads) and returns true, or
    /// returns false for a task whose engine cannot be put back exactly (the walker's
    /// Box2D world): the gym layer then replays the episode's actions from the reset.
    fn save_state(&self, _out: &mut Vec<u8>) -> bool {
        false
    }
    /// Puts back a state [`Env::save_state`] wrote for this task: the episode goes on
    /// bit for bit as it would have.
    fn restore_state(&mut self, _bytes: &[u8]) -> Result<(), EnvError> {
        Err(EnvError::Engine("this task's state cannot be restored, only replayed".into()))
    }
}

/// A saved state of the wrong length for its task (the state of another task or body).
pub(crate) fn state_length(env: &str, got: usize, expected: usize) -> EnvError {
    EnvError::Engine(format!(
        "a saved state of `{env}` has {got} bytes, this task needs {expected}"
    ))
}

/// `values` as little-endian bytes (the classic tasks' saved states).
pub(crate) fn push_floats(out: &mut Vec<u8>, values: &[f64]) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// The `N` floats of a saved state of `env`, or the length refusal.
pub(crate) fn read_floats<const N: usize>(env: &str, bytes: &[u8]) -> Result<[f64; N], EnvError> {
    if bytes.len() != 8 * N {
        return Err(state_length(env, bytes.len(), 8 * N));
    }
    Ok(std::array::from_fn(|i| f64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().expect("8"))))
}
