//! The statistic a report computes per (env, algo, config) cell from the final best
//! returns of its complete trials: each trial gives a score (its final best return, or
//! for `success` 1 if it reached the goal and 0 if not), and the statistic aggregates
//! the scores (mean, median or interquartile mean; the success rate is the mean of the
//! indicators). Bootstrap intervals and the probability of improvement work on the same
//! scores, so with `success` a change that only moves costs changes nothing.

use super::goal::{GoalError, goal_bonus};
use super::stats::{iqm, mean, median, success};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Statistic {
    Mean,
    Median,
    Iqm,
    Success,
}

impl Statistic {
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::Median => "median",
            Statistic::Iqm => "iqm",
            Statistic::Success => "success",
        }
    }

    /// The per-trial scores of the cell's `finals` (in their order) in env `env_label`;
    /// only `success` reads the task's goal bonus, and fails without one.
    pub fn scores(self, env_label: &str, finals: &[f64]) -> Result<Vec<f64>, GoalError> {
        match self {
            Statistic::Success => Ok(success::indicators(finals, goal_bonus(env_label)?)),
            _ => Ok(finals.to_vec()),
        }
    }

    /// The statistic of the scores; `None` for no scores.
    pub fn aggregate(self, scores: &[f64]) -> Option<f64> {
        match self {
            Statistic::Mean | Statistic::Success => mean(scores),
            Statistic::Median => median::median(scores),
            Statistic::Iqm => iqm::iqm(scores),
        }
    }
}
