//! TRPO's settings (`--algo trpo`).

use crate::algos::settings::{
    Check, ConfigError, MAX_ITERATIONS_SETTING, algo_settings, by_family,
};

/// The largest batch a run accepts: beyond it the buffers would not fit in memory.
pub const MAX_TRPO_BATCH: usize = 10_000_000;

algo_settings! {
    /// TRPO (`--algo trpo`).
    pub struct TrpoConfig for "trpo" {
        max_kl: f64 = |_| 0.1, flag "max-kl", label Label::Grid("kl"), check Check::Positive,
            default_help "0.1", help "TRPO max KL per update.";
        batch: usize = by_family(1000, 5000), flag "batch", label Label::IfChanged("batch"),
            check Check::Count { min: 1, max: MAX_TRPO_BATCH },
            default_help "1000 classic, 5000 MuJoCo", help "TRPO batch in env steps.";
        cg_iters: usize = |_| 10, flag "cg-iters", label Label::IfChanged("cg"),
            check Check::Count { min: 1, max: MAX_ITERATIONS_SETTING },
            default_help "10", help "TRPO conjugate-gradient iterations.";
        discount: f64 = |_| 0.99, flag "discount", label Label::IfChanged("gamma"),
            check Check::UnitOpenClosed, default_help "0.99", help "TRPO discount gamma.";
        gae_lambda: f64 = |_| 1.0, flag "gae-lambda", label Label::IfChanged("lambda"),
            check Check::UnitClosed, default_help "1.0", help "TRPO GAE lambda.";
    }
}

impl TrpoConfig {
    fn check_together(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}
