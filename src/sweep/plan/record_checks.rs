//! The checks of a complete record at a planned run's place: damaged (a record of no
//! plan, set aside), of another plan (a mismatch), or with files that are not whole.

use std::path::{Path, PathBuf};

use crate::algos::AlgoConfig;
use crate::run::RunSpec;
use crate::run::recorder::{Identity, RunRecord};
use crate::sweep::*;

/// Why the complete record at `spec`'s place is a record of no plan at all: a field no
/// run writes (a budget outside 1 to [`MAX_BUDGET`], a setting of the run's algorithm or a
/// task parameter that does not read as one). `None` when every field could be a run's.
/// Such a record is damaged, not of another plan: resume sets it aside
/// ([`set_aside_damaged`]) and reruns the run.
pub(crate) fn record_damage(
    record: &RunRecord,
    spec: &RunSpec,
    algo: &AlgoConfig,
) -> Option<String> {
    if !(1..=MAX_BUDGET).contains(&record.setup.budget) {
        return Some(format!(
            "budget is {}: expected 1 to {MAX_BUDGET:e} env steps",
            record.setup.budget
        ));
    }
    let family = spec.env.spec.family;
    if let Err(e) = AlgoConfig::from_record(algo.algo(), family, &record.setup.config) {
        use crate::algos::settings::{ConfigError, json_key};
        return Some(match e {
            ConfigError::BadRecordValue { key, value } => {
                format!("config.{key} is {value}: not a value --{} takes", key.replace('_', "-"))
            }
            ConfigError::OutOfRange { flag, value, expected } => {
                format!("config.{} is {value}: expected {expected}", json_key(flag))
            }
            e => format!("config: {e}"),
        });
    }
    for p in spec.env.spec.all_params() {
        if let Some(v) = record.setup.config.get(p.name)
            && !v.as_f64().is_some_and(f64::is_finite)
        {
            return Some(format!("config.{} is {v}: expected a finite number", p.name));
        }
    }
    None
}

/// Where [`set_aside_damaged`] keeps a damaged file: `NAME.damaged`, or `NAME.damaged.<n>`
/// (n = 2, 3, ...) when that is taken, so an earlier damaged file is never replaced.
fn damaged_name(path: &Path) -> PathBuf {
    let with = |suffix: String| {
        let mut name = path.as_os_str().to_owned();
        name.push(suffix);
        PathBuf::from(name)
    };
    let first = with(".damaged".into());
    if std::fs::symlink_metadata(&first).is_err() {
        return first;
    }
    (2u64..)
        .map(|n| with(format!(".damaged.{n}")))
        .find(|p| std::fs::symlink_metadata(p).is_err())
        .expect("some suffix is free")
}

/// Sets a damaged record at `json` aside with the run's curve and side file, each renamed
/// `<name>.damaged` (see [`damaged_name`]), so the rerun replaces nothing: call it
/// holding the run's claim. Returns where each file went, the record first.
pub(crate) fn set_aside_damaged(json: &Path) -> std::io::Result<Vec<PathBuf>> {
    let record_to = damaged_name(json);
    std::fs::rename(json, &record_to)?;
    let mut moved = vec![record_to];
    let stem = json.with_extension("");
    for suffix in [".csv", ".params.bin"] {
        let mut name = stem.as_os_str().to_owned();
        name.push(suffix);
        let file = PathBuf::from(name);
        if std::fs::symlink_metadata(&file).is_ok_and(|m| m.is_file()) {
            let to = damaged_name(&file);
            std::fs::rename(&file, &to)?;
            moved.push(to);
        }
    }
    Ok(moved)
}

