//! Grid presets, the parallel runner and resume (design.md §2-3, §6).
//!
//! A sweep is a list of runs with stable indices: envs in registry order (each env's
//! parameter variants in the order given), then algorithm (mctspo, deep-ga, trpo), then
//! config in preset order, then trial. Trial k uses seed k. Runs whose record says
//! `complete` are skipped, so a killed sweep started again reruns exactly the runs that
//! were in flight or not started, and ends with the same files.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use serde_json::Value;
use thiserror::Error;

use crate::algos::{AlgoConfig, AlgoSettings, RunError, RunSpec, default_budget};
use crate::envs::registry::{self, parse_param};
use crate::envs::{EnvConfig, EnvError, Family};
use crate::record::{Progress, write_atomic_shared};

#[derive(Debug, Error)]
pub enum SweepError {
    #[error("unknown preset `{0}` (known: table1, quick)")]
    UnknownPreset(String),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error("{0}")]
    Bad(String),
}

/// One algorithm setting of a preset's grid.
#[derive(Clone, Debug)]
pub struct GridSetting {
    pub algo: &'static str,
    pub settings: AlgoSettings,
}

/// Per-env budget and trial count of a preset.
#[derive(Clone, Copy, Debug)]
pub struct EnvPlan {
    pub env: &'static str,
    pub steps: u64,
    pub trials: u32,
}

/// A named grid.
#[derive(Clone, Debug)]
pub struct Preset {
    pub name: &'static str,
    pub envs: Vec<EnvPlan>,
    /// The settings for an env of the given family.
    pub grid: fn(Family) -> Vec<GridSetting>,
}

fn mctspo_setting(k: f64) -> GridSetting {
    GridSetting {
        algo: "mctspo",
        settings: AlgoSettings { k: Some(k), alpha: Some(k), ..Default::default() },
    }
}
fn ga_setting(p: usize) -> GridSetting {
    GridSetting {
        algo: "deep-ga",
        settings: AlgoSettings { population: Some(p), ..Default::default() },
    }
}
fn trpo_setting(kl: f64) -> GridSetting {
    GridSetting { algo: "trpo", settings: AlgoSettings { max_kl: Some(kl), ..Default::default() } }
}

/// The paper's grid: MCTSPO k = alpha in {0.3, 0.5, 0.8} (c by family), Deep GA
/// population {100, 500, 1000}, TRPO max KL {0.1, 1.0}.
fn table1_grid(_family: Family) -> Vec<GridSetting> {
    vec![
        mctspo_setting(0.3),
        mctspo_setting(0.5),
        mctspo_setting(0.8),
        ga_setting(100),
        ga_setting(500),
        ga_setting(1000),
        trpo_setting(0.1),
        trpo_setting(1.0),
    ]
}

/// One setting per family at its default (quick preset).
fn quick_grid(_family: Family) -> Vec<GridSetting> {
    vec![mctspo_setting(0.5), ga_setting(100), trpo_setting(0.1)]
}

pub fn preset(name: &str) -> Result<Preset, SweepError> {
    let all_envs = ["acrobot", "mountain-car", "bipedal-walker", "hopper", "half-cheetah", "ant"];
    match name {
        "table1" => Ok(Preset {
            name: "table1",
            envs: all_envs
                .iter()
                .map(|&env| {
                    let family = registry::find(env).map(|s| s.family).unwrap_or(Family::Classic);
                    EnvPlan {
                        env,
                        steps: default_budget(family),
                        trials: if family == Family::Classic { 20 } else { 10 },
                    }
                })
                .collect(),
            grid: table1_grid,
        }),
        "quick" => Ok(Preset { name: "quick", envs: quick_envs(), grid: quick_grid }),
        other => Err(SweepError::UnknownPreset(other.to_string())),
    }
}

/// The quick preset's budgets, chosen so the whole sweep takes a few minutes on two
/// cores while mountain-car's budget lets MCTSPO reach the goal in most trials.
fn quick_envs() -> Vec<EnvPlan> {
    vec![
        EnvPlan { env: "acrobot", steps: 1_000_000, trials: 3 },
        EnvPlan { env: "mountain-car", steps: 300_000, trials: 3 },
        EnvPlan { env: "bipedal-walker", steps: 200_000, trials: 2 },
        EnvPlan { env: "hopper", steps: 100_000, trials: 2 },
        EnvPlan { env: "half-cheetah", steps: 100_000, trials: 2 },
        EnvPlan { env: "ant", steps: 100_000, trials: 2 },
    ]
}

