//! `mctspo export DIR --out PREFIX`: a directory of runs as two tidy CSV files for data
//! frames (pandas, R, polars):
//! - `PREFIX-runs.csv`, one row per run (every status): its keys, the task parameters
//!   as `param.<key>`, the algorithm settings as `setting.<key>`, and its outcome;
//! - `PREFIX-curves.csv`, long format, one row per complete run and grid point, the grid
//!   being every 1% of the run's budget (100 points): the best return known there,
//!   empty before the first episode. Unique per (env, algo, config, trial, env_steps).
//!
//! Both are pure functions of the records and curves (no path, no time of export), with
//! full-precision numbers; a run's `config` column is the key `table` groups by.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;
use thiserror::Error;

use super::plot::step_values;
use super::records::{self, ScanError, ScannedRun};
use super::statistic::Statistic;
use super::summary::TrialOutcome;
use crate::envs::registry;
use crate::run::record::RunRecord;

/// Why the runs could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// A `ScanError`, passed through.
    #[error(transparent)]
    Records(#[from] ScanError),
    /// The output could not be written.
    #[error("cannot write {}: {reason}", path.display())]
    Write {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// Grid points per curve: one at every 1% of the budget.
pub(crate) const CURVE_POINTS: u64 = 100;

/// The columns of the runs file before the `param.*` and `setting.*` ones.
const KEY_COLUMNS: [&str; 4] = ["env", "algo", "config", "trial"];
/// The columns after them.
const OUTCOME_COLUMNS: [&str; 12] = [
    "seed",
    "status",
    "count",
    "budget",
    "env_steps",
    "real_env_steps",
    "best_return",
    "success",
    "first_goal_env_steps",
    "wall_s",
    "git_commit",
    "error",
];

/// The two files' text.
#[derive(Clone, Debug, PartialEq)]
pub struct Export {
    pub(crate) runs_csv: String,
    pub(crate) curves_csv: String,
}

/// One run's record with the scan's view of it.
struct Row<'a> {
    scanned: &'a ScannedRun,
    record: RunRecord,
    params: Vec<(String, String)>,
    settings: Vec<(String, String)>,
}

/// A config value as text: numbers and strings as they are, anything else as JSON.
fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        other => other.to_string(),
    }
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The task's parameter names for an env label (`hopper@target_x=2` -> hopper's).
fn param_names(env_label: &str) -> Vec<&'static str> {
    let task = env_label.split_once('@').map_or(env_label, |(base, _)| base);
    registry::find(task)
        .map(|s| s.all_params().iter().map(|p| p.name).collect())
        .unwrap_or_default()
}

