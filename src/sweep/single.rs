//! One run as `mctspo run` starts it, for the command line and the Python package alike:
//! the output directory made, a complete record of another plan kept unless asked, the
//! run's claim taken (so a `run` and a sweep never write one run's files at once), then
//! [`crate::run::run`].

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::algos::{Algo, AlgoConfig, ConfigError, RawSettings, RunError};
use crate::envs::EnvConfig;
use crate::run::RunSpec;
use crate::run::record::{RunRecord, Status};
use crate::run::recorder::{Count, Progress, RunSummary};

/// `mctspo run`'s arguments as the command line and `mctspo.run` both have them once
/// each front end has read its own syntax; [`SingleRunArgs::plan`] makes the run.
pub struct SingleRunArgs<'a> {
    /// The task.
    pub env: EnvConfig,
    /// The algorithm.
    pub algo: Algo,
    /// The algorithm's flags as given.
    pub settings: &'a RawSettings,
    /// The budget as given (`5e6`); `None`: the paper's budget for the task's family.
    pub steps: Option<&'a str>,
    /// How episodes are charged against the budget.
    pub count: Count,
    /// The run seed.
    pub seed: u32,
    /// The trial index of the file names; `None`: the seed.
    pub trial: Option<u32>,
    /// Worker threads.
    pub threads: usize,
    /// The output directory.
    pub out: PathBuf,
    /// Seconds of search between checkpoints, already checked; 0 turns them off.
    pub checkpoint_every_s: f64,
}

/// Why [`SingleRunArgs::plan`] refused; each front end names the argument its way.
#[derive(Debug, Error)]
pub enum SingleRunArgsError {
    /// The budget does not parse or is out of range.
    #[error("{source}")]
    Steps {
        /// The text given.
        given: String,
        /// The underlying error.
        source: super::BudgetError,
    },
    /// A `ConfigError`, passed through.
    #[error(transparent)]
    Settings(#[from] ConfigError),
}

impl SingleRunArgs<'_> {
    /// The run's spec and its algorithm with checked settings.
    pub fn plan(self) -> Result<(RunSpec, AlgoConfig), SingleRunArgsError> {
        let family = self.env.spec.family;
        let algo = AlgoConfig::new(self.algo, family, self.settings)?;
        let steps = match self.steps {
            Some(s) => super::parse_budget(s)
                .map_err(|source| SingleRunArgsError::Steps { given: s.to_string(), source })?,
            None => crate::run::default_budget(family),
        };
        let spec = RunSpec {
            env: self.env,
            steps,
            count: self.count,
            seed: self.seed,
            trial: self.trial.unwrap_or(self.seed),
            threads: self.threads,
            out: self.out,
            checkpoint_every: crate::run::checkpoint_file::period(self.checkpoint_every_s),
        };
        Ok((spec, algo))
    }
}

