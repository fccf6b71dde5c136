//! One planned run, and what resume finds at its place.

use std::path::PathBuf;

use super::record_checks::{files_are_whole, plan_mismatch, record_damage};
use crate::algos::AlgoConfig;
use crate::run::RunSpec;
use crate::run::record::RecordReadError;
use crate::run::recorder::{RunRecord, Status};

/// One planned run.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    pub(crate) index: usize,
    pub(crate) spec: RunSpec,
    /// The run's algorithm with its checked settings.
    pub(crate) algo: AlgoConfig,
    /// Resume runs a `failed` record again (`--retry-failed`).
    pub(crate) retry_failed: bool,
    /// A complete record that differs from the plan is replaced (`--rerun-mismatched`).
    pub(crate) rerun_mismatched: bool,
}

impl PlannedRun {
    /// `<index> env=<env> algo=<algo> config=<label> trial=<k> steps=<budget>`.
    pub fn list_line(&self) -> String {
        format!(
            "{} env={} algo={} config={} trial={} steps={}",
            self.index,
            self.spec.env.label(),
            self.algo.algo_name(),
            self.spec.config_label(&self.algo),
            self.spec.trial,
            self.spec.steps
        )
    }
    pub(crate) fn json_path(&self) -> PathBuf {
        self.spec.location(&self.algo).json_path(&self.spec.out)
    }

    /// Whether this run is done, and if not, why a record that is there does not count.
    pub(crate) fn resume_state(&self) -> ResumeState {
        let path = self.json_path();
        if !path.exists() {
            return ResumeState::NotStarted;
        }
        let record = match RunRecord::read(&path) {
            Ok(r) => r,
            // A file that is not a record at all: damaged, and kept aside like one.
            Err(RecordReadError::Json { source, .. })
                if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) =>
            {
                return ResumeState::DamagedRecord(format!("not a valid run record: {source}"));
            }
            Err(e) => return ResumeState::Rerun(format!("unreadable record ({e})")),
        };
        match record.status {
            Status::Running => {
                let ckpt = self.spec.location(&self.algo).checkpoint_path(&self.spec.out);
                let how = if ckpt.exists() { ", with a checkpoint" } else { "" };
                return ResumeState::Rerun(format!("interrupted (status running{how})"));
            }
            Status::Failed if self.retry_failed => {
                return ResumeState::Rerun("failed before".into());
            }
            Status::Failed => return ResumeState::Failed,
            Status::Complete => {}
        }
        if let Some(why) = record_damage(&record, &self.spec, &self.algo) {
            return ResumeState::DamagedRecord(why);
        }
        if let Some(why) = plan_mismatch(&record, &self.spec, &self.algo) {
            return if self.rerun_mismatched {
                ResumeState::Rerun(format!("{why} (--rerun-mismatched)"))
            } else {
                ResumeState::Mismatched(why)
            };
        }
        let csv = self.spec.location(&self.algo).csv_path(&self.spec.out);
        if let Err(why) = files_are_whole(record, &path, &csv) {
            return ResumeState::Rerun(format!("damaged: {why}"));
        }
        ResumeState::Complete
    }

    /// Whether this run's record exists, is complete and matches the plan.
    pub(crate) fn is_complete(&self) -> bool {
        self.resume_state() == ResumeState::Complete
    }
}

/// What resume finds for a planned run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ResumeState {
    /// No record yet.
    NotStarted,
    /// A complete record of this plan.
    Complete,
    /// Recorded as failed: listed, and run again only with `--retry-failed`.
    Failed,
    /// A record is there but the run must run again, for the reason given.
    Rerun(String),
    /// A complete record of another plan (budget, count, seed, settings) is there: not
    /// overwritten without `--rerun-mismatched`.
    Mismatched(String),
    /// The record is of no plan (a field no run writes, or not a record at all): it is
    /// set aside as `.damaged` and the run runs again.
    DamagedRecord(String),
}

/// `total runs=<n> env_steps=<sum>`.
pub fn total_line(runs: &[PlannedRun]) -> String {
    let steps: u64 = runs.iter().map(|r| r.spec.steps).sum();
    format!("total runs={} env_steps={}", runs.len(), steps)
}
