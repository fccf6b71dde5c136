//! The algorithms this build runs: one line each. Everything that lists algorithms
//! follows from this list: `--algo` and its flags, [`AlgoConfig`], the record's `algo`,
//! replay, the sweep presets' family grids, report order, figure colours and names, and
//! `bench --what`. A record of an algorithm not listed here still reads in every report
//! (its `algo` is a string); only `replay` refuses it.

use std::path::Path;

use serde_json::{Map, Value};

use super::ReplayOutcome;
use super::algorithm::Algorithm;
use super::run_algorithm::Configured;
use super::settings::{AlgoSettings, ConfigError, FlagDef, RawSettings};
use crate::algos::bench_error::BenchError;
use crate::envs::{EnvConfig, Family};
use crate::run::RunError;
use crate::run::record::RunRecord;
use crate::run::recorder::{Count, Progress, RunSummary};
use crate::run::{RunSpec, RunnableAlgorithm};

/// Declares [`Algo`] and [`AlgoConfig`] and their dispatch from `Variant => Type` lines,
/// `Type` an [`Algorithm`]. The order is the report order and the sweep order.
macro_rules! algorithms {
    ($($variant:ident => $ty:ty),+ $(,)?) => {
        /// An algorithm of this build (`--algo`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Algo {
            $(
                #[doc = concat!("The algorithm `", stringify!($ty), "` implements.")]
                $variant
            ),+
        }

        /// How many algorithms this build has.
        pub const ALGO_COUNT: usize = [$(stringify!($variant)),+].len();

        /// The algorithms' names in report order.
        pub const ALGO_NAMES: [&str; ALGO_COUNT] = [$(<$ty as Algorithm>::NAME),+];

        impl Algo {
            /// Every algorithm, in registry order.
            pub const ALL: [Algo; ALGO_COUNT] = [$(Algo::$variant),+];

            /// The `--algo` value.
            pub fn name(self) -> &'static str {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::NAME),+
                }
            }

            /// How reports write it (`Deep GA`).
            pub fn display_name(self) -> &'static str {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::DISPLAY_NAME),+
                }
            }

            /// Its colour in figures.
            pub fn colour(self) -> (u8, u8, u8) {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::COLOUR),+
                }
            }

            /// Its command-line flags.
            pub fn flags(self) -> &'static [FlagDef] {
                match self {
                    $(Algo::$variant => <<$ty as Algorithm>::Settings as AlgoSettings>::flags()),+
                }
            }

            /// What one episode is charged under `count` on a task of this horizon.
            pub fn charge(self, count: Count, horizon: u64) -> Option<u64> {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::charge(count, horizon)),+
                }
            }

            /// The family grid of `--preset table1`.
            pub fn table1_grid(self, family: Family) -> Vec<RawSettings> {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::table1_grid(family)),+
                }
            }

            /// The settings of `--preset quick`.
            pub fn quick_grid(self, family: Family) -> Vec<RawSettings> {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::quick_grid(family)),+
                }
            }

            /// `bench --what <name>` on one task.
            pub fn bench(
                self,
                env: &EnvConfig,
                seconds: f64,
                emit: &mut dyn FnMut(&str),
            ) -> Result<(), BenchError> {
                match self {
                    $(Algo::$variant => <$ty as Algorithm>::bench(env, seconds, emit)),+
                }
            }
        }

        /// One algorithm with its checked settings.
        #[derive(Clone, Debug, PartialEq)]
        pub enum AlgoConfig {
            $(
                #[doc = concat!("The settings of [`Algo::", stringify!($variant), "`].")]
                $variant(<$ty as Algorithm>::Settings)
            ),+
        }

        impl AlgoConfig {
            /// Fills defaults for `family` and checks every value. Flags of another
            /// algorithm are an error, so a typo'd sweep never silently runs the defaults.
            pub fn new(algo: Algo, family: Family, s: &RawSettings) -> Result<Self, ConfigError> {
                Ok(match algo {
                    $(Algo::$variant => AlgoConfig::$variant(
                        <<$ty as Algorithm>::Settings as AlgoSettings>::from_settings(family, s)?,
                    )),+
                })
            }

            /// The settings a run record states.
            pub fn from_record(
                algo: Algo,
                family: Family,
                config: &Map<String, Value>,
            ) -> Result<Self, ConfigError> {
                Ok(match algo {
                    $(Algo::$variant => AlgoConfig::$variant(
                        <<$ty as Algorithm>::Settings as AlgoSettings>::from_record(family, config)?,
                    )),+
                })
            }

            /// The algorithm these settings belong to.
            pub fn algo(&self) -> Algo {
                match self {
                    $(AlgoConfig::$variant(_) => Algo::$variant),+
                }
            }

            /// The algorithm's `--algo` value.
            pub fn algo_name(&self) -> &'static str {
                self.algo().name()
            }

            /// The run's config label: the family's grid settings, then
            /// `_<key><value>` for every other setting that differs from its default.
            pub fn label(&self, family: Family) -> String {
                RunnableAlgorithm::label(self, family)
            }

            /// The record's `config` object: every setting, defaults included, keyed by
            /// flag name with `-` as `_`.
            pub fn to_json(&self) -> Map<String, Value> {
                self.settings_json()
            }

            /// The best policy of `record` (which these settings came from) as an actor.
            pub fn best_actor(
                &self,
                record: &RunRecord,
                env: &EnvConfig,
                path: &Path,
            ) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
                match self {
                    $(AlgoConfig::$variant(s) => <$ty as Algorithm>::best_actor(record, s, env, path)),+
                }
            }

            /// Reruns the best policy of `record`, which these settings came from.
            pub fn replay(
                &self,
                record: &RunRecord,
                env: &EnvConfig,
                path: &Path,
            ) -> Result<ReplayOutcome, RunError> {
                match self {
                    $(AlgoConfig::$variant(s) => <$ty as Algorithm>::replay(record, s, env, path)),+
                }
            }
        }

        /// The run layer reaches the algorithm through this; each arm is the one
        /// algorithm's [`Configured`] settings.
        impl RunnableAlgorithm for AlgoConfig {
            fn name(&self) -> &'static str {
                self.algo().name()
            }

            fn label(&self, family: Family) -> String {
                match self {
                    $(AlgoConfig::$variant(s) => Configured::<$ty>::new(s).label(family)),+
                }
            }

            fn settings_json(&self) -> Map<String, Value> {
                match self {
                    $(AlgoConfig::$variant(s) => Configured::<$ty>::new(s).settings_json()),+
                }
            }

            fn charge(&self, count: Count, horizon: u64) -> Option<u64> {
                self.algo().charge(count, horizon)
            }

            fn search_run(
                &self,
                spec: &RunSpec,
                progress: &dyn Progress,
            ) -> Result<RunSummary, RunError> {
                match self {
                    $(AlgoConfig::$variant(s) => Configured::<$ty>::new(s).search_run(spec, progress)),+
                }
            }
        }
    };
}