/// Builds both files from the records under `dir` (scanned as `table` scans them).
pub fn export(dir: &Path) -> Result<Export, ExportError> {
    let mut scanned = records::scan(dir)?;
    records::check_curves(&scanned)?;
    records::infer_legacy_goals(&mut scanned)?;
    let mut rows = Vec::with_capacity(scanned.len());
    for s in &scanned {
        let record = RunRecord::read(&s.json_path)
            .map_err(|e| ScanError::Io { path: s.json_path.clone(), reason: e.to_string() })?;
        let names = param_names(&s.env);
        let (mut params, mut settings) = (Vec::new(), Vec::new());
        for (k, v) in &record.setup.config {
            if names.contains(&k.as_str()) {
                params.push((k.clone(), value_text(v)));
            } else {
                settings.push((k.clone(), value_text(v)));
            }
        }
        rows.push(Row { scanned: s, record, params, settings });
    }
    let param_keys: BTreeSet<&str> =
        rows.iter().flat_map(|r| r.params.iter().map(|(k, _)| k.as_str())).collect();
    let setting_keys: BTreeSet<&str> =
        rows.iter().flat_map(|r| r.settings.iter().map(|(k, _)| k.as_str())).collect();

    let mut runs = String::new();
    let mut header: Vec<String> = KEY_COLUMNS.iter().map(|c| c.to_string()).collect();
    header.extend(param_keys.iter().map(|k| format!("param.{k}")));
    header.extend(setting_keys.iter().map(|k| format!("setting.{k}")));
    header.extend(OUTCOME_COLUMNS.iter().map(|c| c.to_string()));
    let _ = writeln!(runs, "{}", header.join(","));
    for r in &rows {
        let s = r.scanned;
        let rec = &r.record;
        let mut cells: Vec<String> =
            vec![s.env.clone(), s.algo.clone(), s.config.clone(), s.trial.to_string()];
        let lookup = |list: &[(String, String)], key: &str| {
            list.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone()).unwrap_or_default()
        };
        cells.extend(param_keys.iter().map(|k| lookup(&r.params, k)));
        cells.extend(setting_keys.iter().map(|k| lookup(&r.settings, k)));
        let success = match (s.is_complete(), s.best_return) {
            (true, Some(best_return)) => Statistic::Success
                .scores(&s.env, &[TrialOutcome { best_return, goal: s.goal }])
                .ok()
                .map(|v| if v[0] > 0.0 { "1" } else { "0" }.to_string())
                .unwrap_or_default(),
            _ => String::new(),
        };
        let opt = |v: Option<String>| v.unwrap_or_default();
        cells.extend([
            rec.setup.seed.to_string(),
            rec.status.name().to_string(),
            rec.count.name().to_string(),
            rec.setup.budget.to_string(),
            rec.env_steps.to_string(),
            opt(rec.real_env_steps.map(|v| v.to_string())),
            opt(rec.best_return.map(|v| v.to_string())),
            success,
            opt(s.goal.and_then(|g| g.first_goal_env_steps).map(|v| v.to_string())),
            rec.wall_s.to_string(),
            rec.git_commit.clone(),
            opt(rec.error.clone()),
        ]);
        let line: Vec<String> = cells.iter().map(|c| field(c)).collect();
        let _ = writeln!(runs, "{}", line.join(","));
    }

    let mut curves = String::from("env,algo,config,trial,env_steps,best_return\n");
    for s in scanned.iter().filter(|s| s.is_complete()) {
        let curve = records::read_curve(s)?;
        let grid: Vec<u64> = (1..=CURVE_POINTS)
            .map(|i| (u128::from(s.budget) * u128::from(i) / u128::from(CURVE_POINTS)) as u64)
            .collect();
        // Tiny budgets repeat a grid point; keep each once so (run, env_steps) is a key.
        let mut last = None;
        for (x, v) in grid.iter().zip(step_values(&curve, s.budget, &grid)) {
            if last == Some(*x) {
                continue;
            }
            last = Some(*x);
            let _ = writeln!(
                curves,
                "{},{},{},{},{},{}",
                s.env,
                s.algo,
                s.config,
                s.trial,
                x,
                v.map(|b| b.to_string()).unwrap_or_default()
            );
        }
    }
    Ok(Export { runs_csv: runs, curves_csv: curves })
}

/// Writes `<prefix>-runs.csv` and `<prefix>-curves.csv` (each atomically) and returns
/// their paths.
pub fn write(export: &Export, prefix: &Path) -> Result<[PathBuf; 2], ExportError> {
    let name = prefix.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let path = |suffix: &str| prefix.with_file_name(format!("{name}-{suffix}.csv"));
    let (runs, curves) = (path("runs"), path("curves"));
    if let Some(parent) = runs.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| ExportError::Write {
            path: parent.to_path_buf(),
            reason: e.to_string(),
        })?;
    }
    for (p, text) in [(&runs, &export.runs_csv), (&curves, &export.curves_csv)] {
        crate::atomic_write::write_bytes_atomically(p, text.as_bytes())
            .map_err(|e| ExportError::Write { path: p.clone(), reason: e.to_string() })?;
    }
    Ok([runs, curves])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_quoted_only_when_needed() {
        assert_eq!(field("k0.5_a0.5_c1.414"), "k0.5_a0.5_c1.414");
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("say \"no\""), "\"say \"\"no\"\"\"");
    }

    #[test]
    fn config_values_print_as_they_read() {
        assert_eq!(value_text(&serde_json::json!(0.5)), "0.5");
        assert_eq!(value_text(&serde_json::json!("relu")), "relu");
        assert_eq!(value_text(&serde_json::json!(null)), "");
        assert_eq!(value_text(&serde_json::json!(100)), "100");
    }
}
