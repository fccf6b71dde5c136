//! Reading a sweep directory: every per-run record (`trial-<k>.json`) and, on demand, its
//! learning curve (`trial-<k>.csv`), as docs/outputs.md lays them out:
//! `<out>/<env>/<algo>-<config>/trial-<k>.{json,csv}`.
//!
//! Every `.json` file under the directory is a run record; `.sweep/` (and any other
//! directory whose name starts with a dot) and `*.tmp` files are skipped. A record whose
//! place in the tree disagrees with its own keys is an error, so every run has exactly
//! one (env, algo, config, trial).

use std::fs;
use std::path::{Path, PathBuf};

use super::order;

pub(crate) use crate::run::record::Status;
// A record and its curve as every reader checks them: the run layer's, so a sweep that
// resumes checks a run's files the same way without going through the reports.
pub(crate) use crate::run::scanned_run::{
    CurvePoint, GoalOutcome, ScanError, ScannedRun, read_curve, scanned_run,
};

/// Gives each complete record written before the recorder counted goal episodes the goal
/// outcome the older rule reads from its curve: a goal once the best return reaches half
/// the task's goal bonus, first at the first curve row that does (a row is written at
/// every new best, so that row's steps are those of the episode that crossed). Marks
/// them `goal_inferred` and returns how many; tasks without a goal are left alone.
pub fn infer_legacy_goals(records: &mut [ScannedRun]) -> Result<usize, ScanError> {
    let mut inferred = 0;
    for r in records.iter_mut().filter(|r| r.is_complete() && r.goal.is_none()) {
        let Ok(bonus) = super::goal::goal_bonus(&r.env) else { continue };
        let half = 0.5 * bonus;
        let first = read_curve(r)?
            .iter()
            .find(|p| p.best_return.is_some_and(|b| b >= half))
            .map(|p| p.env_steps);
        r.goal = Some(GoalOutcome {
            best_reached_goal: r.best_return.is_some_and(|b| b >= half),
            first_goal_env_steps: first,
        });
        r.goal_inferred = true;
        inferred += 1;
    }
    Ok(inferred)
}

/// Every run record under `dir`, sorted by env, algo, config (the report order) and trial.
pub fn scan(dir: &Path) -> Result<Vec<ScannedRun>, ScanError> {
    let meta = fs::metadata(dir)
        .map_err(|e| ScanError::Io { path: dir.to_path_buf(), reason: e.to_string() })?;
    if !meta.is_dir() {
        return Err(ScanError::Invalid {
            path: dir.to_path_buf(),
            message: "not a directory (expected a sweep or run output directory)".into(),
        });
    }
    let mut files = Vec::new();
    collect_json(dir, &mut files)?;
    let mut records = Vec::with_capacity(files.len());
    for f in files {
        records.push(read_record(&f)?);
    }
    if records.is_empty() {
        return Err(ScanError::Empty { dir: dir.to_path_buf() });
    }
    split_mixed_budgets(&mut records);
    records.sort_by(|a, b| {
        order::cmp_env(&a.env, &b.env)
            .then_with(|| order::cmp_algo(&a.algo, &b.algo))
            .then_with(|| order::cmp_config(&a.config, &b.config))
            .then_with(|| a.trial.cmp(&b.trial))
    });
    // Two copies of one run (say, a sweep copied inside another) would be averaged twice.
    for pair in records.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if (&a.env, &a.algo, &a.config, a.trial) == (&b.env, &b.algo, &b.config, b.trial) {
            return Err(ScanError::Invalid {
                path: b.json_path.clone(),
                message: format!("the same run as {}", a.json_path.display()),
            });
        }
    }
    Ok(records)
}

/// Runs of one (env, algo, config) with different budgets (two sweeps with other
/// `--scale`s into one directory, say) are different experiments: each budget becomes a
/// cell of its own, `<config> (budget <N>)`, so no report averages across budgets. (Counts
/// never mix: a real-count record's config always ends in `_countreal`.)
fn split_mixed_budgets(records: &mut [ScannedRun]) {
    let key = |r: &ScannedRun| (r.env.clone(), r.algo.clone(), r.config.clone());
    let mut budgets: std::collections::BTreeMap<(String, String, String), Vec<u64>> =
        std::collections::BTreeMap::new();
    for r in records.iter() {
        let b = budgets.entry(key(r)).or_default();
        if !b.contains(&r.budget) {
            b.push(r.budget);
        }
    }
    for r in records.iter_mut() {
        if budgets[&key(r)].len() > 1 {
            r.config = format!("{} (budget {})", r.config, r.budget);
        }
    }
}

fn collect_json(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), ScanError> {
    let io = |e: std::io::Error| ScanError::Io { path: dir.to_path_buf(), reason: e.to_string() };
    let mut entries = Vec::new();
    for entry in fs::read_dir(dir).map_err(io)? {
        entries.push(entry.map_err(io)?.path());
    }
    entries.sort();
    for path in entries {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with('.') || name.ends_with(".tmp") {
            continue;
        }
        let meta = fs::metadata(&path)
            .map_err(|e| ScanError::Io { path: path.clone(), reason: e.to_string() })?;
        if meta.is_dir() {
            collect_json(&path, out)?;
        } else if name.ends_with(".json") {
            out.push(path);
        }
    }
    Ok(())
}

/// One record file as [`scan`] reads it.
fn read_record(path: &Path) -> Result<ScannedRun, ScanError> {
    let raw = crate::run::record::RunRecord::read(path).map_err(|e| match e {
        crate::run::record::RecordReadError::Io { source, .. } => {
            ScanError::Io { path: path.to_path_buf(), reason: source.to_string() }
        }
        crate::run::record::RecordReadError::Json { source, .. } => {
            ScanError::Json { path: path.to_path_buf(), reason: source.to_string() }
        }
    })?;
    scanned_run(raw, path)
}

/// Reads the curve of every complete run, so that `table` and `check` refuse what `plot`
/// refuses: a complete run is valid only with a curve that belongs to it and ends at
/// its record's best return.
pub fn check_curves(records: &[ScannedRun]) -> Result<(), ScanError> {
    for r in records.iter().filter(|r| r.is_complete()) {
        read_curve(r)?;
    }
    Ok(())
}
