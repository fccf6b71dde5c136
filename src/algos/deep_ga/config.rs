//! Deep GA's settings (`--algo deep-ga`).

use crate::algos::settings::{
    Check, ConfigError, MAX_ITERATIONS_SETTING, algo_settings, hidden_activation_setting,
};

/// The largest population a run accepts: beyond it the buffers would not fit in memory.
pub const MAX_POPULATION: usize = 1_000_000;

algo_settings! {
    /// Deep GA with safe mutation (`--algo deep-ga`).
    pub struct DeepGaConfig for "deep-ga" {
        population: usize = |_| 100, flag "population", label Label::Grid("p"),
            check Check::Count { min: 2, max: MAX_POPULATION },
            default_help "100",
            help "Deep GA population, 2 to 1000000 (refused up front if it would not fit in memory).";
        truncation: usize = |_| 20, flag "truncation", label Label::IfChanged("trunc"),
            check Check::Count { min: 1, max: MAX_POPULATION },
            default_help "20", help "Deep GA truncation size (parents per generation).";
        elites: usize = |_| 3, flag "elites", label Label::IfChanged("elites"),
            check Check::Count { min: 0, max: MAX_POPULATION },
            default_help "3", help "Deep GA elites kept unmutated.";
        dmax: f64 = |_| 1.0, flag "dmax", label Label::IfChanged("dmax"), check Check::Positive,
            default_help "1.0", help "Safe-mutation divergence bound Dmax.";
        episodes_per_eval: usize = |_| 1, flag "episodes-per-eval", label Label::IfChanged("epe"),
            check Check::Count { min: 1, max: MAX_ITERATIONS_SETTING },
            default_help "1; the authors' argparser reads 5", help "Deep GA episodes per evaluation.";
        shared hidden_activation_setting;
    }
}

impl DeepGaConfig {
    fn check_together(&self) -> Result<(), ConfigError> {
        if self.truncation > self.population {
            return Err(ConfigError::OutOfRange {
                flag: "truncation",
                value: self.truncation.to_string(),
                expected: format!("a whole number in [1, population = {}]", self.population),
            });
        }
        if self.elites > self.truncation {
            return Err(ConfigError::OutOfRange {
                flag: "elites",
                value: self.elites.to_string(),
                expected: format!("a whole number in [0, truncation = {}]", self.truncation),
            });
        }
        Ok(())
    }
}