/// Why a single run could not be made.
#[derive(Debug, Error)]
pub enum SingleRunError {
    /// `--out` is not a directory.
    #[error("--out {}: not a directory", .0.display())]
    OutNotADirectory(PathBuf),
    /// `--out` could not be created.
    #[error("--out {}: cannot create the directory: {source}", path.display())]
    OutCannotCreate {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A complete record of another plan is in the way.
    #[error("{} is a complete run of another plan ({why}); --rerun-mismatched replaces it", path.display())]
    Mismatched {
        /// The file concerned.
        path: PathBuf,
        /// Why it was refused.
        why: String,
    },
    /// The run could not be claimed.
    #[error("cannot claim the run at {}: {source}", path.display())]
    Claim {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Another process is running it.
    #[error("{} is being run by another process ({holder}); its claim is {}", record.display(), claim.display())]
    Held {
        /// The run's record.
        record: PathBuf,
        /// The claim's holder.
        holder: String,
        /// The claim file.
        claim: PathBuf,
    },
    /// A damaged record could not be set aside.
    #[error("cannot set aside the damaged record {}: {source}", path.display())]
    SetAside {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A `RunError`, passed through.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// `--out DIR` before anything is read or written under it.
pub fn prepare_out_dir(out: &Path) -> Result<(), SingleRunError> {
    if out.exists() && !out.is_dir() {
        return Err(SingleRunError::OutNotADirectory(out.to_path_buf()));
    }
    std::fs::create_dir_all(out)
        .map_err(|source| SingleRunError::OutCannotCreate { path: out.to_path_buf(), source })
}

/// A complete record of this run made under another plan is kept unless `replace`.
pub(crate) fn refuse_mismatched_record(
    spec: &RunSpec,
    algo: &AlgoConfig,
    replace: bool,
) -> Result<(), SingleRunError> {
    let path = spec.location(algo).json_path(&spec.out);
    let Ok(record) = RunRecord::read(&path) else { return Ok(()) };
    if replace || record.status != Status::Complete {
        return Ok(());
    }
    if super::record_damage(&record, spec, algo).is_some() {
        // Not of another plan but of none: set aside under the claim (see
        // [`set_aside_damaged_record`]).
        return Ok(());
    }
    match super::plan_mismatch(&record, spec, algo) {
        Some(why) => Err(SingleRunError::Mismatched { path, why }),
        None => Ok(()),
    }
}

/// A complete record at this run's place whose fields no run writes (a record of no
/// plan, [`super::record_damage`]) is damaged: said so on `progress`, and set aside as
/// `.damaged` with its curve and side file ([`super::set_aside_damaged`]), so the run
/// replaces nothing. Call it holding the run's claim.
pub(crate) fn set_aside_damaged_record(
    spec: &RunSpec,
    algo: &AlgoConfig,
    progress: &dyn Progress,
) -> Result<(), SingleRunError> {
    let path = spec.location(algo).json_path(&spec.out);
    let Ok(record) = RunRecord::read(&path) else { return Ok(()) };
    if record.status != Status::Complete {
        return Ok(());
    }
    let Some(why) = super::record_damage(&record, spec, algo) else { return Ok(()) };
    let moved = super::set_aside_damaged(&path)
        .map_err(|source| SingleRunError::SetAside { path: path.clone(), source })?;
    let names: Vec<String> =
        moved.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy().into()).collect();
    progress.on_note(&format!(
        "run: damaged record {}: {why}; set aside as {}",
        path.display(),
        names.join(", ")
    ));
    Ok(())
}

/// Runs `spec` with `algo` as `mctspo run` does, under its claim.
pub fn run_single(
    spec: &RunSpec,
    algo: &AlgoConfig,
    progress: &dyn Progress,
    rerun_mismatched: bool,
) -> Result<RunSummary, SingleRunError> {
    prepare_out_dir(&spec.out)?;
    refuse_mismatched_record(spec, algo, rerun_mismatched)?;
    let claim = spec.location(algo).claim_path(&spec.out);
    let outcome = super::claim::run_claimed(&claim, || {
        set_aside_damaged_record(spec, algo, progress)?;
        Ok(crate::run::run(spec, algo, progress)?)
    })
    .map_err(|source| SingleRunError::Claim { path: claim.clone(), source })?;
    match outcome {
        Ok(result) => result,
        Err(holder) => Err(SingleRunError::Held {
            record: spec.location(algo).json_path(&spec.out),
            holder,
            claim,
        }),
    }
}

/// [`run_single`] on a thread of its own, for a front end that owns SIGINT itself (the
/// Python package): `interrupted` is asked every 50 ms on the calling thread, and its first
/// `true` stops the run as the CLI's SIGINT does (a checkpoint at the next safe point,
/// the record left `running`). Returns the run's result and whether it was interrupted.
pub fn run_single_interruptible(
    spec: RunSpec,
    algo: AlgoConfig,
    rerun_mismatched: bool,
    interrupted: &mut dyn FnMut() -> bool,
) -> (Result<RunSummary, SingleRunError>, bool) {
    crate::run::stop::clear_stop_request();
    let worker = std::thread::spawn(move || {
        run_single(&spec, &algo, &crate::run::recorder::NoProgress, rerun_mismatched)
    });
    let mut stopped = false;
    while !worker.is_finished() {
        std::thread::sleep(std::time::Duration::from_millis(50));
        if !stopped && interrupted() {
            crate::run::stop::request_stop(signal_hook::consts::SIGINT);
            stopped = true;
        }
    }
    let result = worker
        .join()
        .unwrap_or_else(|payload| Err(SingleRunError::Run(RunError::from_panic(&*payload))));
    crate::run::stop::clear_stop_request();
    (result, stopped)
}
