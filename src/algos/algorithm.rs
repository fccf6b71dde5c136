//! The run contract (docs/extending.md): what every algorithm implements. The one driver
//! that owns the skeleton around it is `crate::run::driver`.
//!
//! An algorithm states its name, its settings type, its checkpoint state, how an
//! episode is charged, its search (a loop of steps with a `SafePoints::reach` between
//! two of them), the best policy and statistics it ends with, and its replay. The driver
//! (`run_algorithm`, beside the registry, and
//! `drive` (`run/driver.rs`)) does the rest the same way for all of them: the run
//! record's identity, the checkpoint file and resume, the recorder, the stop signal,
//! the record's `extra`, the final write and the checkpoint's removal.
//!
//! The search owns its loop, rather than the driver calling a `step`, because MCTSPO's
//! window search keeps leaves in flight on a scoped pool across its steps; what the
//! contract asks of every loop is that each step ends at a safe point, where everything
//! the rest of the run reads is in the state the closure returns.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use super::ReplayOutcome;
use super::settings::{AlgoSettings, RawSettings};
use crate::algos::bench_error::BenchError;
use crate::envs::{EnvConfig, Family};
pub(crate) use crate::run::Outcome;
use crate::run::RunError;
use crate::run::RunSpec;
use crate::run::driver::Run;
pub use crate::run::record::Identity;
use crate::run::record::RunRecord;
use crate::run::recorder::Count;

impl Identity {
    /// The identity of an algorithm whose directions come from the shared noise table and
    /// whose policy passes run this build's forward kernel.
    pub(crate) fn shared_noise_table() -> Identity {
        Identity {
            noise: crate::policy::noise_identity(),
            forward_kernel: crate::policy::forward_kernel(),
        }
    }
}

/// The authors' accounting for episode-based searches: under `--count nominal` every
/// episode is charged a full horizon however early it ended; under `real`, what ran.
pub(crate) fn horizon_when_nominal(count: Count, horizon: u64) -> Option<u64> {
    match count {
        Count::Nominal => Some(horizon),
        Count::Real => None,
    }
}

/// One policy-search algorithm, registered by one line in `algos/registry.rs`.
pub trait Algorithm {
    /// `--algo`, the record's `algo`, the run directory's prefix (`deep-ga`).
    const NAME: &'static str;
    /// How reports write it (`Deep GA`).
    const DISPLAY_NAME: &'static str;
    /// Its colour in figures, distinct from every other algorithm's.
    const COLOUR: (u8, u8, u8);
    /// Its hyperparameters, declared with `algo_settings!`.
    type Settings: AlgoSettings;
    /// Its part of a checkpoint (the recorder's part is the driver's).
    type State: Serialize + DeserializeOwned;

    /// What one episode is charged against the budget under `count` (`Some(horizon)`:
    /// a full horizon however early the episode ended; `None`: the steps that ran).
    /// Deliberately without a default: the record's `count` states this choice.
    fn charge(count: Count, horizon: u64) -> Option<u64>;

    /// The record's `config` object for these settings (every setting; an algorithm
    /// may add fixed facts a reader needs).
    fn config_json(settings: &Self::Settings) -> Map<String, Value> {
        settings.to_json()
    }

    /// The record's `noise` and `forward_kernel`; they enter the settings hash.
    fn identity() -> Identity;

    /// The family grid of `--preset table1` (each entry one config).
    fn table1_grid(family: Family) -> Vec<RawSettings>;

    /// The settings of `--preset quick` (usually one: the defaults).
    fn quick_grid(family: Family) -> Vec<RawSettings>;

    /// Searches until `run.recorder` is exhausted, on the thread pool the driver
    /// installed (`spec.threads` workers), going on from `resume` when a checkpoint was
    /// usable. It calls `run.recorder.mark_search_start()` once its setup is done (the
    /// record's `wall_s` is search time), `run.points.reach` between two steps, and
    /// `run.recorder.episode` for every episode. The result must depend on the seed alone, never on the
    /// thread count or on where it was resumed.
    fn search(
        spec: &RunSpec,
        settings: &Self::Settings,
        run: &mut Run<'_>,
        resume: Option<Self::State>,
    ) -> Result<Outcome, RunError>;

    /// Whether a state decoded from a checkpoint is one `search` can go on from for this
    /// run: every length, index and invariant it reads without checking. A state that
    /// fails is not used (one warning line; the run starts from zero). Deliberately
    /// without a default: a damaged payload whose checksum was recomputed reaches here.
    fn check_resume(
        spec: &RunSpec,
        settings: &Self::Settings,
        state: &Self::State,
    ) -> Result<(), String>;

    /// Reruns the best policy of a complete record of this algorithm (`record_path` is
    /// where it was read, for side files and messages).
    fn replay(
        record: &RunRecord,
        settings: &Self::Settings,
        env: &EnvConfig,
        record_path: &Path,
    ) -> Result<ReplayOutcome, RunError>;

    /// The best policy of a complete record of this algorithm as an actor (observation
    /// to action, the search's own forward pass): what `mctspo.load_policy` hands out.
    /// A stochastic policy gives its mean action.
    fn best_actor(
        record: &RunRecord,
        settings: &Self::Settings,
        env: &EnvConfig,
        record_path: &Path,
    ) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError>;

    /// `mctspo bench --what NAME` on one task: `key=value` lines through `emit`.
    fn bench(env: &EnvConfig, seconds: f64, emit: &mut dyn FnMut(&str)) -> Result<(), BenchError>;
}
