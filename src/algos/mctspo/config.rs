//! MCTSPO's settings (`--algo mctspo`).

use crate::algos::settings::{
    Check, ConfigError, Q0, algo_settings, by_family, hidden_activation_setting,
};

/// The largest sizes a run accepts: beyond them buffers would not fit in memory, or a
/// single step would outlast any budget.
pub(crate) const MAX_CANDIDATE_SLOTS: usize = 1024;
pub(crate) const MAX_PARALLEL_LEAVES: usize = 1024;

algo_settings! {
    /// MCTSPO (`--algo mctspo`).
    pub struct MctspoConfig for "mctspo" {
        k: f64 = |_| 0.5, flag "k", label Label::Grid("k"), check Check::Positive,
            default_help "0.5", help "MCTSPO widening coefficient k: widen while |A(s)| < k N(s)^alpha.";
        alpha: f64 = |_| 0.5, flag "alpha", label Label::Grid("a"), check Check::UnitOpenClosed,
            default_help "0.5", help "MCTSPO widening exponent alpha in (0, 1].";
        c: f64 = by_family(1.414, 10.0), flag "c", label Label::Grid("c"), check Check::NonNegative,
            default_help "1.414 classic, 10 MuJoCo", help "MCTSPO UCB exploration constant.";
        dmax: f64 = |_| 1.0, flag "dmax", label Label::IfChanged("dmax"), check Check::Positive,
            default_help "1.0", help "Safe-mutation divergence bound Dmax.";
        n_ca: usize = |_| 4, flag "n-ca", label Label::IfChanged("nca"),
            check Check::Count { min: 1, max: MAX_CANDIDATE_SLOTS },
            default_help "4", help "MCTSPO candidate actions computed per node.";
        q0: Q0 = |_| Q0::Zero, flag "q0", label Label::IfChanged("q0"), check Check::Any,
            default_help "zero", help "MCTSPO initial edge value: zero (paper-era code) or neg-inf (2021 code).";
        shared hidden_activation_setting;
        parallel_leaves: usize = |_| 1, flag "parallel-leaves", label Label::IfChanged("pl"),
            check Check::Count { min: 1, max: MAX_PARALLEL_LEAVES },
            default_help "1: the paper's sequential search", help "MCTSPO leaves evaluated at once.";
    }
}

impl MctspoConfig {
    fn check_together(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}
