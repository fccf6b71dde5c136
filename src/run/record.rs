//! The run record, `trial-<k>.json`: one type, written by the recorder and read by
//! `table`, `plot`, `check`, sweep resume and `replay` (docs/design.md §3).
//!
//! Every key docs/outputs.md documents is a field here, so renaming one is a compile
//! error rather than a silent change of the format. Keys this build does not
//! know (an algorithm's counters, or keys a later build adds) are kept in `extra` and
//! written back unchanged. Records written before a key existed still read: a record
//! without `count` was charged the env steps that ran (`real`), one without
//! `real_env_steps` ran exactly its `env_steps`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// Whether a run finished.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// In progress, or interrupted: the numbers are partial.
    Running,
    /// Ran to its budget. Only complete runs are averaged, checked, plotted or replayed.
    Complete,
    /// Ended without a result worth reporting (every episode diverged, say).
    Failed,
}

impl Status {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Complete => "complete",
            Status::Failed => "failed",
        }
    }
}

/// How env steps are charged against the budget (`--count`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Count {
    /// The authors' accounting: every episode MCTSPO or Deep GA runs is charged one
    /// horizon, however early it ended; TRPO's batches are charged the steps that ran.
    #[default]
    Nominal,
    /// Every env step that ran is charged, and nothing else.
    Real,
}

impl Count {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Count::Nominal => "nominal",
            Count::Real => "real",
        }
    }
    /// What a record written before `count` existed was charged.
    fn legacy() -> Count {
        Count::Real
    }
}

/// Enough to rebuild the best policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BestPolicy {
    /// MCTSPO and Deep GA: the fold of `(seed, magnitude)` steps from the root.
    SeedChain {
        /// Which search built the chain.
        kind: SeedChainKind,
        /// The `(seed, magnitude)` steps from the root, in order.
        chain: Vec<(u32, f64)>,
        /// The chain's depth in the search tree.
        depth: usize,
        /// MCTSPO: the tree node that holds it.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        node: Option<usize>,
    },
    /// MCTSPO with the gradient rollout (docs/algorithms.md §2.9): the exact parameters
    /// of the best episode's policy in a side file beside the record. Listed before
    /// `ParamsFile`, which would read it too (this one has `policy` and `node`).
    RolloutParamsFile {
        /// The side file's name, beside the record.
        params_file: String,
        /// `deterministic`: the file holds a deterministic MLP and the episode is its
        /// noise-free one; `gaussian`: a Gaussian MLP (mean network, then log-std) whose
        /// episode drew TRPO's action noise of (run seed, `iteration`, `episode`).
        policy: RolloutPolicy,
        /// The tree node whose evaluation (or refill) ran the episode.
        node: usize,
        /// A `gaussian` episode's noise key: its TRPO iteration.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        iteration: Option<u64>,
        /// A `gaussian` episode's noise key: its index in the iteration's batch.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        episode: Option<u64>,
    },
    /// TRPO: the parameters in a side file beside the record, and which sampled episode
    /// of which iteration scored the best return.
    ParamsFile {
        /// The side file's name, beside the record.
        params_file: String,
        /// The iteration.
        iteration: u64,
        /// The episode within the iteration.
        episode: u64,
    },
}

/// Which policy a [`BestPolicy::RolloutParamsFile`] holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RolloutPolicy {
    /// The deterministic MLP, run noise-free.
    Deterministic,
    /// TRPO's Gaussian MLP, run with the recorded action noise.
    Gaussian,
}

/// The tag `"kind": "seed_chain"` of a seed chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedChainKind {
    SeedChain,
}

impl BestPolicy {
    pub(crate) fn seed_chain(
        chain: impl IntoIterator<Item = (u32, f32)>,
        node: Option<usize>,
    ) -> Self {
        let chain: Vec<(u32, f64)> = chain.into_iter().map(|(s, m)| (s, f64::from(m))).collect();
        BestPolicy::SeedChain { kind: SeedChainKind::SeedChain, depth: chain.len(), chain, node }
    }
}

/// What a run was asked to do: the record's leading keys, as the caller hands them to
/// the recorder (`RunInfo`) and the record states them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSetup {
    /// The env label (`mountain-car`, or `mountain-car@power=0.002`).
    pub env: String,
    /// The algorithm's name (`mctspo`, or a Python method's own), kept as text so a
    /// record of an algorithm this build does not have still reads.
    pub algo: String,
    /// The config label (the settings that vary in the grid).
    pub config_label: String,
    /// Every algorithm setting, defaults included, plus the env params and (for a run on
    /// another MJCF file) `model`, the file's absolute path.
    pub config: Map<String, Value>,
    /// The trial index.
    pub trial: u32,
    /// The run seed.
    pub seed: u32,
    /// The step budget, in charged env steps.
    pub budget: u64,
    /// Worker threads the run used.
    #[serde(default)]
    pub threads: usize,
}

