//! Errors raised while building or stepping a task.

use thiserror::Error;

/// Why a task could not be built or stepped.
#[derive(Debug, Error)]
pub enum EnvError {
    /// No task has that name.
    #[error("unknown env `{name}` (known: {known})")]
    UnknownEnv {
        /// The name given.
        name: String,
        /// The names known.
        known: String,
    },
    /// The task has no parameter of that name.
    #[error("env `{env}` has no parameter `{key}` (it has: {known})")]
    UnknownParam {
        /// The task's name.
        env: String,
        /// The parameter's name.
        key: String,
        /// The names known.
        known: String,
    },
    #[error(
        "parameter {key}={} of env `{env}` is out of range: expected {expected}",
        crate::number_text::shortest(*.value)
    )]
    /// A parameter outside its range.
    ParamOutOfRange {
        /// The task's name.
        env: String,
        /// The parameter's name.
        key: String,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: String,
    },
    /// A `--param` that is not `KEY=VALUE`.
    #[error("--param {arg}: expected KEY=VALUE, such as power=0.002")]
    ParamSyntax {
        /// The argument given.
        arg: String,
    },
    /// A `--param` value that is not a number.
    #[error("--param {key}={text}: `{text}` is not a number")]
    ParamNotANumber {
        /// The parameter's name.
        key: String,
        /// The text given.
        text: String,
    },
    #[error(
        "--param {key} is given twice ({} and {})",
        crate::number_text::shortest(*.first),
        crate::number_text::shortest(*.second)
    )]
    /// A parameter given twice with different values.
    ParamRepeated {
        /// The parameter's name.
        key: String,
        /// The first value given.
        first: f64,
        /// The second value given.
        second: f64,
    },
    /// `--model` for a task that is not MuJoCo.
    #[error("`--model` is only for MuJoCo tasks, not `{env}`")]
    ModelNotSupported {
        /// The task's name.
        env: String,
    },
    /// The model could not be loaded.
    #[error("could not load model: {0}")]
    Model(String),
    /// The physics engine failed.
    #[error("physics engine error: {0}")]
    Engine(String),
    /// The simulator found a NaN/Inf state and reset itself (MuJoCo does this silently);
    /// the episode must end and the run must count it.
    #[error("env `{env}`: the action has {got} values, expected {expected}")]
    ActionLength {
        /// The task's name.
        env: &'static str,
        /// What was expected.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A NaN action (an infinite one is clipped to the action box, as the authors' tasks
    /// did): the episode is cut there, like a diverged state.
    #[error("env `{env}`: action value {index} is {value}, expected a number")]
    NonFiniteAction {
        /// The task's name.
        env: &'static str,
        /// The index concerned.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The simulation diverged and the engine reset its state: the episode must end there.
    #[error("simulation diverged ({0}); the engine reset its state")]
    Diverged(String),
    /// The engine warned during a step (not a NaN reset): the episode must end there.
    #[error("physics engine warning: {0}")]
    Warning(String),
}
