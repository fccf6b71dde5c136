//! From a preset and the command line's filters to the list of runs with stable indices,
//! each with its resume state, and the plan files under `<out>/.sweep/`.

use std::path::{Path, PathBuf};

use super::*;
use crate::algos::{Algo, AlgoConfig, RawSettings, RunError};
use crate::envs::EnvConfig;
use crate::envs::registry::{self, parse_param};
use crate::run::RunSpec;
use crate::run::record::RecordReadError;
use crate::run::recorder::{Count, RunRecord, Status, write_atomic};

/// What the user asked of a sweep besides the preset.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    pub envs: Option<Vec<String>>,
    pub algos: Option<Vec<Algo>>,
    pub trials: Option<u32>,
    pub scale: Option<f64>,
    /// `KEY=V1,V2` grids over env parameters.
    pub params: Vec<String>,
    /// Threads per run (default 1).
    pub threads: usize,
    /// MCTSPO leaves per round for every mctspo run (default: the preset's, 1).
    pub parallel_leaves: Option<usize>,
    /// How episodes are charged against the budget.
    pub count: Count,
    /// Run the runs recorded as failed again.
    pub retry_failed: bool,
    /// Replace complete records that differ from the plan.
    pub rerun_mismatched: bool,
    /// Search time between a run's checkpoints (`None`: off).
    pub checkpoint_every: Option<std::time::Duration>,
    /// `--configs`: keep only the runs of these config labels (`k0.3_a0.3_c1.414`, or
    /// with the algorithm in front as in a run's directory, `mctspo-k0.3_a0.3_c1.414`).
    pub configs: Option<Vec<String>>,
    /// `--set ALGO.KEY=V1,V2` grids over algorithm flags and `--set ENV.steps=N` budgets.
    pub sets: Vec<String>,
    /// `--model PATH`: one MJCF body for every selected task (each must accept one).
    pub model: Option<PathBuf>,
}

/// Whether `--configs` entry `wanted` names config `label` of `algo`.
fn config_matches(wanted: &str, algo: Algo, label: &str) -> bool {
    crate::run::record::config_named(wanted, algo.name(), label)
}

/// One planned run.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    pub index: usize,
    pub spec: RunSpec,
    /// The run's algorithm with its checked settings.
    pub algo: AlgoConfig,
    /// Resume runs a `failed` record again (`--retry-failed`).
    pub retry_failed: bool,
    /// A complete record that differs from the plan is replaced (`--rerun-mismatched`).
    pub rerun_mismatched: bool,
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
    pub fn json_path(&self) -> PathBuf {
        self.spec.location(&self.algo).json_path(&self.spec.out)
    }

    /// Whether this run is done, and if not, why a record that is there does not count.
    pub fn resume_state(&self) -> ResumeState {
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
    pub fn is_complete(&self) -> bool {
        self.resume_state() == ResumeState::Complete
    }
}

