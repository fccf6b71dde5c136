//! Why an algorithm's settings cannot be used. It sits in the run layer because
//! [`super::RunError`] carries it; the settings themselves are the algorithms'.

use thiserror::Error;

/// A setting's value that cannot be used: out of range, unparsable, for another
/// algorithm, given twice, or a record's value this build cannot read.
#[derive(Debug, Error, PartialEq)]
pub enum ConfigError {
    /// A setting's value is outside its allowed range.
    #[error("--{flag} {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The flag, without `--`.
        flag: &'static str,
        /// The value given.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// A setting's value does not parse as its type.
    #[error("--{flag} {value}: expected {expected}")]
    Unparsable {
        /// The flag, without `--`.
        flag: &'static str,
        /// The value given.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A flag the chosen algorithm does not take.
    #[error("--{flag} does not apply to --algo {algo}")]
    NotForAlgo {
        /// The flag, without `--`.
        flag: String,
        /// The algorithm's name.
        algo: &'static str,
    },
    /// A flag given twice with different values.
    #[error("--{flag} is given twice ({first} and {second})")]
    Repeated {
        /// The flag, without `--`.
        flag: String,
        /// The first value given.
        first: String,
        /// The second value given.
        second: String,
    },
    /// A record's config holds a value this build cannot read back.
    #[error("the record's config has {key} = {value}, which this build cannot read")]
    BadRecordValue {
        /// The parameter's name.
        key: String,
        /// The value given.
        value: String,
    },
    /// Settings that are valid alone but not together.
    #[error("{message}")]
    Conflict {
        /// Which settings, and why.
        message: String,
    },
}