algorithms! {
    Mctspo => super::mctspo::runner::MctspoAlgorithm,
    DeepGa => super::deep_ga::DeepGaAlgorithm,
    Trpo => super::trpo::TrpoAlgorithm,
    OpenAiEs => super::openai_es::OpenAiEsAlgorithm,
    NoveltySearch => super::novelty_search::NoveltySearchAlgorithm,
}

/// Every algorithm flag once (a flag two algorithms share is listed once), in the order
/// the algorithms declare them.
pub fn all_flags() -> Vec<(FlagDef, Vec<&'static str>)> {
    let mut out: Vec<(FlagDef, Vec<&'static str>)> = Vec::new();
    for algo in Algo::ALL {
        for f in algo.flags() {
            match out.iter_mut().find(|(g, _)| g.flag == f.flag) {
                Some((_, algos)) => algos.push(algo.name()),
                None => out.push((*f, vec![algo.name()])),
            }
        }
    }
    out
}

impl Algo {
    /// The algorithm named `name`, if this build has it.
    pub fn parse(name: &str) -> Option<Algo> {
        Algo::ALL.into_iter().find(|a| a.name() == name)
    }
}

impl std::fmt::Display for Algo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl clap::ValueEnum for Algo {
    fn value_variants<'a>() -> &'a [Self] {
        &Algo::ALL
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_colours_and_display_names_are_distinct() {
        for (i, a) in Algo::ALL.iter().enumerate() {
            for b in &Algo::ALL[i + 1..] {
                assert_ne!(a.name(), b.name());
                assert_ne!(a.display_name(), b.display_name());
                assert_ne!(a.colour(), b.colour(), "{a} and {b}");
            }
            assert_eq!(Algo::parse(a.name()), Some(*a));
            assert_eq!(ALGO_NAMES[i], a.name());
        }
        assert_eq!(Algo::parse("no-such-algorithm"), None);
    }

    #[test]
    fn every_algorithm_has_a_quick_and_a_table1_setting_it_accepts() {
        for a in Algo::ALL {
            for family in [Family::Classic, Family::Mujoco] {
                let quick = a.quick_grid(family);
                let table1 = a.table1_grid(family);
                assert!(!quick.is_empty() && !table1.is_empty(), "{a}");
                for s in quick.iter().chain(&table1) {
                    AlgoConfig::new(a, family, s).unwrap_or_else(|e| panic!("{a}: {e}"));
                }
            }
        }
    }
}
