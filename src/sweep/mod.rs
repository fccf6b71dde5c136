//! Sweeps: grid presets (`preset`), the plan of runs ([`plan`]), the parallel runner and
//! resume ([`execute`]), run claims (`claim`), cost estimates ([`estimate`]), the part
//! of a plan a process runs and what it exits with ([`outcome`]), the signal handlers
//! ([`signals`]) and one run as `mctspo run` starts it ([`single`]) (docs/design.md §2-3,
//! §6).
//!
//! A sweep is a list of runs with stable indices: the preset's blocks in the order they
//! joined it, inside a block envs in the preset's order (each env's parameter variants in
//! the order given), then algorithm, then config in preset order, then trial
//! ([`preset::Preset`]). Trial k uses seed k. Runs whose record says
//! `complete` are skipped, so a killed sweep started again reruns exactly the runs that
//! were in flight or not started, and ends with the same files.

use thiserror::Error;

pub(crate) mod claim;
pub mod estimate;
pub(crate) mod execute;
pub mod outcome;
pub(crate) mod plan;
pub(crate) mod preset;
pub mod signals;
pub mod single;

pub use execute::*;
pub use plan::*;
pub use preset::*;

use crate::algos::RunError;
use crate::envs::EnvError;

/// Why a sweep could not be planned or run.
#[derive(Debug, Error)]
pub enum SweepError {
    /// An unknown preset name.
    #[error("unknown preset `{0}` (known: table1, table1-best, baselines, quick, difficulty)")]
    UnknownPreset(String),
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A `RunError`, passed through.
    #[error(transparent)]
    Run(#[from] RunError),
    /// An invalid option, as text.
    #[error("{0}")]
    Bad(String),
}

/// The largest step budget a run accepts (as `run --steps`).
pub(crate) const MAX_BUDGET: u64 = 1_000_000_000_000_000;

/// The most trials per setting a sweep takes (`--trials`).
pub(crate) const MAX_TRIALS: u32 = 10_000;

/// The most runs one plan holds: a plan is listed and written whole, so its size is
/// bounded before any of it is built.
pub(crate) const MAX_PLANNED_RUNS: usize = 1_000_000;

/// Why a text or a number is no step budget: the one message every front end shows after
/// the argument's name in its own syntax (`--steps 0: ...`, `steps=0: ...`).
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
#[error("expected a whole number of env steps from 1 to {:e}", MAX_BUDGET)]
pub struct BudgetError;

/// A budget as `--steps` takes it (`5e6`, `200000`): a whole number from 1 to
/// `MAX_BUDGET`.
pub fn parse_budget(s: &str) -> Result<u64, BudgetError> {
    let v: f64 = s.trim().parse().map_err(|_| BudgetError)?;
    if v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v <= MAX_BUDGET as f64 {
        Ok(v as u64)
    } else {
        Err(BudgetError)
    }
}

/// A budget from 1 to [`MAX_BUDGET`], as a number (what [`parse_budget`] checks of text).
pub(crate) fn check_budget(n: u64) -> Result<u64, BudgetError> {
    if (1..=MAX_BUDGET).contains(&n) { Ok(n) } else { Err(BudgetError) }
}

/// The most worker threads or side-by-side runs a process starts (`--threads`, `--jobs`).
pub(crate) const MAX_WORKERS: usize = 1024;

/// Why a text or a number is no worker count (`--threads`, `--jobs`, `threads=`,
/// `num_threads=`), in one message for every front end.
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
#[error("expected a whole number of workers from 1 to {MAX_WORKERS}")]
pub struct WorkersError;

/// `--threads` / `--jobs`: a whole number of workers in 1..=`MAX_WORKERS`.
pub fn parse_workers(s: &str) -> Result<usize, WorkersError> {
    s.trim().parse::<usize>().map_err(|_| WorkersError).and_then(check_workers)
}

/// A worker count from 1 to `MAX_WORKERS`, as a number (what [`parse_workers`] checks of
/// text, for a front end that has the number already).
pub fn check_workers(n: usize) -> Result<usize, WorkersError> {
    if (1..=MAX_WORKERS).contains(&n) { Ok(n) } else { Err(WorkersError) }
}

/// The workers a process starts when not told: `RAYON_NUM_THREADS` when set (and
/// positive), else every core, at most `MAX_WORKERS`.
pub fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n: &usize| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .min(MAX_WORKERS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_are_whole_numbers_from_one_to_the_maximum() {
        assert_eq!(parse_budget("5e6"), Ok(5_000_000));
        assert_eq!(parse_budget(" 200000 "), Ok(200_000));
        assert_eq!(parse_budget("1e15"), Ok(MAX_BUDGET));
        for bad in ["0", "-5", "2.5", "1.1e15", "inf", "NaN", "five", ""] {
            assert_eq!(parse_budget(bad), Err(BudgetError), "{bad}");
        }
        assert_eq!(check_budget(MAX_BUDGET), Ok(MAX_BUDGET));
        assert_eq!(check_budget(0), Err(BudgetError));
        assert_eq!(check_budget(MAX_BUDGET + 1), Err(BudgetError));
        assert_eq!(BudgetError.to_string(), "expected a whole number of env steps from 1 to 1e15");
    }

    #[test]
    fn worker_counts_are_from_one_to_the_maximum() {
        assert_eq!(parse_workers("2"), Ok(2));
        assert_eq!(parse_workers("1024"), Ok(MAX_WORKERS));
        for bad in ["0", "1025", "-1", "1.5", "two", ""] {
            assert_eq!(parse_workers(bad), Err(WorkersError), "{bad}");
        }
        assert_eq!(check_workers(0), Err(WorkersError));
        assert_eq!(WorkersError.to_string(), "expected a whole number of workers from 1 to 1024");
    }
}