impl RunSetup {
    /// Where this run lives.
    pub fn location(&self) -> RunLocation {
        RunLocation::new(&self.env, &self.algo, &self.config_label, self.trial)
    }
}

/// What a record states about where its randomness and its floats come from: replay is
/// exact only where both match this build's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    /// The record's `noise`: the direction source (noise table, action-noise streams).
    pub noise: Value,
    /// The record's `forward_kernel`: which arithmetic the policy passes ran.
    pub forward_kernel: String,
}

/// One run's `trial-<k>.json`. Flattened parts write their keys at their own position,
/// so the key order is this declaration order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// What the run was asked to do: env, algorithm, settings, trial, seed, budget.
    #[serde(flatten)]
    pub setup: RunSetup,
    pub(crate) version: String,
    pub(crate) git_commit: String,
    /// `running`, `complete` or `failed`.
    pub status: Status,
    /// How episodes were charged against the budget.
    #[serde(default = "Count::legacy")]
    pub count: Count,
    /// The env steps charged against the budget: the curve's x axis.
    pub env_steps: u64,
    /// The env.step calls that ran (equal to `env_steps` under `--count real`).
    #[serde(default)]
    pub(crate) real_env_steps: Option<u64>,
    /// Episodes that ran.
    pub episodes: u64,
    pub(crate) wall_s: f64,
    /// `None` before any episode ended.
    pub best_return: Option<f64>,
    /// The best episode ended on the task's goal; absent in records written before the
    /// recorder knew (the reports read their success from `best_return` and the curve:
    /// `infer_legacy_goals` in src/report/records.rs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_reached_goal: Option<bool>,
    /// Charged env steps when the first goal episode was counted; `null` when none was
    /// (and in older records, which cannot tell).
    #[serde(default)]
    pub first_goal_env_steps: Option<u64>,
    /// Episodes whose observations went non-finite and were reset.
    pub nan_resets: u64,
    /// Episodes cut short by another engine warning (a full contact buffer, say).
    #[serde(default)]
    pub(crate) engine_warnings: u64,
    /// The algorithm's noise source and forward kernel.
    #[serde(flatten)]
    pub identity: Identity,
    /// What rebuilds the best policy; `None` before any episode ended.
    pub best_policy: Option<BestPolicy>,
    /// Why a `failed` run stopped (the error's message); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Algorithm-specific counters (tree size, failed line searches, ...).
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// Why a record file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordReadError {
    #[error("cannot read {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: not a valid run record: {source}", path.display())]
    Json { path: PathBuf, source: serde_json::Error },
}

impl RunRecord {
    /// Reads and parses the record at `path`.
    pub fn read(path: &Path) -> Result<RunRecord, RecordReadError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| RecordReadError::Io { path: path.to_path_buf(), source })?;
        serde_json::from_str(&text)
            .map_err(|source| RecordReadError::Json { path: path.to_path_buf(), source })
    }

    /// The record as pretty-printed JSON, as it is written to disk.
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("a run record serialises")
    }

    /// Where this record's run lives.
    pub(crate) fn location(&self) -> RunLocation {
        self.setup.location()
    }

    /// The env steps that ran.
    pub fn real_env_steps(&self) -> u64 {
        self.real_env_steps.unwrap_or(self.env_steps)
    }
}

/// The header line of every curve file (`trial-<k>.csv`): its columns, in this order.
pub(crate) const CSV_HEADER: &str = "env,algo,config,trial,env_steps,episodes,best_return,wall_s";

/// Whether a `--configs` entry `wanted` names `config` of `algo`: the label, or
/// `algo-label` as in a run's directory (`sweep`, `table` and `plot` read entries alike).
pub(crate) fn config_named(wanted: &str, algo: &str, config: &str) -> bool {
    wanted == config || wanted.strip_prefix(algo).and_then(|r| r.strip_prefix('-')) == Some(config)
}

/// Which run a file belongs to, and the one place that knows the output layout:
/// `<out>/<env>/<algo>-<config>/trial-<k>.{json,csv,params.bin}`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RunLocation {
    pub(crate) env: String,
    pub(crate) algo: String,
    pub(crate) config: String,
    pub(crate) trial: u32,
}

