//! The statistic a report computes per (env, algo, config) cell from its complete trials:
//! each trial gives a score (its final best return; for `success` 1 if it reached the
//! goal and 0 if not; for `steps-to-goal` the charged steps at its first goal episode,
//! +infinity if it never reached it), and the statistic aggregates the scores (mean,
//! median or interquartile mean; the success rate is the mean of the indicators; the
//! steps to the goal are a censored median). Bootstrap intervals and the probability of
//! improvement work on the same scores, so with `success` a change that only moves costs
//! changes nothing.

use super::aggregates::{iqm, mean, median, success};
use super::goal::{GoalError, goal_bonus};
use super::summary::TrialOutcome;

/// What a cell reports over its trials (`table --stat`, `plot --by-param --stat`,
/// `compare --stat`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Statistic {
    /// Mean final best return.
    #[value(help = "Mean final best return")]
    Mean,
    /// Median final best return.
    #[value(help = "Median final best return")]
    Median,
    /// Interquartile mean.
    #[value(help = "Interquartile mean: floor(n/4) trials dropped from each end")]
    Iqm,
    /// Fraction of trials that reached the goal.
    #[value(help = "Fraction of trials that reached the goal")]
    Success,
    /// Median over trials of `first_goal_env_steps`, a trial that never reached the
    /// goal counting as more than any budget (so the median is "> budget" once half or
    /// more never reached it). Lower is better.
    #[value(help = "Median charged steps to the first goal episode (censored: `> budget`)")]
    StepsToGoal,
}

impl Statistic {
    /// The statistic's name, as `--stat` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::Median => "median",
            Statistic::Iqm => "iqm",
            Statistic::Success => "success",
            Statistic::StepsToGoal => "steps-to-goal",
        }
    }

    /// Whether a higher value of this statistic is the better one.
    pub(crate) fn higher_is_better(self) -> bool {
        self != Statistic::StepsToGoal
    }

    /// The per-trial scores of the cell's `trials` (in their order) in env `env_label`.
    /// `success` reads the goal from the record, or for an older record without it the
    /// rule "final best >= half the goal bonus", and fails for a task without a goal;
    /// `steps-to-goal` gives NaN for an older record, which cannot tell.
    pub(crate) fn scores(
        self,
        env_label: &str,
        trials: &[TrialOutcome],
    ) -> Result<Vec<f64>, GoalError> {
        match self {
            Statistic::Success => {
                let bonus = goal_bonus(env_label)?;
                Ok(trials
                    .iter()
                    .map(|t| {
                        let reached = match t.goal {
                            Some(g) => g.reached(),
                            None => success::reached_goal(t.best_return, bonus),
                        };
                        if reached { 1.0 } else { 0.0 }
                    })
                    .collect())
            }
            Statistic::StepsToGoal => {
                goal_bonus(env_label)?;
                Ok(trials
                    .iter()
                    .map(|t| match t.goal {
                        Some(g) => g.first_goal_env_steps.map_or(f64::INFINITY, |s| s as f64),
                        None => f64::NAN,
                    })
                    .collect())
            }
            _ => Ok(trials.iter().map(|t| t.best_return).collect()),
        }
    }

    /// The statistic of the scores; `None` for no scores.
    pub(crate) fn aggregate(self, scores: &[f64]) -> Option<f64> {
        match self {
            Statistic::Mean | Statistic::Success => mean(scores),
            Statistic::Median => median::median(scores),
            Statistic::Iqm => iqm::iqm(scores),
            // One unknown trial makes the censored median unknown.
            Statistic::StepsToGoal if scores.iter().any(|s| s.is_nan()) => {
                (!scores.is_empty()).then_some(f64::NAN)
            }
            // An infinite middle value (half or more censored) stays infinite.
            Statistic::StepsToGoal => median::median(scores),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::records::GoalOutcome;

    fn trial(best_return: f64, goal: Option<(bool, Option<u64>)>) -> TrialOutcome {
        TrialOutcome {
            best_return,
            goal: goal.map(|(best_reached_goal, first_goal_env_steps)| GoalOutcome {
                best_reached_goal,
                first_goal_env_steps,
            }),
        }
    }

    #[test]
    fn success_reads_the_goal_episode_and_falls_back_for_old_records() {
        let trials = [
            // A goal episode whose electricity ate most of the bonus: still a success.
            trial(240.2, Some((true, Some(4_000_000)))),
            // 600 without a goal episode (not possible on these tasks, but the record says).
            trial(600.0, Some((false, None))),
            // Older records: half the bonus decides.
            trial(998.0, None),
            trial(240.2, None),
        ];
        let s = Statistic::Success.scores("hopper", &trials).unwrap();
        assert_eq!(s, [1.0, 0.0, 1.0, 0.0]);
        assert_eq!(Statistic::Success.aggregate(&s), Some(0.5));
    }

    #[test]
    fn steps_to_goal_is_a_censored_median() {
        let stat = Statistic::StepsToGoal;
        let t = |s: Option<u64>| trial(0.0, Some((s.is_some(), s)));
        let two_of_three = [t(Some(300)), t(None), t(Some(100))];
        let s = stat.scores("acrobot", &two_of_three).unwrap();
        assert_eq!(stat.aggregate(&s), Some(300.0));
        // Half never reached it: the median's upper middle is censored.
        let half = [t(Some(100)), t(None), t(Some(200)), t(None)];
        let s = stat.scores("acrobot", &half).unwrap();
        assert_eq!(stat.aggregate(&s), Some(f64::INFINITY));
        // An older record cannot tell.
        let s = stat.scores("acrobot", &[t(Some(100)), trial(0.9, None)]).unwrap();
        assert!(stat.aggregate(&s).unwrap().is_nan());
        assert!(!stat.higher_is_better());
    }
}
