//! Reading a sweep directory: every per-run record (`trial-<k>.json`) and, on demand, its
//! learning curve (`trial-<k>.csv`), as docs/design.md §3 lays them out:
//! `<out>/<env>/<algo>-<config>/trial-<k>.{json,csv}`.
//!
//! Every `.json` file under the directory is a run record; `.sweep/` (and any other
//! directory whose name starts with a dot) and `*.tmp` files are skipped. A record whose
//! place in the tree disagrees with its own keys is an error, so every run has exactly
//! one (env, algo, config, trial).

use std::fs;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::order;

#[derive(Debug, Error)]
pub enum RecordError {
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

pub use crate::run::record::{Count, Status};

/// One run found under a directory: the keys the reports use, from its typed record
/// ([`crate::run::record::RunRecord`]), plus where its files are.
#[derive(Clone, Debug, PartialEq)]
pub struct ScannedRun {
    pub env: String,
    pub algo: String,
    /// The cell's config: the record's label, with `_countreal` added for a record that
    /// was charged real steps without saying so in its label (records written before
    /// `--count` existed), so runs of different counts never share a cell.
    pub config: String,
    /// The label as the record and its curve file state it.
    pub config_label: String,
    pub trial: u32,
    pub status: Status,
    pub count: Count,
    /// Env steps charged so far (the final count for a complete run).
    pub env_steps: u64,
    /// The run's step cap.
    pub budget: u64,
    /// The best single-episode return found; `None` before any episode finished
    /// (a complete run always has one).
    pub best_return: Option<f64>,
    /// What the run's recorder knew of the goal; `None` for records written before it
    /// recorded that (their success is read from the best return).
    pub goal: Option<GoalOutcome>,
    /// `goal` was read from the curve by the older rule ([`infer_legacy_goals`]), not
    /// from the record.
    pub goal_inferred: bool,
    /// Why a failed run stopped, when its record says.
    pub error: Option<String>,
    pub json_path: PathBuf,
    pub csv_path: PathBuf,
}

impl ScannedRun {
    pub fn is_complete(&self) -> bool {
        self.status == Status::Complete
    }

    /// `env algo-config trial-k`: how notes name a run (no path).
    pub fn name(&self) -> String {
        format!("{} {}-{} trial-{}", self.env, self.algo, self.config_label, self.trial)
    }
}

/// A run's goal episodes, as its recorder counted them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GoalOutcome {
    /// The best episode ended on the goal.
    pub best_reached_goal: bool,
    /// Charged env steps when the first goal episode was counted.
    pub first_goal_env_steps: Option<u64>,
}

impl GoalOutcome {
    /// The run found an episode that ended on the goal, whatever its return.
    pub fn reached(&self) -> bool {
        self.best_reached_goal || self.first_goal_env_steps.is_some()
    }
}

/// Gives each complete record written before the recorder counted goal episodes the goal
/// outcome the older rule reads from its curve: a goal once the best return reaches half
/// the task's goal bonus, first at the first curve row that does (a row is written at
/// every new best, so that row's steps are those of the episode that crossed). Marks
/// them `goal_inferred` and returns how many; tasks without a goal are left alone.
pub fn infer_legacy_goals(records: &mut [ScannedRun]) -> Result<usize, RecordError> {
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

/// One learning-curve row: the best return known after `env_steps` steps (`None` before
/// the first episode finished).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    pub env_steps: u64,
    pub best_return: Option<f64>,
}

