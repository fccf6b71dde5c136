//! Why `mctspo bench` could not measure: the error `Algorithm::bench`
//! returns, so it sits beside the contract (the `bench` subcommand re-exports it).

use thiserror::Error;

use crate::envs::EnvError;

/// The longest measurement `--seconds` asks for: an hour (a bench is a probe, not a run).
pub(crate) const MAX_SECONDS: f64 = 3600.0;

#[derive(Debug, Error)]
pub enum BenchError {
    #[error("unknown --what `{what}` (known: {known})")]
    UnknownWhat { what: String, known: String },
    #[error("bench --what {what} is not built yet")]
    NotBuilt { what: String },
    #[error(
        "--seconds {}: expected a number of seconds in (0, {MAX_SECONDS}]",
        crate::number_text::shortest(*.value)
    )]
    BadSeconds { value: f64 },
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("{0}")]
    Run(String),
}
