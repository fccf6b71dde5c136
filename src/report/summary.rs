//! Runs grouped by (env, algo, config): the final best returns of the complete trials and
//! the trials still running. Table, plot and check all read their numbers from here, so
//! "best config" and "mean best return" mean the same thing in all three.

use super::aggregates;
use super::records::{GoalOutcome, ScannedRun};

/// What a report reads of one complete trial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TrialOutcome {
    pub(crate) best_return: f64,
    /// `None` for a record written before the recorder counted goal episodes.
    pub(crate) goal: Option<GoalOutcome>,
}

/// One (env, algo, config) cell.
#[derive(Clone, Debug)]
pub(crate) struct Group<'a> {
    pub(crate) env: &'a str,
    pub(crate) algo: &'a str,
    pub(crate) config: &'a str,
    /// Complete trials, by trial index.
    pub(crate) complete: Vec<&'a ScannedRun>,
    /// Trials not complete, by trial index: named in notes, never averaged.
    pub(crate) incomplete: Vec<&'a ScannedRun>,
}

impl Group<'_> {
    /// The final best return of each complete trial, by trial index.
    pub(crate) fn finals(&self) -> Vec<f64> {
        // A complete record always carries a best return (records::scan checks it).
        self.complete.iter().filter_map(|r| r.best_return).collect()
    }

    /// The outcome of each complete trial, by trial index.
    pub(crate) fn outcomes(&self) -> Vec<TrialOutcome> {
        self.complete
            .iter()
            .filter_map(|r| {
                r.best_return.map(|best_return| TrialOutcome { best_return, goal: r.goal })
            })
            .collect()
    }

    /// Mean final best return over the complete trials.
    pub(crate) fn mean(&self) -> Option<f64> {
        aggregates::mean(&self.finals())
    }
}

/// All groups, in report order (records arrive sorted from `records::scan`).
#[derive(Clone, Debug)]
pub(crate) struct Summary<'a> {
    pub(crate) groups: Vec<Group<'a>>,
}

impl<'a> Summary<'a> {
    /// Groups `records`, which must be in report order (as `records::scan` returns them).
    pub(crate) fn new(records: &'a [ScannedRun]) -> Self {
        let mut groups: Vec<Group<'a>> = Vec::new();
        for r in records {
            let same = groups.last().is_some_and(|g| {
                g.env == r.env.as_str() && g.algo == r.algo.as_str() && g.config == r.config
            });
            if !same {
                groups.push(Group {
                    env: &r.env,
                    algo: &r.algo,
                    config: &r.config,
                    complete: Vec::new(),
                    incomplete: Vec::new(),
                });
            }
            let g = groups.last_mut().expect("just pushed");
            if r.is_complete() { g.complete.push(r) } else { g.incomplete.push(r) }
        }
        Summary { groups }
    }

    /// The env labels present, in report order.
    pub(crate) fn envs(&self) -> Vec<&'a str> {
        let mut v: Vec<&'a str> = Vec::new();
        for g in &self.groups {
            if v.last() != Some(&g.env) {
                v.push(g.env);
            }
        }
        v
    }

    /// The (algo, config) rows present in any env, in report order.
    pub(crate) fn rows(&self) -> Vec<(&'a str, &'a str)> {
        let mut v: Vec<(&'a str, &'a str)> =
            self.groups.iter().map(|g| (g.algo, g.config)).collect();
        v.sort_by(|a, b| {
            super::order::cmp_algo(a.0, b.0).then_with(|| super::order::cmp_config(a.1, b.1))
        });
        v.dedup();
        v
    }

    pub(crate) fn get(&self, env: &str, algo: &str, config: &str) -> Option<&Group<'a>> {
        self.groups.iter().find(|g| g.env == env && g.algo == algo && g.config == config)
    }

    /// The algorithms present in `env`, in report order.
    pub(crate) fn algos_in(&self, env: &str) -> Vec<&'a str> {
        let mut v: Vec<&'a str> = Vec::new();
        for g in self.groups.iter().filter(|g| g.env == env) {
            if v.last() != Some(&g.algo) {
                v.push(g.algo);
            }
        }
        v
    }

    /// The highest mean final best return of `algo` in `env` over its configs with at
    /// least `min_trials` complete trials (and at least one); `None` if it has none.
    pub(crate) fn best_mean(&self, env: &str, algo: &str, min_trials: usize) -> Option<f64> {
        self.groups
            .iter()
            .filter(|g| g.env == env && g.algo == algo && g.complete.len() >= min_trials)
            .filter_map(|g| g.mean())
            .max_by(f64::total_cmp)
    }

    /// The config of `algo` with the highest mean final best return in `env` among those
    /// with at least `min_trials` complete trials; on a tie the first in report order.
    pub(crate) fn best_group(
        &self,
        env: &str,
        algo: &str,
        min_trials: usize,
    ) -> Option<&Group<'a>> {
        let best = self.best_mean(env, algo, min_trials)?;
        self.groups.iter().find(|g| {
            g.env == env
                && g.algo == algo
                && g.complete.len() >= min_trials
                && g.mean() == Some(best)
        })
    }

    /// The most complete trials any config of `algo` has in `env`.
    pub(crate) fn most_trials(&self, env: &str, algo: &str) -> usize {
        self.groups
            .iter()
            .filter(|g| g.env == env && g.algo == algo)
            .map(|g| g.complete.len())
            .max()
            .unwrap_or(0)
    }

    /// Every run that is not complete, in report order.
    pub(crate) fn incomplete(&self) -> impl Iterator<Item = &'a ScannedRun> + '_ {
        self.groups.iter().flat_map(|g| g.incomplete.iter().copied())
    }
}
