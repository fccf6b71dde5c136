//! The goal bonus behind an env label of the records (`mountain-car`,
//! `mountain-car@power=0.002`): the registry entry of its task. Parameters do not change
//! a task's bonus.

use thiserror::Error;

use crate::envs::registry;

#[derive(Debug, Error, PartialEq)]
pub enum GoalError {
    #[error("env `{0}` in the records is not a registered task, so it has no goal bonus")]
    UnknownTask(String),
    #[error("task `{0}` has no goal, so success does not apply to it")]
    NoGoal(String),
}

/// The goal bonus of the task behind `env_label`.
pub(crate) fn goal_bonus(env_label: &str) -> Result<f64, GoalError> {
    let task = env_label.split_once('@').map_or(env_label, |(base, _)| base);
    let spec = registry::find(task).map_err(|_| GoalError::UnknownTask(env_label.to_string()))?;
    spec.goal_bonus.ok_or_else(|| GoalError::NoGoal(task.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_resolve_to_their_task() {
        assert_eq!(goal_bonus("mountain-car"), Ok(1.0));
        assert_eq!(goal_bonus("acrobot@y_goal=1.5"), Ok(1.0));
        assert_eq!(goal_bonus("ant@target_x=5"), Ok(1000.0));
        assert!(matches!(goal_bonus("pendulum"), Err(GoalError::UnknownTask(_))));
    }
}
