//! The named grids (`--preset`): Table 1's family grids, its bold cells, the quick
//! benchmark and the difficulty study, each as envs with budgets and trial counts and a
//! grid of settings per task.

use super::*;
use crate::algos::{Algo, RawSettings};
use crate::envs::Family;
use crate::envs::registry::{self};
use crate::run::default_budget;

/// One algorithm setting of a preset's grid.
#[derive(Clone, Debug)]
pub struct GridSetting {
    pub algo: Algo,
    pub settings: RawSettings,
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
    /// The settings for an env (its registry name) of the given family.
    pub grid: fn(&str, Family) -> Vec<GridSetting>,
    /// Task-parameter grids of the preset: (env, parameter, values). A `--param` grid of
    /// the same parameter replaces the preset's.
    pub params: &'static [(&'static str, &'static str, &'static [f64])],
}

pub(crate) fn mctspo_setting(k: &str) -> GridSetting {
    GridSetting { algo: Algo::Mctspo, settings: RawSettings::from_pairs(&[("k", k), ("alpha", k)]) }
}
fn ga_setting(p: &str) -> GridSetting {
    GridSetting { algo: Algo::DeepGa, settings: RawSettings::from_pairs(&[("population", p)]) }
}
fn trpo_setting(kl: &str) -> GridSetting {
    GridSetting { algo: Algo::Trpo, settings: RawSettings::from_pairs(&[("max-kl", kl)]) }
}

/// The family grid: each registered algorithm's own (`Algorithm::table1_grid`; the
/// paper's MCTSPO k = alpha in {0.3, 0.5, 0.8}, Deep GA population {100, 500, 1000}, TRPO
/// max KL {0.1, 1.0}), in registry order.
fn table1_grid(_env: &str, family: Family) -> Vec<GridSetting> {
    registered_grid(family, Algo::table1_grid)
}

/// Every registered algorithm's settings of one preset, in registry order.
fn registered_grid(family: Family, grid: fn(Algo, Family) -> Vec<RawSettings>) -> Vec<GridSetting> {
    Algo::ALL
        .iter()
        .flat_map(|&algo| {
            grid(algo, family).into_iter().map(move |settings| GridSetting { algo, settings })
        })
        .collect()
}

/// The paper's bold cells: per task, the best setting of each family in the paper's
/// Table 1 (MCTSPO k = alpha = 0.5 on the classic tasks, 0.3 elsewhere; Deep GA p1000 on
/// Acrobot, MountainCar, HalfCheetah and Hopper, p500 on BipedalWalker, p100 on Ant;
/// TRPO max KL 1 on BipedalWalker and Hopper, 0.1 elsewhere). A task outside the six
/// (`hopper-gym`, say) takes its base task's cells.
fn table1_best_grid(env: &str, _family: Family) -> Vec<GridSetting> {
    let base = env.strip_suffix("-gym").unwrap_or(env);
    let (k, population, max_kl) = match base {
        "acrobot" | "mountain-car" => ("0.5", "1000", "0.1"),
        "bipedal-walker" => ("0.3", "500", "1.0"),
        "hopper" => ("0.3", "1000", "1.0"),
        "half-cheetah" => ("0.3", "1000", "0.1"),
        "ant" => ("0.3", "100", "0.1"),
        // Not a task of the paper: its family's table1 grid.
        _ => return table1_grid(env, _family),
    };
    vec![mctspo_setting(k), ga_setting(population), trpo_setting(max_kl)]
}

/// Each registered algorithm at its default (`Algorithm::quick_grid`).
fn quick_grid(_env: &str, family: Family) -> Vec<GridSetting> {
    registered_grid(family, Algo::quick_grid)
}

/// The presets by name (`--preset`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PresetName {
    /// The paper's grid at the paper's budgets.
    Table1,
    /// The paper's bold cells (each family's best setting per task), its budgets and
    /// trials.
    #[value(name = "table1-best")]
    Table1Best,
    /// Every family on every task at a small budget: a few minutes on two cores.
    Quick,
    /// The paper's difficulty study: each family's best setting on MountainCar over
    /// power (5e6 steps) and Hopper over target_x (2e7), 5 trials.
    Difficulty,
}

impl PresetName {
    pub fn name(self) -> &'static str {
        match self {
            PresetName::Table1 => "table1",
            PresetName::Table1Best => "table1-best",
            PresetName::Quick => "quick",
            PresetName::Difficulty => "difficulty",
        }
    }
    pub fn preset(self) -> Preset {
        preset(self.name()).expect("every preset name has a preset")
    }
}

pub fn preset(name: &str) -> Result<Preset, SweepError> {
    let all_envs = ["acrobot", "mountain-car", "bipedal-walker", "hopper", "half-cheetah", "ant"];
    // The paper's budgets and trials: 20 trials of each classic task, 10 of each robot.
    let paper_envs = || -> Vec<EnvPlan> {
        all_envs
            .iter()
            .map(|&env| {
                let family = registry::find(env).map(|s| s.family).unwrap_or(Family::Classic);
                EnvPlan {
                    env,
                    steps: default_budget(family),
                    trials: if family == Family::Classic { 20 } else { 10 },
                }
            })
            .collect()
    };
    match name {
        "table1" => {
            Ok(Preset { name: "table1", envs: paper_envs(), grid: table1_grid, params: &[] })
        }
        "table1-best" => Ok(Preset {
            name: "table1-best",
            envs: paper_envs(),
            grid: table1_best_grid,
            params: &[],
        }),
        "quick" => Ok(Preset { name: "quick", envs: quick_envs(), grid: quick_grid, params: &[] }),
        "difficulty" => Ok(Preset {
            name: "difficulty",
            envs: vec![
                EnvPlan { env: "mountain-car", steps: 5_000_000, trials: 5 },
                EnvPlan { env: "hopper", steps: 20_000_000, trials: 5 },
            ],
            grid: table1_best_grid,
            params: DIFFICULTY_PARAMS,
        }),
        other => Err(SweepError::UnknownPreset(other.to_string())),
    }
}

/// The paper's difficulty remark (section 5): a stronger car, a nearer target. MountainCar's
/// power from gym's 0.0015 up to 0.004; Hopper's target from 1.5 m to 3 m (2 m is the
/// paper's).
const DIFFICULTY_PARAMS: &[(&str, &str, &[f64])] = &[
    ("mountain-car", "power", &[0.0015, 0.002, 0.0025, 0.003, 0.004]),
    ("hopper", "target_x", &[1.5, 2.0, 2.5, 3.0]),
];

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
