//! A run's record and curve as every reader checks them: the record where its own keys
//! say it belongs, and a curve that belongs to it, never goes back and ends at its best
//! return. The reports scan directories of them; a sweep checks a finished run's files
//! with the same rules before it keeps them.

use std::fs;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::record::{CSV_HEADER, Count, RunRecord, Status};

/// Why a record or its curve cannot be read as a report reads it.
#[derive(Debug, Error)]
pub enum ScanError {
    #[error("cannot read {}: {reason}", path.display())]
    Io { path: PathBuf, reason: String },
    #[error("{}: not a valid run record: {reason}", path.display())]
    Json { path: PathBuf, reason: String },
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
    #[error("{}: line {line}: {message}", path.display())]
    Curve { path: PathBuf, line: u64, message: String },
    #[error("no run records (<env>/<algo>-<config>/trial-<k>.json) under {}", dir.display())]
    Empty { dir: PathBuf },
}

/// One run found under a directory: the keys the reports use, from its typed record
/// ([`RunRecord`]), plus where its files are.
#[derive(Clone, Debug, PartialEq)]
pub struct ScannedRun {
    pub(crate) env: String,
    pub(crate) algo: String,
    /// The cell's config: the record's label, with `_countreal` added for a record that
    /// was charged real steps without saying so in its label (records written before
    /// `--count` existed), so runs of different counts never share a cell.
    pub(crate) config: String,
    /// The label as the record and its curve file state it.
    pub(crate) config_label: String,
    pub(crate) trial: u32,
    pub(crate) status: Status,
    pub(crate) count: Count,
    /// Env steps charged so far (the final count for a complete run).
    pub(crate) env_steps: u64,
    /// The run's step cap.
    pub(crate) budget: u64,
    /// The best single-episode return found; `None` before any episode finished
    /// (a complete run always has one).
    pub(crate) best_return: Option<f64>,
    /// What the run's recorder knew of the goal; `None` for records written before it
    /// recorded that (their success is read from the best return).
    pub(crate) goal: Option<GoalOutcome>,
    /// `goal` was read from the curve by the older rule (the reports' `infer_legacy_goals`), not
    /// from the record.
    pub(crate) goal_inferred: bool,
    /// Why a failed run stopped, when its record says.
    pub(crate) error: Option<String>,
    pub(crate) json_path: PathBuf,
    pub(crate) csv_path: PathBuf,
}

impl ScannedRun {
    pub(crate) fn is_complete(&self) -> bool {
        self.status == Status::Complete
    }

    /// `env algo-config trial-k`: how notes name a run (no path).
    pub(crate) fn name(&self) -> String {
        format!("{} {}-{} trial-{}", self.env, self.algo, self.config_label, self.trial)
    }
}

/// A run's goal episodes, as its recorder counted them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct GoalOutcome {
    /// The best episode ended on the goal.
    pub(crate) best_reached_goal: bool,
    /// Charged env steps when the first goal episode was counted.
    pub(crate) first_goal_env_steps: Option<u64>,
}

impl GoalOutcome {
    /// The run found an episode that ended on the goal, whatever its return.
    pub(crate) fn reached(&self) -> bool {
        self.best_reached_goal || self.first_goal_env_steps.is_some()
    }
}

/// One learning-curve row: the best return known after `env_steps` steps (`None` before
/// the first episode finished).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CurvePoint {
    pub(crate) env_steps: u64,
    pub(crate) best_return: Option<f64>,
}

/// A record already read from `path`, checked as the reports' `scan` checks it (sweep resume checks
/// a run's files with it).
pub(crate) fn scanned_run(raw: RunRecord, path: &Path) -> Result<ScannedRun, ScanError> {
    let invalid = |message: String| ScanError::Invalid { path: path.to_path_buf(), message };
    if raw.setup.budget == 0 {
        return Err(invalid("budget 0: expected a step cap >= 1".into()));
    }
    if let Some(b) = raw.best_return {
        if !b.is_finite() {
            return Err(invalid(format!("best_return {b}: expected a finite number")));
        }
    } else if raw.status == Status::Complete {
        return Err(invalid("a complete run has best_return null".into()));
    }
    // The record must sit where its own keys say: <env>/<algo>-<config>/trial-<k>.json.
    // (DIR may also be one env's or one run's directory: only the tail has to match.)
    let location = raw.location();
    let expected = location.relative_json();
    if !path.ends_with(&expected) {
        return Err(invalid(format!(
            "its keys (env {}, algo {}, config_label {}, trial {}) say it belongs at {}",
            raw.setup.env,
            raw.setup.algo,
            raw.setup.config_label,
            raw.setup.trial,
            expected.display()
        )));
    }
    let suffix = format!("_count{}", Count::Real.name());
    let config = if raw.count == Count::Real && !raw.setup.config_label.ends_with(&suffix) {
        format!("{}{suffix}", raw.setup.config_label)
    } else {
        raw.setup.config_label.clone()
    };
    Ok(ScannedRun {
        csv_path: path.with_file_name(location.file_name(".csv")),
        json_path: path.to_path_buf(),
        env: raw.setup.env,
        algo: raw.setup.algo.clone(),
        config,
        config_label: raw.setup.config_label,
        trial: raw.setup.trial,
        status: raw.status,
        count: raw.count,
        env_steps: raw.env_steps,
        budget: raw.setup.budget,
        best_return: raw.best_return,
        goal: raw.best_reached_goal.map(|best_reached_goal| GoalOutcome {
            best_reached_goal,
            first_goal_env_steps: raw.first_goal_env_steps,
        }),
        goal_inferred: false,
        error: raw.error,
    })
}

