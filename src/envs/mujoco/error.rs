//! Errors of the safe MuJoCo layer, and how they become task errors.

use thiserror::Error;

use crate::envs::EnvError;

/// Why MuJoCo could not load a model or step.
#[derive(Clone, Debug, Error)]
pub enum MjError {
    #[error(
        "libmujoco is version {library} but mctspo was built against headers {header}; \
         install the matching libmujoco-dev (2.2.2) and rebuild"
    )]
    /// The loaded libmujoco is not the version the headers were.
    Version {
        /// The loaded library's version.
        library: i32,
        /// The headers' version.
        header: u32,
    },
    /// MuJoCo refused the model; `message` is MuJoCo's own text.
    #[error("could not load MJCF `{source_name}`: {message}")]
    Load {
        /// The model source's name.
        source_name: String,
        /// What went wrong.
        message: String,
    },
    /// A path or name MuJoCo cannot take (interior NUL byte, not UTF-8).
    #[error("invalid {what} `{value}`: {why}")]
    Invalid {
        /// What was checked.
        what: &'static str,
        /// The value given.
        value: String,
        /// Why it was refused.
        why: &'static str,
    },
    /// MuJoCo raised a fatal error (mju_error) inside a guarded call; the mjData was reset.
    #[error("MuJoCo fatal error in {call}: {message}")]
    Fatal {
        /// The MuJoCo call.
        call: &'static str,
        /// What went wrong.
        message: String,
    },
}

impl From<MjError> for EnvError {
    fn from(e: MjError) -> Self {
        match e {
            MjError::Fatal { .. } => EnvError::Engine(e.to_string()),
            // EnvError::Model already says "could not load model".
            MjError::Load { source_name, message } => {
                EnvError::Model(format!("{source_name}: {message}"))
            }
            _ => EnvError::Model(e.to_string()),
        }
    }
}
