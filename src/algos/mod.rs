//! Policy search algorithms: MCTSPO, Deep GA with safe mutation, TRPO.

pub mod config;
pub mod safe_mutation;

pub use config::{AlgoConfig, AlgoSettings, ConfigError};
