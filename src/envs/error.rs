//! Errors raised while building or stepping a task.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum EnvError {
    #[error("unknown env `{name}` (known: {known})")]
    UnknownEnv { name: String, known: String },
    #[error("env `{env}` has no parameter `{key}` (it has: {known})")]
    UnknownParam { env: String, key: String, known: String },
    #[error(
        "parameter {key}={} of env `{env}` is out of range: expected {expected}",
        crate::number_text::shortest(*.value)
    )]
    ParamOutOfRange { env: String, key: String, value: f64, expected: String },
    #[error("--param {arg}: expected KEY=VALUE, such as power=0.002")]
    ParamSyntax { arg: String },
    #[error("--param {key}={text}: `{text}` is not a number")]
    ParamNotANumber { key: String, text: String },
    #[error(
        "--param {key} is given twice ({} and {})",
        crate::number_text::shortest(*.first),
        crate::number_text::shortest(*.second)
    )]
    ParamRepeated { key: String, first: f64, second: f64 },
    #[error("`--model` is only for MuJoCo tasks, not `{env}`")]
    ModelNotSupported { env: String },
    #[error("could not load model: {0}")]
    Model(String),
    #[error("physics engine error: {0}")]
    Engine(String),
    /// The simulator found a NaN/Inf state and reset itself (MuJoCo does this silently);
    /// the episode must end and the run must count it.
    #[error("env `{env}`: the action has {got} values, expected {expected}")]
    ActionLength { env: &'static str, expected: usize, got: usize },
    /// A NaN action (an infinite one is clipped to the action box, as the authors' tasks
    /// did): the episode is cut there, like a diverged state.
    #[error("env `{env}`: action value {index} is {value}, expected a number")]
    NonFiniteAction { env: &'static str, index: usize, value: f64 },
    #[error("simulation diverged ({0}); the engine reset its state")]
    Diverged(String),
    /// The engine warned during a step (not a NaN reset): the episode must end there.
    #[error("physics engine warning: {0}")]
    Warning(String),
}
