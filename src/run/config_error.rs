//! Why an algorithm's settings cannot be used. It sits in the run layer because
//! [`super::RunError`] carries it; the settings themselves are the algorithms'.

use thiserror::Error;

/// A setting's value that cannot be used: out of range, unparsable, for another
/// algorithm, given twice, or a record's value this build cannot read.
#[derive(Debug, Error, PartialEq)]
pub enum ConfigError {
    #[error("--{flag} {value} is out of range: expected {expected}")]
    OutOfRange { flag: &'static str, value: String, expected: String },
    #[error("--{flag} {value}: expected {expected}")]
    Unparsable { flag: &'static str, value: String, expected: &'static str },
    #[error("--{flag} does not apply to --algo {algo}")]
    NotForAlgo { flag: String, algo: &'static str },
    #[error("--{flag} is given twice ({first} and {second})")]
    Repeated { flag: String, first: String, second: String },
    #[error("the record's config has {key} = {value}, which this build cannot read")]
    BadRecordValue { key: String, value: String },
}
