//! Errors raised when a network shape, a parameter vector or a stored batch is malformed.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum PolicyError {
    #[error("an MLP needs at least an input and an output layer, got sizes {sizes:?}")]
    TooFewLayers { sizes: Vec<usize> },
    #[error("layer sizes must all be positive, got {sizes:?}")]
    EmptyLayer { sizes: Vec<usize> },
    #[error("{what} has length {got}, expected {expected}")]
    Length { what: &'static str, got: usize, expected: usize },
    #[error("the network has {got} parameters, more than the noise table's {max}")]
    TooManyParams { got: usize, max: usize },
    #[error("a batch needs at least one step, got {0}")]
    EmptyBatch(usize),
    #[error("Dmax must be finite and positive, got {0}")]
    BadDmax(f64),
}

/// Checks a slice length, naming the slice in the error.
pub(crate) fn check_len(
    what: &'static str,
    got: usize,
    expected: usize,
) -> Result<(), PolicyError> {
    if got == expected { Ok(()) } else { Err(PolicyError::Length { what, got, expected }) }
}
