//! The named grids (`--preset`): Table 1's family grids, its bold cells, the baselines
//! on the same tasks, the quick benchmark and the difficulty study, each as envs with
//! budgets and trial counts and a grid of settings per task, in blocks whose run indices
//! never move.

use super::*;
use crate::algos::{Algo, RawSettings};
use crate::envs::Family;
use crate::envs::registry::{self};
use crate::run::default_budget;

/// One algorithm setting of a preset's grid.
#[derive(Clone, Debug)]
pub(crate) struct GridSetting {
    pub(crate) algo: Algo,
    pub(crate) settings: RawSettings,
}

/// Per-env budget and trial count of a preset.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EnvPlan {
    pub(crate) env: &'static str,
    pub(crate) steps: u64,
    pub(crate) trials: u32,
}

/// The settings of one algorithm on one task (its registry name and family).
pub(crate) type SettingsOf = fn(Algo, &str, Family) -> Vec<RawSettings>;

/// A part of a preset's grid: some algorithms and their settings per task.
#[derive(Clone, Debug)]
pub(crate) struct Block {
    pub(crate) algos: Vec<Algo>,
    pub(crate) settings: SettingsOf,
}

impl Block {
    /// The block's settings on a task, algorithm by algorithm in the block's order.
    pub(crate) fn grid(&self, env: &str, family: Family) -> Vec<GridSetting> {
        self.algos
            .iter()
            .flat_map(|&algo| {
                (self.settings)(algo, env, family)
                    .into_iter()
                    .map(move |settings| GridSetting { algo, settings })
            })
            .collect()
    }
}

/// A named grid.
///
/// Its runs are numbered block by block, and inside a block env by env (each env's
/// parameter variants in order), then setting, then trial. A block is never changed once
/// a preset has been published: an algorithm that joins a preset comes as a block after
/// the others, so its runs take the indices after every existing run and no `--only`
/// line or Slurm array written before moves.
#[derive(Clone, Debug)]
pub struct Preset {
    pub(crate) name: &'static str,
    pub(crate) envs: Vec<EnvPlan>,
    /// The grid, in the order its parts joined the preset.
    pub(crate) blocks: Vec<Block>,
    /// Task-parameter grids of the preset: (env, parameter, values). A `--param` grid of
    /// the same parameter replaces the preset's.
    pub(crate) params: &'static [(&'static str, &'static str, &'static [f64])],
}

impl Preset {
    /// Every setting of the preset on a task, in index order.
    pub(crate) fn grid(&self, env: &str, family: Family) -> Vec<GridSetting> {
        self.blocks.iter().flat_map(|b| b.grid(env, family)).collect()
    }
}

/// The paper's three families, in the order of its Table 1.
pub(crate) const PAPER_ALGOS: [Algo; 3] = [Algo::Mctspo, Algo::DeepGa, Algo::Trpo];

/// The baselines added beside the paper's families, in the order they were added.
pub(crate) const BASELINE_ALGOS: [Algo; 2] = [Algo::OpenAiEs, Algo::NoveltySearch];

/// Each algorithm's own grid of `--preset table1` (`Algorithm::table1_grid`: the paper's
/// MCTSPO k = alpha in {0.3, 0.5, 0.8}, Deep GA population {100, 500, 1000}, TRPO max KL
/// {0.1, 1.0}).
fn table1_settings(algo: Algo, _env: &str, family: Family) -> Vec<RawSettings> {
    algo.table1_grid(family)
}

/// Each algorithm at its default (`Algorithm::quick_grid`).
fn quick_settings(algo: Algo, _env: &str, family: Family) -> Vec<RawSettings> {
    algo.quick_grid(family)
}

/// The paper's bold cells: per task, the best setting of each family in the paper's
/// Table 1 (MCTSPO k = alpha = 0.5 on the classic tasks, 0.3 elsewhere; Deep GA p1000 on
/// Acrobot, MountainCar, HalfCheetah and Hopper, p500 on BipedalWalker, p100 on Ant;
/// TRPO max KL 1 on BipedalWalker and Hopper, 0.1 elsewhere). A task outside the six
/// (`hopper-gym`, say) takes its base task's cells; a task the paper did not run, its
/// family's table1 grid.
fn table1_best_settings(algo: Algo, env: &str, family: Family) -> Vec<RawSettings> {
    let base = env.strip_suffix("-gym").unwrap_or(env);
    let (k, population, max_kl) = match base {
        "acrobot" | "mountain-car" => ("0.5", "1000", "0.1"),
        "bipedal-walker" => ("0.3", "500", "1.0"),
        "hopper" => ("0.3", "1000", "1.0"),
        "half-cheetah" => ("0.3", "1000", "0.1"),
        "ant" => ("0.3", "100", "0.1"),
        _ => return table1_settings(algo, env, family),
    };
    let pairs: &[(&str, &str)] = match algo {
        Algo::Mctspo => &[("k", k), ("alpha", k)],
        Algo::DeepGa => &[("population", population)],
        Algo::Trpo => &[("max-kl", max_kl)],
        _ => return table1_settings(algo, env, family),
    };
    vec![RawSettings::from_pairs(pairs)]
}