/// How a complete record at a run's place differs from the plan `spec` (count, budget,
/// seed, settings, task parameters, body), or `None` when it is the planned run.
pub(crate) fn plan_mismatch(
    record: &RunRecord,
    spec: &RunSpec,
    algo: &AlgoConfig,
) -> Option<String> {
    let unrecorded = Identity { noise: serde_json::Value::Null, forward_kernel: String::new() };
    let planned = spec.run_info(algo, unrecorded);
    if record.count != spec.count {
        return Some(format!(
            "recorded with --count {}, planned --count {}",
            record.count.name(),
            spec.count.name()
        ));
    }
    if record.setup.budget != planned.setup.budget || record.setup.seed != planned.setup.seed {
        return Some(format!(
            "recorded budget {} seed {}, planned budget {} seed {}",
            record.setup.budget, record.setup.seed, planned.setup.budget, planned.setup.seed
        ));
    }
    if record.setup.config != planned.setup.config {
        let mut keys: Vec<&String> = record
            .setup
            .config
            .iter()
            .chain(planned.setup.config.iter())
            .filter(|(k, _)| record.setup.config.get(*k) != planned.setup.config.get(*k))
            .map(|(k, _)| k)
            .collect();
        keys.sort();
        keys.dedup();
        let keys: Vec<&str> = keys.iter().map(|k| k.as_str()).collect();
        return Some(format!("recorded with other settings ({})", keys.join(", ")));
    }
    None
}

/// Whether a complete record's files are whole, so that what resume keeps is what the
/// reports accept: its curve ends at the record's final row and reads, every row, as
/// `table` and `plot` read it; the side file it names is a file beside it.
pub(super) fn files_are_whole(record: RunRecord, json: &Path, csv: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    curve_ends_at_record(&record, csv, &text)?;
    if let Some(crate::run::record::BestPolicy::ParamsFile { params_file, .. }) =
        &record.best_policy
    {
        let side = crate::algos::replay::side_file(json, params_file).map_err(|e| e.to_string())?;
        if !std::fs::metadata(&side).is_ok_and(|m| m.is_file()) {
            return Err(format!("its side file {} is missing or not a file", side.display()));
        }
    }
    let scanned = crate::run::scanned_run::scanned_run(record, json).map_err(|e| e.to_string())?;
    crate::run::scanned_run::parse_curve(&scanned, &text).map_err(|e| e.to_string())?;
    Ok(())
}

/// Whether a complete record's curve `text` (read from `csv`) ends at its final row: the
/// header, then a last row with the record's env steps, episodes and best return.
fn curve_ends_at_record(record: &RunRecord, csv: &Path, text: &str) -> Result<(), String> {
    let mut lines = text.lines();
    if lines.next() != Some(crate::run::recorder::CSV_HEADER) {
        return Err(format!("{} has no curve header", csv.display()));
    }
    let last = lines.last().ok_or_else(|| format!("{} has no rows", csv.display()))?;
    let cells: Vec<&str> = last.split(',').collect();
    let expected = [
        record.setup.env.clone(),
        record.setup.algo.clone(),
        record.setup.config_label.clone(),
        record.setup.trial.to_string(),
        record.env_steps.to_string(),
        record.episodes.to_string(),
        record.best_return.map_or(String::new(), |b| b.to_string()),
    ];
    if cells.len() != 8 || cells[..7] != expected {
        return Err(format!("the last row of {} is not the record's final row", csv.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_damaged_record_is_set_aside_without_replacing_an_earlier_one() {
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("trial-0.json");
        let csv = dir.path().join("trial-0.csv");
        for round in ["first", "second"] {
            std::fs::write(&json, round).unwrap();
            std::fs::write(&csv, round).unwrap();
            let moved = set_aside_damaged(&json).unwrap();
            assert_eq!(moved.len(), 2, "the record and its curve; no side file to move");
            assert!(!json.exists() && !csv.exists());
        }
        let read = |name: &str| std::fs::read_to_string(dir.path().join(name)).unwrap();
        assert_eq!(read("trial-0.json.damaged"), "first");
        assert_eq!(read("trial-0.json.damaged.2"), "second");
        assert_eq!(read("trial-0.csv.damaged.2"), "second");
    }
}
