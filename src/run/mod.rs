//! One run, from its spec to its files: what a run is ([`RunSpec`]), the driver every
//! algorithm runs under (`driver`), the recorder that counts and writes the curve
//! ([`recorder`]), the record it leaves (`record`: `trial-<k>.json` and where a run's
//! files go), its checkpoint file ([`checkpoint_file`]) and safe points (`safe_point`),
//! and the process's stop request ([`stop`]). The algorithms sit above this
//! layer (docs/design.md §1), and so do grids of runs (the sweep).

pub(crate) mod background_writer;
pub mod checkpoint_file;
pub(crate) mod config_error;
pub(crate) mod driver;
pub(crate) mod error;
pub(crate) mod outcome;
pub(crate) mod record;
pub mod recorder;
pub(crate) mod runnable;
pub(crate) mod safe_point;
pub(crate) mod scanned_run;

use std::path::{Path, PathBuf};

use serde_json::Value;

pub use config_error::ConfigError;
pub use error::RunError;
// The process's stop request sits below every layer (stderr sets it on a closed pipe);
// runs read it at their safe points.
pub use crate::stop;
pub(crate) use outcome::Outcome;
pub(crate) use runnable::RunnableAlgorithm;

use crate::envs::{EnvConfig, Family};
use record::Status;
use recorder::{Count, Identity, Progress, RunInfo, RunSetup, RunSummary};

/// The paper's budgets (its figure axes): 5e6 env steps classic, 2e7 MuJoCo.
pub(crate) fn default_budget(family: Family) -> u64 {
    match family {
        Family::Classic => 5_000_000,
        Family::Mujoco => 20_000_000,
    }
}

/// Everything one run needs but its algorithm: the task, the budget, the trial and the
/// run-level settings that never enter the config label. The algorithm and its settings
/// travel beside it as a `RunnableAlgorithm` (the algorithms sit above this layer).
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// The task and its parameters.
    pub env: EnvConfig,
    /// The env-step cap, checked between episodes, in charged steps.
    pub steps: u64,
    /// How episodes are charged against `steps`.
    pub count: Count,
    /// The run seed every random stream derives from.
    pub seed: u32,
    /// The trial index (names the run's files).
    pub trial: u32,
    /// Worker threads (never changes the result).
    pub threads: usize,
    /// The directory the run's record, curve and checkpoint go to.
    pub out: PathBuf,
    /// Search time between checkpoints; `None` turns them off. Run-level: in no label,
    /// config or settings hash.
    pub checkpoint_every: Option<std::time::Duration>,
}

impl RunSpec {
    /// A measurement's run (`mctspo bench`): seed and trial 0, one thread, real steps
    /// counted, no checkpoints, files under `out` (a scratch directory).
    pub(crate) fn for_bench(env: &EnvConfig, steps: u64, out: &Path) -> RunSpec {
        RunSpec {
            env: env.clone(),
            steps,
            count: Count::Real,
            seed: 0,
            trial: 0,
            threads: 1,
            out: out.to_path_buf(),
            checkpoint_every: None,
        }
    }

    /// The algorithm's label, with `_countreal` when the count is not the default.
    pub(crate) fn config_label(&self, algo: &dyn RunnableAlgorithm) -> String {
        let mut label = algo.label(self.env.spec.family);
        if self.count != Count::Nominal {
            label.push_str("_count");
            label.push_str(self.count.name());
        }
        label
    }

    /// What one episode is charged: each algorithm states it (`Algorithm::charge`);
    /// `None` charges the steps that ran.
    pub(crate) fn charge_per_episode(&self, algo: &dyn RunnableAlgorithm) -> Option<u64> {
        algo.charge(self.count, self.env.horizon() as u64)
    }

    /// Where this run's files go.
    pub fn location(&self, algo: &dyn RunnableAlgorithm) -> crate::run::recorder::RunLocation {
        crate::run::recorder::RunLocation::new(
            &self.env.label(),
            algo.name(),
            &self.config_label(algo),
            self.trial,
        )
    }