/// What the user asked of a sweep besides the preset.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    pub envs: Option<Vec<String>>,
    pub algos: Option<Vec<String>>,
    pub trials: Option<u32>,
    pub scale: Option<f64>,
    /// `KEY=V1,V2` grids over env parameters.
    pub params: Vec<String>,
    /// Threads per run (default 1).
    pub threads: usize,
    /// MCTSPO leaves per round for every mctspo run (default: the preset's, 1).
    pub parallel_leaves: Option<usize>,
}

/// One planned run.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    pub index: usize,
    pub spec: RunSpec,
}

impl PlannedRun {
    /// `<index> env=<env> algo=<algo> config=<label> trial=<k> steps=<budget>`.
    pub fn list_line(&self) -> String {
        format!(
            "{} env={} algo={} config={} trial={} steps={}",
            self.index,
            self.spec.env.label(),
            self.spec.algo.algo_name(),
            self.spec.config_label(),
            self.spec.trial,
            self.spec.steps
        )
    }
    pub fn json_path(&self) -> PathBuf {
        self.spec
            .out
            .join(self.spec.env.label())
            .join(format!("{}-{}", self.spec.algo.algo_name(), self.spec.config_label()))
            .join(format!("trial-{}.json", self.spec.trial))
    }
    /// Whether this run's record exists and says `complete`.
    pub fn is_complete(&self) -> bool {
        std::fs::read_to_string(self.json_path())
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .is_some_and(|v| v["status"] == "complete")
    }
}

/// Parses `KEY=V1,V2` into the key and its values.
fn parse_param_grid(kv: &str) -> Result<(String, Vec<f64>), SweepError> {
    let (k, vs) = kv
        .split_once('=')
        .ok_or_else(|| SweepError::Bad(format!("--param {kv}: expected KEY=V1,V2")))?;
    let mut values = Vec::new();
    for v in vs.split(',') {
        let (_, x) = parse_param("sweep", &format!("{k}={v}"))?;
        values.push(x);
    }
    Ok((k.trim().to_string(), values))
}