/// Why the complete record at `spec`'s place is a record of no plan at all: a field no
/// run writes (a budget outside 1 to [`MAX_BUDGET`], a setting of the run's algorithm or a
/// task parameter that does not read as one). `None` when every field could be a run's.
/// Such a record is damaged, not of another plan: resume sets it aside
/// ([`set_aside_damaged`]) and reruns the run.
pub fn record_damage(record: &RunRecord, spec: &RunSpec, algo: &AlgoConfig) -> Option<String> {
    if !(1..=MAX_BUDGET).contains(&record.budget) {
        return Some(format!(
            "budget is {}: expected 1 to {MAX_BUDGET:e} env steps",
            record.budget
        ));
    }
    let family = spec.env.spec.family;
    if let Err(e) = AlgoConfig::from_record(algo.algo(), family, &record.config) {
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
        if let Some(v) = record.config.get(p.name)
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
pub fn set_aside_damaged(json: &Path) -> std::io::Result<Vec<PathBuf>> {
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
pub fn plan_mismatch(record: &RunRecord, spec: &RunSpec, algo: &AlgoConfig) -> Option<String> {
    let planned = spec.run_info(algo, serde_json::Value::Null, String::new());
    if record.count != spec.count {
        return Some(format!(
            "recorded with --count {}, planned --count {}",
            record.count.name(),
            spec.count.name()
        ));
    }
    if record.budget != planned.budget || record.seed != planned.seed {
        return Some(format!(
            "recorded budget {} seed {}, planned budget {} seed {}",
            record.budget, record.seed, planned.budget, planned.seed
        ));
    }
    if record.config != planned.config {
        let mut keys: Vec<&String> = record
            .config
            .iter()
            .chain(planned.config.iter())
            .filter(|(k, _)| record.config.get(*k) != planned.config.get(*k))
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
fn files_are_whole(record: RunRecord, json: &Path, csv: &Path) -> Result<(), String> {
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
        record.env.clone(),
        record.algo.clone(),
        record.config_label.clone(),
        record.trial.to_string(),
        record.env_steps.to_string(),
        record.episodes.to_string(),
        record.best_return.map_or(String::new(), |b| b.to_string()),
    ];
    if cells.len() != 8 || cells[..7] != expected {
        return Err(format!("the last row of {} is not the record's final row", csv.display()));
    }
    Ok(())
}

/// What resume finds for a planned run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ResumeState {
    NotStarted,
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

/// Parses `KEY=V1,V2` into the key and its values.
fn parse_param_grid(kv: &str) -> Result<(String, Vec<f64>), SweepError> {
    let (k, vs) = kv
        .split_once('=')
        .ok_or_else(|| SweepError::Bad(format!("--param {kv}: expected KEY=V1,V2")))?;
    let mut values: Vec<f64> = Vec::new();
    for v in vs.split(',') {
        let (_, x) = parse_param("sweep", &format!("{k}={v}"))?;
        if values.contains(&x) {
            return Err(SweepError::Bad(format!(
                "--param {kv}: value {} is listed twice",
                crate::number_text::shortest(x)
            )));
        }
        values.push(x);
    }
    Ok((k.trim().to_string(), values))
}

/// The runs of `preset` under `opts`, with stable indices, writing into `out`: the
/// preset's blocks in order, each env by env (parameter variants in order), setting by
/// setting, trial by trial ([`Preset`]).
pub fn plan(
    preset: &Preset,
    opts: &SweepOptions,
    out: &Path,
) -> Result<Vec<PlannedRun>, SweepError> {
    check_numbers(opts)?;
    let mut env_plans = select_envs(preset, opts)?;
    let sets = parse_sets(&opts.sets)?;
    apply_budgets(&mut env_plans, &sets.steps)?;
    check_algo_sets(preset, opts, &env_plans, &sets.algo)?;
    let grids = param_grids(&opts.params, &env_plans)?;
    let mut planner = Planner {
        preset,
        opts,
        out,
        algo_sets: &sets.algo,
        runs: Vec::new(),
        seen_labels: Vec::new(),
        selection: Selection::default(),
    };
    for block in &preset.blocks {
        for ep in &env_plans {
            let Ok(spec) = registry::find(ep.env) else {
                // An env of the preset that this build does not register yet is skipped
                // only when the user did not ask for it by name.
                continue;
            };
            for variant in env_variants(preset, ep, spec, &grids) {
                let env = EnvConfig::new(ep.env, &variant, opts.model.clone())?;
                let steps = scaled_budget(ep, &env, opts.scale)?;
                planner.add_cell(block, spec, &env, steps, ep.trials)?;
            }
        }
    }
    planner.check_configs_named()?;
    if planner.runs.is_empty() {
        return Err(SweepError::Bad(planner.selection.why_empty(preset, opts, env_plans.len())));
    }
    Ok(planner.runs)
}

/// `--scale` and `--trials` within their ranges.
fn check_numbers(opts: &SweepOptions) -> Result<(), SweepError> {
    if let Some(s) = opts.scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(SweepError::Bad(format!(
            "--scale {}: expected a finite number > 0",
            crate::number_text::shortest(s)
        )));
    }
    if let Some(t) = opts.trials
        && !(1..=MAX_TRIALS).contains(&t)
    {
        return Err(SweepError::Bad(format!("--trials {t}: expected 1 to {MAX_TRIALS}")));
    }
    Ok(())
}

/// The preset's envs that `--envs` keeps (a task outside the preset joins with the
/// budget and trials of the first preset task of its family), each taking `--model`.
fn select_envs(preset: &Preset, opts: &SweepOptions) -> Result<Vec<EnvPlan>, SweepError> {
    let mut env_plans: Vec<EnvPlan> = preset.envs.clone();
    if let Some(wanted) = &opts.envs {
        for w in wanted {
            let spec = registry::find(w)?;
            if !env_plans.iter().any(|p| p.env == w.as_str()) {
                // A task outside the preset (such as `hopper-gym`) takes the budget and
                // trials the preset gives the first task of its family.
                let Some(same_family) = env_plans
                    .iter()
                    .find(|p| registry::find(p.env).is_ok_and(|s| s.family == spec.family))
                else {
                    return Err(SweepError::Bad(format!(
                        "env `{w}` is not in preset {} and no env of its family is",
                        preset.name
                    )));
                };
                let plan = EnvPlan { env: spec.name, ..*same_family };
                env_plans.push(plan);
            }
        }
        env_plans.retain(|p| wanted.iter().any(|w| w == p.env));
    }
    if let Some(model) = &opts.model {
        let refusing: Vec<&str> = env_plans
            .iter()
            .filter(|p| registry::find(p.env).is_ok_and(|s| !s.accepts_model))
            .map(|p| p.env)
            .collect();
        if !refusing.is_empty() {
            return Err(SweepError::Bad(format!(
                "--model {}: {} take no model; select MuJoCo tasks with --envs",
                model.display(),
                refusing.join(", ")
            )));
        }
    }
    Ok(env_plans)
}

/// `--set ENV.steps=N`: each named env of the sweep takes its budget.
fn apply_budgets(env_plans: &mut [EnvPlan], steps: &[(&str, u64)]) -> Result<(), SweepError> {
    for (env, steps) in steps {
        let Some(plan) = env_plans.iter_mut().find(|p| p.env == *env) else {
            return Err(SweepError::Bad(format!(
                "--set {env}.steps: {env} is not among this sweep's envs"
            )));
        };
        plan.steps = *steps;
    }
    Ok(())
}

/// Every `--set ALGO.KEY=...` names an algorithm the sweep runs.
fn check_algo_sets(
    preset: &Preset,
    opts: &SweepOptions,
    env_plans: &[EnvPlan],
    algo_sets: &[AlgoSet],
) -> Result<(), SweepError> {
    for set in algo_sets {
        let in_sweep = opts.algos.as_ref().is_none_or(|a| a.contains(&set.algo))
            && env_plans.iter().any(|p| {
                registry::find(p.env)
                    .is_ok_and(|s| preset.grid(s.name, s.family).iter().any(|g| g.algo == set.algo))
            });
        if !in_sweep {
            return Err(SweepError::Bad(format!(
                "--set {}.{}: {} is not among this sweep's algorithms",
                set.algo.name(),
                set.flag,
                set.algo.name()
            )));
        }
    }
    Ok(())
}

/// The `--param KEY=V1,V2` grids, each key once and each a parameter of some env of the
/// sweep.
fn param_grids(
    params: &[String],
    env_plans: &[EnvPlan],
) -> Result<Vec<(String, Vec<f64>)>, SweepError> {
    let grids: Vec<(String, Vec<f64>)> =
        params.iter().map(|p| parse_param_grid(p)).collect::<Result<_, _>>()?;
    for (i, (key, _)) in grids.iter().enumerate() {
        if grids[..i].iter().any(|(k, _)| k == key) {
            return Err(SweepError::Bad(format!(
                "--param {key} is given twice: list its values once, as {key}=V1,V2"
            )));
        }
    }
    for (key, _) in &grids {
        let used = env_plans.iter().any(|p| {
            registry::find(p.env).is_ok_and(|s| s.all_params().iter().any(|q| q.name == key))
        });
        if !used {
            return Err(SweepError::Bad(format!(
                "--param {key}: no env of this sweep has that parameter"
            )));
        }
    }
    Ok(grids)
}

/// The parameter variants of one env: the cartesian product of the grids that apply to
/// it (the preset's own, each replaced by a `--param` grid of the same parameter, then
/// the other `--param` grids).
fn env_variants(
    preset: &Preset,
    ep: &EnvPlan,
    spec: &registry::EnvSpec,
    grids: &[(String, Vec<f64>)],
) -> Vec<Vec<(String, f64)>> {
    let mut env_grids: Vec<(String, Vec<f64>)> = preset
        .params
        .iter()
        .filter(|(env, _, _)| *env == ep.env)
        .map(|(_, key, values)| (key.to_string(), values.to_vec()))
        .collect();
    for (key, values) in grids {
        match env_grids.iter_mut().find(|(k, _)| k == key) {
            Some(g) => g.1 = values.clone(),
            None => env_grids.push((key.clone(), values.clone())),
        }
    }
    let mut variants: Vec<Vec<(String, f64)>> = vec![vec![]];
    for (key, values) in &env_grids {
        if !spec.all_params().iter().any(|q| q.name == key) {
            continue;
        }
        variants = variants
            .into_iter()
            .flat_map(|v| {
                values.iter().map(move |x| {
                    let mut v2 = v.clone();
                    v2.push((key.clone(), *x));
                    v2
                })
            })
            .collect();
    }
    variants
}

/// An env's budget under `--scale` (rounded up, at least one horizon, at most
/// [`MAX_BUDGET`]).
fn scaled_budget(ep: &EnvPlan, env: &EnvConfig, scale: Option<f64>) -> Result<u64, SweepError> {
    let Some(f) = scale else { return Ok(ep.steps) };
    let scaled = (ep.steps as f64 * f).ceil();
    if scaled > MAX_BUDGET as f64 {
        return Err(SweepError::Bad(format!(
            "--scale {}: {}'s budget would be {scaled:e} env steps, more than the largest \
             budget, {MAX_BUDGET:e}",
            crate::number_text::shortest(f),
            ep.env
        )));
    }
    Ok((scaled as u64).max(env.horizon() as u64))
}

/// The runs of a plan as they are added, cell by cell.
struct Planner<'a> {
    preset: &'a Preset,
    opts: &'a SweepOptions,
    out: &'a Path,
    algo_sets: &'a [AlgoSet],
    runs: Vec<PlannedRun>,
    /// Every config label the preset offers on the selected envs (for `--configs`).
    seen_labels: Vec<(Algo, String)>,
    selection: Selection,
}

impl Planner<'_> {
    /// The runs of one block on one env variant: each setting (under the `--set` grids)
    /// that the filters keep, once per config label, each trial.
    fn add_cell(
        &mut self,
        block: &Block,
        spec: &registry::EnvSpec,
        env: &EnvConfig,
        steps: u64,
        preset_trials: u32,
    ) -> Result<(), SweepError> {
        let opts = self.opts;
        // Labels already planned for this env variant: a --set that makes two preset
        // settings equal plans the config once.
        let mut planned_labels: Vec<(Algo, String)> = Vec::new();
        for g in block.grid(spec.name, spec.family) {
            self.selection.preset_settings += 1;
            if !self.selection.preset_algos.contains(&g.algo) {
                self.selection.preset_algos.push(g.algo);
            }
            if let Some(algos) = &opts.algos
                && !algos.contains(&g.algo)
            {
                continue;
            }
            self.selection.after_algos += 1;
            for mut settings in expand_sets(&g, self.algo_sets) {
                if let Some(b) = opts.parallel_leaves
                    && g.algo.flags().iter().any(|f| f.flag == "parallel-leaves")
                {
                    settings.set("parallel-leaves", &b.to_string());
                }
                let algo =
                    AlgoConfig::new(g.algo, spec.family, &settings).map_err(RunError::from)?;
                let label = algo.label(spec.family);
                if !self.seen_labels.iter().any(|(a, l)| *a == g.algo && *l == label) {
                    self.seen_labels.push((g.algo, label.clone()));
                }
                if let Some(wanted) = &opts.configs
                    && !wanted.iter().any(|w| config_matches(w, g.algo, &label))
                {
                    continue;
                }
                if planned_labels.iter().any(|(a, l)| *a == g.algo && *l == label) {
                    continue;
                }
                planned_labels.push((g.algo, label));
                self.selection.after_configs += 1;
                self.add_trials(env, algo, steps, opts.trials.unwrap_or(preset_trials))?;
            }
        }
        Ok(())
    }

    /// Trials 0..trials of one config, trial k with seed k.
    fn add_trials(
        &mut self,
        env: &EnvConfig,
        algo: AlgoConfig,
        steps: u64,
        trials: u32,
    ) -> Result<(), SweepError> {
        if self.runs.len() + trials as usize > MAX_PLANNED_RUNS {
            return Err(SweepError::Bad(format!(
                "the sweep would plan more than {MAX_PLANNED_RUNS} runs: split it with \
                 --envs, --algos or --configs"
            )));
        }
        for trial in 0..trials {
            self.runs.push(PlannedRun {
                retry_failed: self.opts.retry_failed,
                rerun_mismatched: self.opts.rerun_mismatched,
                index: self.runs.len(),
                algo: algo.clone(),
                spec: RunSpec {
                    env: env.clone(),
                    steps,
                    count: self.opts.count,
                    seed: trial,
                    trial,
                    threads: self.opts.threads.max(1),
                    out: self.out.to_path_buf(),
                    checkpoint_every: self.opts.checkpoint_every,
                },
            });
        }
        Ok(())
    }

    /// Every `--configs` entry names a config the preset offers on the selected envs.
    fn check_configs_named(&self) -> Result<(), SweepError> {
        let Some(wanted) = &self.opts.configs else { return Ok(()) };
        for w in wanted {
            if !self.seen_labels.iter().any(|(a, l)| config_matches(w, *a, l)) {
                let names: Vec<String> =
                    self.seen_labels.iter().map(|(a, l)| format!("{}-{l}", a.name())).collect();
                return Err(SweepError::Bad(format!(
                    "--configs {w}: not a config of preset {} on these envs (valid: {})",
                    self.preset.name,
                    names.join(", ")
                )));
            }
        }
        Ok(())
    }
}

/// How many (env variant, setting) cells each filter of a plan kept, to say which one
/// emptied it.
#[derive(Default)]
struct Selection {
    preset_settings: usize,
    preset_algos: Vec<Algo>,
    after_algos: usize,
    after_configs: usize,
}

impl Selection {
    fn why_empty(&self, preset: &Preset, opts: &SweepOptions, envs: usize) -> String {
        let mut why = format!(
            "the sweep selects no runs: preset {} has {} env(s) after --envs and {} \
             settings on them",
            preset.name, envs, self.preset_settings
        );
        if let Some(algos) = &opts.algos {
            let asked: Vec<&str> = algos.iter().map(|a| a.name()).collect();
            let offered: Vec<&str> = self.preset_algos.iter().map(|a| a.name()).collect();
            why.push_str(&format!(
                "; --algos {} keeps {} (the preset's algorithms here: {})",
                asked.join(","),
                self.after_algos,
                if offered.is_empty() { "none".to_string() } else { offered.join(", ") }
            ));
        }
        if opts.configs.is_some() {
            why.push_str(&format!("; --configs keeps {}", self.after_configs));
        }
        why
    }
}

/// One `--set ALGO.KEY=V1,V2`: a grid over an algorithm flag.
#[derive(Clone, Debug, PartialEq)]
struct AlgoSet {
    algo: Algo,
    flag: &'static str,
    values: Vec<String>,
}

/// What `--set` entries say: algorithm-flag grids, and task budgets (`ENV.steps=N`).
#[derive(Clone, Debug, Default, PartialEq)]
struct Sets {
    algo: Vec<AlgoSet>,
    steps: Vec<(&'static str, u64)>,
}

/// Parses the `--set` entries: `ALGO.KEY=V1,V2` (KEY a flag of ALGO, `_` or `-`) or
/// `ENV.steps=N` (N as `--steps` takes it).
fn parse_sets(entries: &[String]) -> Result<Sets, SweepError> {
    let mut sets = Sets::default();
    for entry in entries {
        let bad = |why: String| SweepError::Bad(format!("--set {entry}: {why}"));
        let (target, values) = entry
            .split_once('=')
            .ok_or_else(|| bad("expected ALGO.KEY=V1,V2 or ENV.steps=N".into()))?;
        let (owner, key) = target
            .split_once('.')
            .ok_or_else(|| bad("expected ALGO.KEY=V1,V2 or ENV.steps=N".into()))?;
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(|v| v.is_empty()) {
            return Err(bad("an empty value".into()));
        }
        for (i, v) in values.iter().enumerate() {
            if values[..i].contains(v) {
                return Err(bad(format!("value {v} is listed twice")));
            }
        }
        if let Some(algo) = Algo::parse(owner) {
            let flag_name = key.replace('_', "-");
            let Some((def, _)) = crate::algos::registry::all_flags()
                .into_iter()
                .find(|(d, algos)| d.flag == flag_name && algos.contains(&algo.name()))
            else {
                return Err(bad(format!("`{key}` is not a flag of {}", algo.name())));
            };
            if sets.algo.iter().any(|s| s.algo == algo && s.flag == def.flag) {
                return Err(bad(format!("{}.{} is set twice", algo.name(), def.flag)));
            }
            sets.algo.push(AlgoSet { algo, flag: def.flag, values });
        } else if let Ok(spec) = registry::find(owner) {
            if key != "steps" {
                return Err(bad("a task takes only `steps` here (its parameters: --param)".into()));
            }
            let [value] = &values[..] else {
                return Err(bad("a task has one budget".into()));
            };
            let steps = parse_budget(value).map_err(|e| bad(e.to_string()))?;
            if sets.steps.iter().any(|(e, _)| *e == spec.name) {
                return Err(bad(format!("{}.steps is set twice", spec.name)));
            }
            sets.steps.push((spec.name, steps));
        } else {
            return Err(bad(format!("`{owner}` is neither an algorithm nor a task")));
        }
    }
    Ok(sets)
}

/// The preset setting `g` under the `--set` grids of its algorithm: the cartesian product,
/// in the order the grids were given (a grid's value replaces the preset's).
fn expand_sets(g: &GridSetting, sets: &[AlgoSet]) -> Vec<RawSettings> {
    let mut out = vec![g.settings.clone()];
    for set in sets.iter().filter(|s| s.algo == g.algo) {
        out = out
            .into_iter()
            .flat_map(|base| {
                set.values.iter().map(move |v| {
                    let mut s = base.clone();
                    s.set(set.flag, v);
                    s
                })
            })
            .collect();
    }
    out
}

/// `total runs=<n> env_steps=<sum>`.
pub fn total_line(runs: &[PlannedRun]) -> String {
    let steps: u64 = runs.iter().map(|r| r.spec.steps).sum();
    format!("total runs={} env_steps={}", runs.len(), steps)
}

/// Parses `I/N` for `--shard`: the runs whose index is congruent to I mod N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), SweepError> {
    let bad = || SweepError::Bad(format!("--shard {s}: expected I/N with 0 <= I < N"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Writes the whole sweep's `--list` lines to `<out>/.sweep/plan.txt` (the latest) and to
/// `<out>/.sweep/plans/plan-<hash>.txt` (one per distinct plan). Call it with every
/// run of the plan (before `--only`/`--shard` select some), so that every process of a
/// sharded sweep writes the same content; the atomic write makes concurrent writers safe.
pub fn write_plan(runs: &[PlannedRun], out: &Path) -> Result<(), SweepError> {
    let state = out.join(".sweep");
    std::fs::create_dir_all(&state)
        .map_err(|e| SweepError::Bad(format!("cannot create {}: {e}", state.display())))?;
    let plan_text: String = runs.iter().map(|r| r.list_line() + "\n").collect();
    write_atomic(&state.join("plan.txt"), plan_text.as_bytes()).map_err(RunError::from)?;
    // Every invocation's plan is kept, named by its content: the shards of one sweep
    // share a file, a later sweep with other filters adds its own.
    use sha2::Digest;
    let digest = sha2::Sha256::digest(plan_text.as_bytes());
    let name: String = digest[..6].iter().map(|b| format!("{b:02x}")).collect();
    let plans = state.join("plans");
    std::fs::create_dir_all(&plans)
        .map_err(|e| SweepError::Bad(format!("cannot create {}: {e}", plans.display())))?;
    write_atomic(&plans.join(format!("plan-{name}.txt")), plan_text.as_bytes())
        .map_err(RunError::from)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Family;

    #[test]
    fn an_empty_selection_names_the_filter_that_emptied_it() {
        fn at_default(_: Algo, _env: &str, _family: Family) -> Vec<RawSettings> {
            vec![RawSettings::new()]
        }
        let preset = Preset {
            name: "test",
            envs: vec![EnvPlan { env: "acrobot", steps: 1000, trials: 1 }],
            blocks: vec![Block { algos: vec![Algo::Mctspo], settings: at_default }],
            params: &[],
        };
        let opts = SweepOptions { algos: Some(vec![Algo::Trpo]), ..Default::default() };
        let err = plan(&preset, &opts, Path::new("/x")).unwrap_err().to_string();
        assert_eq!(
            err,
            "the sweep selects no runs: preset test has 1 env(s) after --envs and 1 settings \
             on them; --algos trpo keeps 0 (the preset's algorithms here: mctspo)"
        );
    }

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

    #[test]
    fn shards_parse() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("x").is_err());
        assert!(parse_shard("0/0").is_err());
    }

    #[test]
    fn param_grids_parse() {
        assert_eq!(
            parse_param_grid("power=0.0015,0.002").unwrap(),
            ("power".into(), vec![0.0015, 0.002])
        );
        assert!(parse_param_grid("power").is_err());
        assert!(parse_param_grid("power=a,b").is_err());
    }
}