/// Every run record under `dir`, sorted by env, algo, config (the report order) and trial.
pub fn scan(dir: &Path) -> Result<Vec<ScannedRun>, RecordError> {
    let meta = fs::metadata(dir)
        .map_err(|e| RecordError::Io { path: dir.to_path_buf(), reason: e.to_string() })?;
    if !meta.is_dir() {
        return Err(RecordError::Invalid {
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
        return Err(RecordError::Empty { dir: dir.to_path_buf() });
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
            return Err(RecordError::Invalid {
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

fn collect_json(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), RecordError> {
    let io = |e: std::io::Error| RecordError::Io { path: dir.to_path_buf(), reason: e.to_string() };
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
            .map_err(|e| RecordError::Io { path: path.clone(), reason: e.to_string() })?;
        if meta.is_dir() {
            collect_json(&path, out)?;
        } else if name.ends_with(".json") {
            out.push(path);
        }
    }
    Ok(())
}

/// One record file as [`scan`] reads it.
fn read_record(path: &Path) -> Result<ScannedRun, RecordError> {
    let raw = crate::run::record::RunRecord::read(path).map_err(|e| match e {
        crate::run::record::RecordReadError::Io { source, .. } => {
            RecordError::Io { path: path.to_path_buf(), reason: source.to_string() }
        }
        crate::run::record::RecordReadError::Json { source, .. } => {
            RecordError::Json { path: path.to_path_buf(), reason: source.to_string() }
        }
    })?;
    scanned_run(raw, path)
}

/// A record already read from `path`, checked as [`scan`] checks it (sweep resume checks
/// a run's files with it).
pub fn scanned_run(
    raw: crate::run::record::RunRecord,
    path: &Path,
) -> Result<ScannedRun, RecordError> {
    let invalid = |message: String| RecordError::Invalid { path: path.to_path_buf(), message };
    if raw.budget == 0 {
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
            raw.env,
            raw.algo,
            raw.config_label,
            raw.trial,
            expected.display()
        )));
    }
    let suffix = format!("_count{}", Count::Real.name());
    let config = if raw.count == Count::Real && !raw.config_label.ends_with(&suffix) {
        format!("{}{suffix}", raw.config_label)
    } else {
        raw.config_label.clone()
    };
    Ok(ScannedRun {
        csv_path: path.with_file_name(location.file_name(".csv")),
        json_path: path.to_path_buf(),
        env: raw.env,
        algo: raw.algo.clone(),
        config,
        config_label: raw.config_label,
        trial: raw.trial,
        status: raw.status,
        count: raw.count,
        env_steps: raw.env_steps,
        budget: raw.budget,
        best_return: raw.best_return,
        goal: raw.best_reached_goal.map(|best_reached_goal| GoalOutcome {
            best_reached_goal,
            first_goal_env_steps: raw.first_goal_env_steps,
        }),
        goal_inferred: false,
        error: raw.error,
    })
}

/// Reads the curve of every complete run, so that `table` and `check` refuse what `plot`
/// refuses: a complete run is valid only with a curve that belongs to it and ends at
/// its record's best return.
pub fn check_curves(records: &[ScannedRun]) -> Result<(), RecordError> {
    for r in records.iter().filter(|r| r.is_complete()) {
        read_curve(r)?;
    }
    Ok(())
}

/// The columns every curve file has, in this order.
pub const CURVE_COLUMNS: [&str; 8] =
    ["env", "algo", "config", "trial", "env_steps", "episodes", "best_return", "wall_s"];

/// Reads a run's curve, checking that it belongs to the run, that env steps never go
/// back, that the best return never drops, and (for a complete run) that the last row
/// agrees with the record's `best_return`.
pub fn read_curve(record: &ScannedRun) -> Result<Vec<CurvePoint>, RecordError> {
    let path = &record.csv_path;
    let text = fs::read_to_string(path)
        .map_err(|e| RecordError::Io { path: path.clone(), reason: e.to_string() })?;
    parse_curve(record, &text)
}

/// [`read_curve`] of a curve's text already read from `record.csv_path`.
pub fn parse_curve(record: &ScannedRun, text: &str) -> Result<Vec<CurvePoint>, RecordError> {
    let path = &record.csv_path;
    let at = |line: u64, message: String| RecordError::Curve { path: path.clone(), line, message };
    let mut reader = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| at(1, e.to_string()))?.clone();
    let header: Vec<&str> = header.iter().collect();
    if header != CURVE_COLUMNS {
        return Err(at(
            1,
            format!("header `{}`: expected `{}`", header.join(","), CURVE_COLUMNS.join(",")),
        ));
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
                    format!("{} `{}` but the run record says `{want}`", CURVE_COLUMNS[i], &row[i]),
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
            return Err(RecordError::Invalid {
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