/// The runs of `preset` under `opts`, with stable indices, writing into `out`.
pub fn plan(
    preset: &Preset,
    opts: &SweepOptions,
    out: &Path,
) -> Result<Vec<PlannedRun>, SweepError> {
    if let Some(s) = opts.scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(SweepError::Bad(format!("--scale {s}: expected a finite number > 0")));
    }
    if opts.trials == Some(0) {
        return Err(SweepError::Bad("--trials 0: expected at least 1".into()));
    }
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
    if let Some(algos) = &opts.algos {
        for a in algos {
            if !crate::algos::config::ALGO_NAMES.contains(&a.as_str()) {
                return Err(
                    RunError::Config(crate::algos::ConfigError::UnknownAlgo(a.clone())).into()
                );
            }
        }
    }
    let grids: Vec<(String, Vec<f64>)> =
        opts.params.iter().map(|p| parse_param_grid(p)).collect::<Result<_, _>>()?;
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
    let mut runs = Vec::new();
    for ep in &env_plans {
        let Ok(spec) = registry::find(ep.env) else {
            // An env of the preset that this build does not register yet is skipped only
            // when the user did not ask for it by name.
            continue;
        };
        // The cartesian product of the grids that apply to this env.
        let mut variants: Vec<Vec<(String, f64)>> = vec![vec![]];
        for (key, values) in &grids {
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
        for variant in variants {
            let env = EnvConfig::new(ep.env, &variant, None)?;
            let horizon = env.horizon() as u64;
            let steps = match opts.scale {
                Some(f) => ((ep.steps as f64 * f).ceil() as u64).max(horizon),
                None => ep.steps,
            };
            for g in (preset.grid)(spec.family) {
                if let Some(algos) = &opts.algos
                    && !algos.iter().any(|a| a == g.algo)
                {
                    continue;
                }
                let mut settings = g.settings.clone();
                if g.algo == "mctspo" {
                    settings.parallel_leaves = opts.parallel_leaves.or(settings.parallel_leaves);
                }
                let algo =
                    AlgoConfig::new(g.algo, spec.family, &settings).map_err(RunError::from)?;
                for trial in 0..opts.trials.unwrap_or(ep.trials) {
                    runs.push(PlannedRun {
                        index: runs.len(),
                        spec: RunSpec {
                            env: env.clone(),
                            algo: algo.clone(),
                            steps,
                            seed: trial,
                            trial,
                            threads: opts.threads.max(1),
                            out: out.to_path_buf(),
                        },
                    });
                }
            }
        }
    }
    if runs.is_empty() {
        return Err(SweepError::Bad("the sweep selects no runs".into()));
    }
    Ok(runs)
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

/// Told about a sweep's progress.
pub trait SweepProgress: Sync {
    fn start(&self, _runs: usize, _env_steps: u64) {}
    fn run_steps(&self, _delta: u64) {}
    fn run_finished(&self, _line: &str) {}
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct SweepSummary {
    pub ran: usize,
    pub skipped_complete: usize,
    pub failed: Vec<String>,
    pub env_steps: u64,
    pub wall_s: f64,
}

/// Forwards one run's episodes to the sweep's overall counter.
struct RunProgress<'a> {
    sweep: &'a dyn SweepProgress,
    last: AtomicU64,
}

impl Progress for RunProgress<'_> {
    fn on_episode(&self, env_steps: u64, _budget: u64, _best: f64) {
        let prev = self.last.swap(env_steps, Ordering::Relaxed);
        self.sweep.run_steps(env_steps.saturating_sub(prev));
    }
}

/// Writes the whole sweep's `--list` lines to `<out>/.sweep/plan.txt`. Call it with every
/// run of the plan (before `--only`/`--shard` select some), so that every process of a
/// sharded sweep writes the same content; the atomic write makes concurrent writers safe.
pub fn write_plan(runs: &[PlannedRun], out: &Path) -> Result<(), SweepError> {
    let state = out.join(".sweep");
    std::fs::create_dir_all(&state)
        .map_err(|e| SweepError::Bad(format!("cannot create {}: {e}", state.display())))?;
    let plan_text: String = runs.iter().map(|r| r.list_line() + "\n").collect();
    write_atomic_shared(&state.join("plan.txt"), plan_text.as_bytes()).map_err(RunError::from)?;
    Ok(())
}

/// Runs every run not yet complete on `jobs` workers (one run per worker at a time).
pub fn execute(
    runs: &[PlannedRun],
    jobs: usize,
    progress: &dyn SweepProgress,
) -> Result<SweepSummary, SweepError> {
    let todo: Vec<&PlannedRun> = runs.iter().filter(|r| !r.is_complete()).collect();
    let skipped = runs.len() - todo.len();
    progress.start(todo.len(), todo.iter().map(|r| r.spec.steps).sum());
    let next = AtomicUsize::new(0);
    let failed = Mutex::new(Vec::new());
    let steps = AtomicU64::new(0);
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1).min(todo.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = todo.get(i) else { break };
                    let rp = RunProgress { sweep: progress, last: AtomicU64::new(0) };
                    let line = match crate::algos::run(&run.spec, &rp) {
                        Ok(s) => {
                            steps.fetch_add(s.env_steps, Ordering::Relaxed);
                            format!(
                                "done {} best_return={} env_steps={} wall_s={:.1}",
                                run.list_line(),
                                s.best_return,
                                s.env_steps,
                                s.wall_s
                            )
                        }
                        Err(e) => {
                            let msg = format!("FAILED {}: {e}", run.list_line());
                            failed
                                .lock()
                                .expect("no worker panics holding the lock")
                                .push(msg.clone());
                            msg
                        }
                    };
                    progress.run_finished(&line);
                }
            });
        }
    });
    Ok(SweepSummary {
        ran: todo.len(),
        skipped_complete: skipped,
        failed: failed.into_inner().expect("workers done"),
        env_steps: steps.into_inner(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