/// The paper's families as one block, then every other algorithm of `registered` as a
/// block of its own in registry order: a new algorithm's line at the registry's end adds
/// its runs after every existing run.
fn every_algorithm(registered: &[Algo], settings: SettingsOf) -> Vec<Block> {
    let mut blocks = vec![Block { algos: PAPER_ALGOS.to_vec(), settings }];
    for &algo in registered.iter().filter(|a| !PAPER_ALGOS.contains(a)) {
        blocks.push(Block { algos: vec![algo], settings });
    }
    blocks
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
    /// OpenAI-ES and novelty search on the paper's tasks, budgets and trials (their own
    /// grids: sigma {0.02, 0.1}; NS-ES and NSR-ES).
    Baselines,
    /// Every family on every task at a small budget: a few minutes on two cores.
    Quick,
    /// The paper's difficulty study: each family's best setting on MountainCar over
    /// power (5e6 steps) and Hopper over target_x (2e7), 5 trials.
    Difficulty,
}

impl PresetName {
    pub(crate) fn name(self) -> &'static str {
        match self {
            PresetName::Table1 => "table1",
            PresetName::Table1Best => "table1-best",
            PresetName::Baselines => "baselines",
            PresetName::Quick => "quick",
            PresetName::Difficulty => "difficulty",
        }
    }
    /// The preset this name stands for.
    pub fn preset(self) -> Preset {
        preset(self.name()).expect("every preset name has a preset")
    }
}

/// The preset called `name`.
pub(crate) fn preset(name: &str) -> Result<Preset, SweepError> {
    preset_of(name, &Algo::ALL)
}

/// The preset called `name` in a build that registers the algorithms `registered` (in
/// registry order): the presets that take every algorithm (`quick`) take these.
pub(crate) fn preset_of(name: &str, registered: &[Algo]) -> Result<Preset, SweepError> {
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
    let paper = |settings: SettingsOf| vec![Block { algos: PAPER_ALGOS.to_vec(), settings }];
    let (name, envs, blocks, params) = match name {
        "table1" => ("table1", paper_envs(), paper(table1_settings), &[][..]),
        "table1-best" => ("table1-best", paper_envs(), paper(table1_best_settings), &[][..]),
        "baselines" => (
            "baselines",
            paper_envs(),
            vec![Block { algos: BASELINE_ALGOS.to_vec(), settings: table1_settings }],
            &[][..],
        ),
        "quick" => ("quick", quick_envs(), every_algorithm(registered, quick_settings), &[][..]),
        "difficulty" => (
            "difficulty",
            vec![
                EnvPlan { env: "mountain-car", steps: 5_000_000, trials: 5 },
                EnvPlan { env: "hopper", steps: 20_000_000, trials: 5 },
            ],
            paper(table1_best_settings),
            DIFFICULTY_PARAMS,
        ),
        other => return Err(SweepError::UnknownPreset(other.to_string())),
    };
    Ok(Preset { name, envs, blocks, params })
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn lines(preset: &Preset) -> Vec<String> {
        let runs = plan(preset, &SweepOptions::default(), Path::new("/x")).unwrap();
        runs.iter().map(|r| r.list_line()).collect()
    }

    /// A build with fewer algorithms (the registry's first n, as before the later lines
    /// were added) plans a prefix of every preset: adding an algorithm moves no index.
    #[test]
    fn an_added_algorithm_moves_no_index() {
        for name in ["table1", "table1-best", "baselines", "quick", "difficulty"] {
            let full = lines(&preset_of(name, &Algo::ALL).unwrap());
            for n in PAPER_ALGOS.len()..Algo::ALL.len() {
                let fewer = lines(&preset_of(name, &Algo::ALL[..n]).unwrap());
                assert!(fewer.len() <= full.len(), "{name} with {n} algorithms");
                assert_eq!(fewer[..], full[..fewer.len()], "{name} with {n} algorithms");
            }
        }
    }

    /// A block added to a preset adds runs after the existing ones.
    #[test]
    fn a_later_block_comes_after_every_run() {
        for name in ["table1", "baselines", "quick"] {
            let full = preset(name).unwrap();
            let mut first = full.clone();
            first.blocks.truncate(1);
            let (all, some) = (lines(&full), lines(&first));
            assert_eq!(all[..some.len()], some[..], "{name}");
        }
    }

    #[test]
    fn table1_is_the_papers_three_families_and_quick_has_every_algorithm() {
        let algos = |name: &str| -> Vec<Algo> {
            let mut a: Vec<Algo> =
                preset(name).unwrap().blocks.iter().flat_map(|b| b.algos.clone()).collect();
            a.sort();
            a
        };
        assert_eq!(algos("table1"), PAPER_ALGOS.to_vec());
        assert_eq!(algos("table1-best"), PAPER_ALGOS.to_vec());
        assert_eq!(algos("baselines"), BASELINE_ALGOS.to_vec());
        assert_eq!(algos("quick"), Algo::ALL.to_vec());
    }
}