/// Reads a run's curve, checking that it belongs to the run, that env steps never go
/// back, that the best return never drops, and (for a complete run) that the last row
/// agrees with the record's `best_return`.
pub(crate) fn read_curve(record: &ScannedRun) -> Result<Vec<CurvePoint>, ScanError> {
    let path = &record.csv_path;
    let text = fs::read_to_string(path)
        .map_err(|e| ScanError::Io { path: path.clone(), reason: e.to_string() })?;
    parse_curve(record, &text)
}

/// [`read_curve`] of a curve's text already read from `record.csv_path`.
pub(crate) fn parse_curve(record: &ScannedRun, text: &str) -> Result<Vec<CurvePoint>, ScanError> {
    let path = &record.csv_path;
    let at = |line: u64, message: String| ScanError::Curve { path: path.clone(), line, message };
    let mut reader = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| at(1, e.to_string()))?.clone();
    let header: Vec<&str> = header.iter().collect();
    let columns: Vec<&str> = CSV_HEADER.split(',').collect();
    if header != columns {
        return Err(at(1, format!("header `{}`: expected `{CSV_HEADER}`", header.join(","))));
    }
    let trial = record.trial.to_string();
    let mut points: Vec<CurvePoint> = Vec::new();
    for row in reader.records() {
        let row = row.map_err(|e| at(e.position().map_or(0, |p| p.line()), e.to_string()))?;
        let line = row.position().map_or(0, |p| p.line());
        for (i, want) in
            [&record.env, &record.algo, &record.config_label, &trial].into_iter().enumerate()
        {
            if &row[i] != want {
                return Err(at(
                    line,
                    format!("{} `{}` but the run record says `{want}`", columns[i], &row[i]),
                ));
            }
        }
        let env_steps: u64 = row[4]
            .parse()
            .map_err(|_| at(line, format!("env_steps `{}`: expected a whole number", &row[4])))?;
        let best_return = match row[6].trim() {
            "" => None,
            s => {
                let v: f64 = s
                    .parse()
                    .map_err(|_| at(line, format!("best_return `{s}`: expected a number")))?;
                // -inf / NaN stand for "no episode yet" as an empty cell does.
                v.is_finite().then_some(v)
            }
        };
        if let Some(prev) = points.last() {
            // Files written before the recorder stopped repeating its final row end
            // with the last row twice: read once, so (run, env_steps) stays unique.
            if env_steps == prev.env_steps && best_return == prev.best_return {
                continue;
            }
            if env_steps < prev.env_steps {
                return Err(at(
                    line,
                    format!("env_steps {env_steps} after {}: steps never go back", prev.env_steps),
                ));
            }
            match (prev.best_return, best_return) {
                (Some(p), Some(b)) if b < p => {
                    return Err(at(line, format!("best_return {b} after {p}: a best never drops")));
                }
                (Some(p), None) => {
                    return Err(at(line, format!("best_return missing after {p}")));
                }
                _ => {}
            }
        }
        points.push(CurvePoint { env_steps, best_return });
    }
    if record.is_complete() {
        let last = points.last().and_then(|p| p.best_return);
        let want = record.best_return.unwrap_or(f64::NAN);
        let agrees = last.is_some_and(|l| (l - want).abs() <= 1e-9 * want.abs().max(1.0));
        if !agrees {
            return Err(ScanError::Invalid {
                path: path.clone(),
                message: format!(
                    "last best_return {} disagrees with {} (best_return {want})",
                    last.map_or("(none)".to_string(), |l| l.to_string()),
                    record.json_path.display()
                ),
            });
        }
    }
    Ok(points)
}
