//! Planning: from a preset and the command line's filters to the list of runs with
//! stable indices.

use std::path::{Path, PathBuf};

use super::flags::{AlgoSet, expand_sets, parse_param_grid, parse_sets};
use crate::algos::{Algo, AlgoConfig};
use crate::envs::EnvConfig;
use crate::envs::registry;
use crate::run::RunSpec;
use crate::run::recorder::Count;
use crate::sweep::*;

/// What the user asked of a sweep besides the preset.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Only these tasks (`None`: the preset's).
    pub envs: Option<Vec<String>>,
    /// Only these algorithms (`None`: the preset's).
    pub algos: Option<Vec<Algo>>,
    /// Trials per cell (`None`: the preset's).
    pub trials: Option<u32>,
    /// `--scale`: a factor on every budget (`None`: the preset's budgets).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algos::RawSettings;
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
}