    /// The SHA-256 of everything that decides this run's numbers (docs/design.md §5
    /// "Checkpoints"): a checkpoint written under another hash is refused.
    pub(crate) fn settings_hash(
        &self,
        algo: &dyn RunnableAlgorithm,
        noise: &Value,
        forward_kernel: &str,
    ) -> Result<[u8; 32], RunError> {
        let mut h = crate::run::checkpoint_file::SettingsHash::default();
        let config = Value::Object(self.config_json(algo)).to_string();
        let model = self.env.model_bytes()?;
        h.part("env", self.env.label().as_bytes())
            .part("algo", algo.name().as_bytes())
            .part("config", config.as_bytes())
            .part("model", model.as_deref().unwrap_or(b""))
            .part("seed", &self.seed.to_le_bytes())
            .part("trial", &self.trial.to_le_bytes())
            .part("budget", &self.steps.to_le_bytes())
            .part("count", self.count.name().as_bytes())
            .part("noise", noise.to_string().as_bytes())
            .part("forward_kernel", forward_kernel.as_bytes());
        Ok(h.finish())
    }

    /// This run's checkpoint file, at `--checkpoint-every`.
    pub(crate) fn checkpointer(
        &self,
        algo: &dyn RunnableAlgorithm,
        noise: &Value,
        forward_kernel: &str,
    ) -> Result<crate::run::checkpoint_file::Checkpointer, RunError> {
        Ok(crate::run::checkpoint_file::Checkpointer::new(
            self.location(algo).checkpoint_path(&self.out),
            self.settings_hash(algo, noise, forward_kernel)?,
            self.checkpoint_every,
        ))
    }

    /// The run record's setup, with the algorithm's direction or noise source and forward
    /// kernel.
    pub(crate) fn run_info(&self, algo: &dyn RunnableAlgorithm, identity: Identity) -> RunInfo {
        RunInfo {
            setup: RunSetup {
                env: self.env.label(),
                algo: algo.name().to_string(),
                config_label: self.config_label(algo),
                config: self.config_json(algo),
                trial: self.trial,
                seed: self.seed,
                budget: self.steps,
                threads: self.threads,
            },
            identity,
            count: self.count,
            charge_per_episode: self.charge_per_episode(algo),
        }
    }

    /// The JSON `config` object: every algorithm setting plus the env params, and the
    /// model file's absolute path for a run on another MJCF file.
    pub(crate) fn config_json(
        &self,
        algo: &dyn RunnableAlgorithm,
    ) -> serde_json::Map<String, Value> {
        let mut m = algo.settings_json();
        for (k, v) in self.env.params() {
            m.insert(k.clone(), serde_json::json!(v));
        }
        if let Some(model) = &self.env.model {
            m.insert("model".into(), serde_json::json!(model.display().to_string()));
        }
        m
    }
}

/// Runs one (env, algo, config, trial) to its budget, writing the curve and the record.
pub fn run(
    spec: &RunSpec,
    algo: &dyn RunnableAlgorithm,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    if spec.steps == 0 {
        return Err(RunError::ZeroBudget(0));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.threads.max(1))
        .build()
        .map_err(|e| RunError::ThreadPool { threads: spec.threads, message: e.to_string() })?;
    let result = pool.install(|| algo.search_run(spec, progress));
    if let Err(e) = &result
        && !matches!(e, RunError::Stopped { .. })
    {
        mark_failed(&spec.location(algo).json_path(&spec.out), &e.to_string());
    }
    result
}

/// Rewrites the record a run left behind when it ended on an error: `failed`, with the
/// error's message, so no sweep takes it for a run in flight. The checkpoint and curve
/// stay (`--retry-failed` resumes from them). Best effort: the error itself is what the
/// caller reports, and a record that cannot be rewritten still says `running`.
fn mark_failed(json_path: &Path, message: &str) {
    let Ok(mut record) = crate::run::record::RunRecord::read(json_path) else { return };
    let unexplained_failure = record.status == Status::Failed && record.error.is_none();
    if record.status != Status::Running && !unexplained_failure {
        return;
    }
    record.status = Status::Failed;
    // A failed run states no result (as the recorder writes it).
    record.best_return = None;
    record.error = Some(message.to_string());
    let _ = crate::run::recorder::write_atomic(json_path, record.to_json_pretty().as_bytes());
}
