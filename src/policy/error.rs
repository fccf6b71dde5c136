//! Errors raised when a network shape, a parameter vector or a stored batch is malformed.

use thiserror::Error;

/// Why a policy could not be built or evaluated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PolicyError {
    /// Fewer than two layers.
    #[error("an MLP needs at least an input and an output layer, got sizes {sizes:?}")]
    TooFewLayers {
        /// The layer sizes.
        sizes: Vec<usize>,
    },
    /// A layer of size zero.
    #[error("layer sizes must all be positive, got {sizes:?}")]
    EmptyLayer {
        /// The layer sizes.
        sizes: Vec<usize>,
    },
    /// A buffer of the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// What was checked.
        what: &'static str,
        /// What was given.
        got: usize,
        /// What was expected.
        expected: usize,
    },
    /// More parameters than the noise table holds.
    #[error("the network has {got} parameters, more than the noise table's {max}")]
    TooManyParams {
        /// What was given.
        got: usize,
        /// The largest allowed.
        max: usize,
    },
    /// A batch of no steps.
    #[error("a batch needs at least one step, got {0}")]
    EmptyBatch(usize),
    /// A divergence bound that is not finite and positive.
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
