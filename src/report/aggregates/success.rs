//! Success: a run reached the goal iff its final best return is at least half of the
//! task's goal bonus (the sparse reward of the goal step). The success rate of a cell is
//! the mean of the indicators, 1 for a run that reached the goal and 0 for one that did
//! not.

/// Whether a final best return counts as reaching the goal: `best >= goal_bonus / 2`.
pub(crate) fn reached_goal(final_best: f64, goal_bonus: f64) -> bool {
    final_best >= 0.5 * goal_bonus
}

/// How many of `finals` reached the goal.
#[cfg(test)]
pub(crate) fn success_count(finals: &[f64], goal_bonus: f64) -> usize {
    finals.iter().filter(|&&f| reached_goal(f, goal_bonus)).count()
}

/// 1.0 for each final best return that reached the goal, 0.0 for the others, in order.
#[cfg(test)]
pub(crate) fn indicators(finals: &[f64], goal_bonus: f64) -> Vec<f64> {
    finals.iter().map(|&f| if reached_goal(f, goal_bonus) { 1.0 } else { 0.0 }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_the_bonus_is_the_line() {
        // Classic tasks: bonus 1, a success is 1 minus small costs, a miss costs only.
        let finals = [0.934, -0.0001, 0.5, 0.49999, -0.02];
        assert_eq!(success_count(&finals, 1.0), 2, "0.934 and exactly 0.5");
        assert_eq!(indicators(&finals, 1.0), [1.0, 0.0, 1.0, 0.0, 0.0]);
        // MuJoCo: bonus 1000.
        assert_eq!(success_count(&[998.2, -2.3, 500.0, 499.9], 1000.0), 2);
        assert_eq!(success_count(&[], 1.0), 0);
    }
}