impl RunLocation {
    pub(crate) fn new(env: &str, algo: &str, config: &str, trial: u32) -> Self {
        RunLocation {
            env: env.to_string(),
            algo: algo.to_string(),
            config: config.to_string(),
            trial,
        }
    }
    /// `<env>/<algo>-<config>` relative to the output directory.
    pub(crate) fn relative_dir(&self) -> PathBuf {
        Path::new(&self.env).join(format!("{}-{}", self.algo, self.config))
    }
    pub(crate) fn dir(&self, out: &Path) -> PathBuf {
        out.join(self.relative_dir())
    }
    fn file(&self, out: &Path, suffix: &str) -> PathBuf {
        self.dir(out).join(self.file_name(suffix))
    }
    /// `trial-<k><suffix>`.
    pub(crate) fn file_name(&self, suffix: &str) -> String {
        format!("trial-{}{suffix}", self.trial)
    }
    pub(crate) fn json_path(&self, out: &Path) -> PathBuf {
        self.file(out, ".json")
    }
    pub(crate) fn csv_path(&self, out: &Path) -> PathBuf {
        self.file(out, ".csv")
    }
    pub(crate) fn params_path(&self, out: &Path) -> PathBuf {
        self.file(out, ".params.bin")
    }
    /// The checkpoint a run in progress writes (`checkpoint_file`).
    pub fn checkpoint_path(&self, out: &Path) -> PathBuf {
        self.file(out, ".ckpt")
    }
    /// The claim a process holds while it runs this run.
    pub(crate) fn claim_path(&self, out: &Path) -> PathBuf {
        self.file(out, ".claim")
    }
    /// The record's path relative to the output directory, which a record found under
    /// a directory must end with.
    pub(crate) fn relative_json(&self) -> PathBuf {
        self.relative_dir().join(self.file_name(".json"))
    }
    /// `env algo-config trial-k`: how notes name a run (no path).
    pub fn name(&self) -> String {
        format!("{} {}-{} trial-{}", self.env, self.algo, self.config, self.trial)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_env_then_algo_config_then_trial() {
        let loc = RunLocation {
            env: "mountain-car@power=0.002".into(),
            algo: "deep-ga".into(),
            config: "p100".into(),
            trial: 3,
        };
        let out = Path::new("/o");
        assert_eq!(
            loc.json_path(out),
            Path::new("/o/mountain-car@power=0.002/deep-ga-p100/trial-3.json")
        );
        assert_eq!(
            loc.csv_path(out),
            Path::new("/o/mountain-car@power=0.002/deep-ga-p100/trial-3.csv")
        );
        assert_eq!(
            loc.params_path(out),
            Path::new("/o/mountain-car@power=0.002/deep-ga-p100/trial-3.params.bin")
        );
        assert_eq!(loc.name(), "mountain-car@power=0.002 deep-ga-p100 trial-3");
    }

    #[test]
    fn best_policies_round_trip_in_both_forms() {
        for p in [
            BestPolicy::seed_chain([(7, 0.5f32), (9, -0.25)], Some(4)),
            BestPolicy::seed_chain([(1, 1.0f32)], None),
            BestPolicy::ParamsFile {
                params_file: "trial-0.params.bin".into(),
                iteration: 3,
                episode: 1,
            },
        ] {
            let text = serde_json::to_string(&p).unwrap();
            assert_eq!(serde_json::from_str::<BestPolicy>(&text).unwrap(), p, "{text}");
        }
        let text = serde_json::to_string(&BestPolicy::seed_chain([(7, 0.5f32)], None)).unwrap();
        assert_eq!(text, r#"{"kind":"seed_chain","chain":[[7,0.5]],"depth":1}"#);
    }

    #[test]
    fn a_record_reads_and_writes_back_byte_for_byte() {
        // The flattened parts (setup, identity, extra) keep every key at its place: the
        // text a reader writes back is the text the recorder wrote.
        let text = r#"{
  "env": "acrobot",
  "algo": "mctspo",
  "config_label": "k0.5_a0.5_c1.414",
  "config": {
    "horizon": 100.0,
    "k": 0.5,
    "n_ca": 4
  },
  "trial": 1,
  "seed": 1,
  "budget": 20000,
  "threads": 2,
  "version": "0.1.0",
  "git_commit": "unknown",
  "status": "failed",
  "count": "nominal",
  "env_steps": 300,
  "real_env_steps": 123,
  "episodes": 3,
  "wall_s": 0.25,
  "best_return": null,
  "best_reached_goal": false,
  "first_goal_env_steps": null,
  "nan_resets": 3,
  "engine_warnings": 0,
  "noise": {
    "kind": "shared-table",
    "len": 4194304
  },
  "forward_kernel": "scalar",
  "best_policy": null,
  "error": "every episode diverged",
  "iterations": 3,
  "tree_nodes": 4
}"#;
        let record: RunRecord = serde_json::from_str(text).unwrap();
        assert_eq!(record.to_json_pretty(), text);
        assert_eq!(record.location().name(), "acrobot mctspo-k0.5_a0.5_c1.414 trial-1");
        assert_eq!(record.extra.keys().collect::<Vec<_>>(), ["iterations", "tree_nodes"]);
    }
}
