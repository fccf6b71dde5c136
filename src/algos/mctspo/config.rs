//! MCTSPO's settings (`--algo mctspo`).

use crate::algos::settings::{
    Check, ConfigError, MAX_ITERATIONS_SETTING, Q0, algo_settings, by_family, choice_setting,
    hidden_activation_setting,
};

/// What a new leaf's rollout does before its value is taken (docs/algorithms.md §2.9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RolloutKind {
    /// The paper's rollout: one episode of the leaf's own policy, no mutation.
    None,
    /// `--rollout-iterations` TRPO iterations from the leaf's parameters as the mean of a
    /// Gaussian policy; the value is a noise-free episode of the improved mean.
    Gradient,
}

impl RolloutKind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            RolloutKind::None => "none",
            RolloutKind::Gradient => "gradient",
        }
    }
}

/// What a gradient rollout's improved parameters become.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RolloutKeep {
    /// Only the node's value: the node keeps its own policy, which its children mutate.
    Value,
    /// The node's policy: the improved mean replaces it, and its children mutate that.
    Policy,
}

impl RolloutKeep {
    pub(crate) fn name(self) -> &'static str {
        match self {
            RolloutKeep::Value => "value",
            RolloutKeep::Policy => "policy",
        }
    }
}

choice_setting!(RolloutKind, "none or gradient", ["none" => RolloutKind::None, "gradient" => RolloutKind::Gradient]);
choice_setting!(RolloutKeep, "value or policy", ["value" => RolloutKeep::Value, "policy" => RolloutKeep::Policy]);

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
        rollout: RolloutKind = |_| RolloutKind::None, flag "rollout", label Label::Optional("ro"),
            check Check::Any, default_help "none: the paper's no-mutation rollout",
            help "MCTSPO leaf rollout: none (one episode of the leaf) or gradient (TRPO iterations from the leaf).";
        rollout_iterations: usize = |_| 1, flag "rollout-iterations", label Label::Optional("ri"),
            check Check::Count { min: 1, max: MAX_ITERATIONS_SETTING },
            default_help "1", help "MCTSPO gradient rollout: TRPO iterations per new leaf.";
        rollout_keep: RolloutKeep = |_| RolloutKeep::Value, flag "rollout-keep",
            label Label::Optional("keep"), check Check::Any, default_help "value",
            help "MCTSPO gradient rollout: keep the improved value only, or the improved policy as the node's.";
        rollout_episodes: usize = |_| 10, flag "rollout-episodes", label Label::Optional("re"),
            check Check::Count { min: 1, max: MAX_ITERATIONS_SETTING },
            default_help "10 (TRPO's classic batch at horizon 100)",
            help "MCTSPO gradient rollout: episodes sampled per TRPO iteration.";
        rollout_max_kl: f64 = |_| 0.1, flag "rollout-max-kl", label Label::Optional("rkl"),
            check Check::Positive, default_help "0.1",
            help "MCTSPO gradient rollout: TRPO max KL per iteration.";
    }
}

impl MctspoConfig {
    /// The gradient rollout's own flags need `--rollout gradient`, and runs one leaf at a
    /// time (its TRPO sampling already fills the run's threads).
    fn check_together(&self) -> Result<(), ConfigError> {
        if self.rollout == RolloutKind::Gradient {
            if self.parallel_leaves != 1 {
                return Err(ConfigError::Conflict {
                    message: format!(
                        "--parallel-leaves {} does not apply with --rollout gradient (its leaves run one at a time; their TRPO sampling uses --threads)",
                        self.parallel_leaves
                    ),
                });
            }
            return Ok(());
        }
        let d = Self::defaults(crate::envs::Family::Classic);
        let given = [
            ("rollout-iterations", self.rollout_iterations != d.rollout_iterations),
            ("rollout-keep", self.rollout_keep != d.rollout_keep),
            ("rollout-episodes", self.rollout_episodes != d.rollout_episodes),
            ("rollout-max-kl", self.rollout_max_kl != d.rollout_max_kl),
        ];
        match given.iter().find(|(_, changed)| *changed) {
            Some((flag, _)) => Err(ConfigError::Conflict {
                message: format!("--{flag} applies only with --rollout gradient"),
            }),
            None => Ok(()),
        }
    }

    /// Whether new leaves take the gradient rollout.
    pub(crate) fn gradient_rollout(&self) -> bool {
        self.rollout == RolloutKind::Gradient
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Family;

    #[test]
    fn optional_settings_have_one_default_for_both_families() {
        let (c, m) =
            (MctspoConfig::defaults(Family::Classic), MctspoConfig::defaults(Family::Mujoco));
        assert_eq!(
            (c.rollout, c.rollout_iterations, c.rollout_keep, c.rollout_episodes, c.rollout_max_kl),
            (m.rollout, m.rollout_iterations, m.rollout_keep, m.rollout_episodes, m.rollout_max_kl)
        );
        // A default run's config holds none of them.
        let keys: Vec<String> = c.to_json().keys().cloned().collect();
        assert!(keys.iter().all(|k| !k.starts_with("rollout")), "{keys:?}");
    }
}
