//! Table 1: rows algorithm x config, columns the envs, each cell a statistic over the
//! complete trials of the final best return (by default the mean; or the median, the
//! interquartile mean, or the success rate with its count), optionally with +- standard
//! error (mean only) and a 95% percentile-bootstrap interval; the best config of each
//! algorithm in each env in bold (Markdown). A pure function of the records: no path,
//! time or wall-clock figure appears in it. Runs still running are named in notes, never
//! averaged.

use std::fmt::Write as _;

use thiserror::Error;

use super::aggregates::bootstrap::{self, Interval};
use super::aggregates::format_sig;
use super::goal::GoalError;
use super::records::ScannedRun;
use super::statistic::Statistic;
use super::summary::{Summary, TrialOutcome};

/// Why a table could not be made.
#[derive(Debug, Error)]
pub enum TableError {
    /// An unknown table format.
    #[error("unknown table format `{0}`: expected md or csv")]
    Format(String),
    /// `--stderr` with a statistic other than the mean.
    #[error("--stderr is the standard error of the mean: it goes with --stat mean, not {0}")]
    StderrNeedsMean(&'static str),
    /// A `GoalError`, passed through.
    #[error(transparent)]
    Goal(#[from] GoalError),
}

/// `table --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A Markdown table.
    #[value(name = "md")]
    Markdown,
    /// CSV.
    Csv,
}

impl Format {
    /// Parses `md` or `csv`.
    pub fn parse(s: &str) -> Result<Self, TableError> {
        match s {
            "md" => Ok(Format::Markdown),
            "csv" => Ok(Format::Csv),
            other => Err(TableError::Format(other.to_string())),
        }
    }
}

/// Significant digits of the Markdown cells (Table 1 prints three: 0.684, -14.3, 741).
pub(crate) const MD_DIGITS: usize = 3;

/// The two-sided level of `--ci`: 95% intervals.
pub(crate) const CI_ALPHA: f64 = 0.05;

/// What a table shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableOptions {
    /// The statistic of each cell.
    pub stat: Statistic,
    /// +- standard error (mean only).
    pub stderr: bool,
    /// A 95% percentile-bootstrap interval per cell.
    pub ci: bool,
    /// Bold only among the cells of at least this many complete trials (`--min-trials`;
    /// 0: every cell competes, and a bold cell with fewer trials than its family's largest
    /// cell in that env is marked).
    pub min_trials: usize,
}

impl Default for TableOptions {
    fn default() -> Self {
        TableOptions { stat: Statistic::Mean, stderr: false, ci: false, min_trials: 0 }
    }
}

/// The mark after a bold cell that won with fewer trials than its family's largest cell
/// in that env.
pub(crate) const FEWER_TRIALS_MARK: &str = "†";

/// One cell's statistics over the complete trials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cell {
    pub(crate) n: usize,
    /// The table's statistic.
    pub(crate) value: f64,
    /// Sample std / sqrt(n) of the final best returns; `None` for a single trial.
    pub(crate) std_error: Option<f64>,
    /// Trials that reached the goal (success tables only).
    pub(crate) successes: Option<usize>,
    /// The 95% percentile-bootstrap interval of the statistic (with `--ci`).
    pub(crate) interval: Option<Interval>,
    /// The best config of its algorithm in this env (ties all count as best).
    pub(crate) best: bool,
    /// Best, with fewer complete trials than the largest cell of its algorithm in this
    /// env: a choice made between cells of unequal size.
    pub(crate) best_on_fewer_trials: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Row {
    pub(crate) algo: String,
    pub(crate) config: String,
    /// One per env column; `None` where the row has no complete trial in that env.
    pub(crate) cells: Vec<Option<Cell>>,
}

/// Table 1 built from run records.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub(crate) options: TableOptions,
    pub(crate) envs: Vec<String>,
    pub(crate) rows: Vec<Row>,
    /// One line per run still running or interrupted, in report order.
    pub incomplete: Vec<String>,
    /// One line per failed run, with its error when the record gives it.
    pub failed: Vec<String>,
    /// Complete records written before the recorder counted goal episodes (their success
    /// is read from the best return; their steps to the goal are unknown).
    pub(crate) legacy_goal_records: usize,
}

impl Table {
    /// The table of `records` (in report order, as `records::scan` returns them).
    pub fn build(records: &[ScannedRun], options: TableOptions) -> Result<Table, TableError> {
        if options.stderr && options.stat != Statistic::Mean {
            return Err(TableError::StderrNeedsMean(options.stat.name()));
        }
        let summary = Summary::new(records);
        let envs = summary.envs();
        let mut rows = Vec::new();
        for (algo, config) in summary.rows() {
            let mut cells = Vec::with_capacity(envs.len());
            for env in &envs {
                let cell = match summary.get(env, algo, config) {
                    Some(g) => cell(env, &g.outcomes(), options)?,
                    None => None,
                };
                cells.push(cell);
            }
            rows.push(Row { algo: algo.to_string(), config: config.to_string(), cells });
        }
        mark_best(&mut rows, envs.len(), options.stat, options.min_trials);
        let legacy_goal_records = records
            .iter()
            .filter(|r| r.is_complete() && (r.goal.is_none() || r.goal_inferred))
            .count();
        let line = |r: &ScannedRun| {
            let mut l = format!(
                "{}: {}, {} of {} env steps",
                r.name(),
                r.status.name(),
                r.env_steps,
                r.budget
            );
            if let Some(e) = &r.error {
                let _ = write!(l, ": {e}");
            }
            l
        };
        let (failed, incomplete): (Vec<&ScannedRun>, Vec<&ScannedRun>) =
            summary.incomplete().partition(|r| r.status == super::records::Status::Failed);
        let failed = failed.into_iter().map(line).collect();
        let incomplete = incomplete.into_iter().map(line).collect();
        Ok(Table {
            options,
            envs: envs.into_iter().map(String::from).collect(),
            rows,
            incomplete,
            failed,
            legacy_goal_records,
        })
    }

    /// The table in `format`.
    pub fn render(&self, format: Format) -> String {
        match format {
            Format::Markdown => self.to_markdown(),
            Format::Csv => self.to_csv(),
        }
    }

    /// The trial count shared by every non-empty cell, if they all share one.
    fn common_n(&self) -> Option<usize> {
        let mut ns = self.rows.iter().flat_map(|r| r.cells.iter().flatten().map(|c| c.n));
        let first = ns.next()?;
        ns.all(|n| n == first).then_some(first)
    }

    /// Markdown: the table, a legend line, then the incomplete runs if any.
    pub(crate) fn to_markdown(&self) -> String {
        let TableOptions { stat, stderr, .. } = self.options;
        let common_n = self.common_n();
        let mut s = String::from("| Algorithm | Config |");
        for env in &self.envs {
            let _ = write!(s, " {env} |");
        }
        s.push_str("\n| --- | --- |");
        for _ in &self.envs {
            s.push_str(" ---: |");
        }
        s.push('\n');
        for row in &self.rows {
            let _ = write!(s, "| {} | {} |", row.algo, row.config);
            for cell in &row.cells {
                let text = match cell {
                    None => "—".to_string(),
                    Some(c) => markdown_cell(stat, stderr, common_n, c),
                };
                let _ = write!(s, " {text} |");
            }
            s.push('\n');
        }
        s.push('\n');
        self.markdown_notes(&mut s, common_n);
        s
    }

    /// What the markdown table's numbers are, then the notes on old records and on the
    /// runs left out.
    fn markdown_notes(&self, s: &mut String, common_n: Option<usize>) {
        let TableOptions { stat, stderr, ci, min_trials } = self.options;
        let marked =
            self.rows.iter().flat_map(|r| r.cells.iter().flatten()).any(|c| c.best_on_fewer_trials);
        s.push_str(stat_legend(stat));
        if stderr {
            s.push_str(" ± standard error (sample std / sqrt(n))");
        }
        if ci {
            let _ = write!(
                s,
                "; [low, high]: {}% percentile bootstrap interval ({} resamples of the trials)",
                100.0 * (1.0 - CI_ALPHA),
                bootstrap::RESAMPLES
            );
        }
        s.push_str(if stat.higher_is_better() {
            "; bold: the best config of each algorithm in that env"
        } else {
            "; bold: the best config of each algorithm in that env (the fewest steps)"
        });
        if min_trials > 0 {
            let _ = write!(s, " among its cells of at least {min_trials} trials");
        }
        if marked {
            let _ = write!(
                s,
                "; {FEWER_TRIALS_MARK}: bold with fewer trials than the algorithm's largest \
                 cell in that env"
            );
        }
        match common_n {
            Some(n) => {
                let _ = write!(s, "; n = {n} trial{} per cell.", if n == 1 { "" } else { "s" });
            }
            None => s.push_str("; n = the cell's complete trials."),
        }
        s.push('\n');
        if self.legacy_goal_records > 0 {
            match stat {
                Statistic::Success => {
                    let _ = writeln!(
                        s,
                        "\n{} record(s) predate `best_reached_goal`: for those, success is a \
                         final best return >= half the task's goal bonus.",
                        self.legacy_goal_records
                    );
                }
                Statistic::StepsToGoal => {
                    let _ = writeln!(
                        s,
                        "\n{} record(s) predate `first_goal_env_steps`: for those, the steps \
                         are those of the first curve row whose best return is >= half the \
                         task's goal bonus (n/a where the curve was not read).",
                        self.legacy_goal_records
                    );
                }
                _ => {}
            }
        }
        if !self.incomplete.is_empty() {
            s.push_str("\nIncomplete runs (not averaged):\n");
            for line in &self.incomplete {
                let _ = writeln!(s, "- {line}");
            }
        }
        if !self.failed.is_empty() {
            s.push_str("\nFailed runs (not averaged; `sweep --retry-failed` runs them again):\n");
            for line in &self.failed {
                let _ = writeln!(s, "- {line}");
            }
        }
    }

    /// CSV: `algo,config,<env>...`, after each env `<env>_stderr` (with `--stderr`),
    /// `<env>_successes,<env>_trials` (success tables), `<env>_ci_low,<env>_ci_high`
    /// (with `--ci`); full-precision numbers, empty cells where a row has no complete
    /// trial. Notes about incomplete runs are not part of it (see [`Table::incomplete`]).
    pub(crate) fn to_csv(&self) -> String {
        let TableOptions { stat, stderr, ci, .. } = self.options;
        let counts = stat == Statistic::Success;
        let mut s = String::from("algo,config");
        for env in &self.envs {
            let _ = write!(s, ",{env}");
            if stderr {
                let _ = write!(s, ",{env}_stderr");
            }
            if counts {
                let _ = write!(s, ",{env}_successes,{env}_trials");
            }
            if ci {
                let _ = write!(s, ",{env}_ci_low,{env}_ci_high");
            }
        }
        s.push('\n');
        let opt = |v: Option<String>| v.unwrap_or_default();
        for row in &self.rows {
            let _ = write!(s, "{},{}", row.algo, row.config);
            for cell in &row.cells {
                let _ = write!(s, ",{}", opt(cell.map(|c| c.value.to_string())));
                if stderr {
                    let se = cell.and_then(|c| c.std_error).map(|v| v.to_string());
                    let _ = write!(s, ",{}", opt(se));
                }
                if counts {
                    let k = cell.and_then(|c| c.successes).map(|k| k.to_string());
                    let n = cell.map(|c| c.n.to_string());
                    let _ = write!(s, ",{},{}", opt(k), opt(n));
                }
                if ci {
                    let i = cell.and_then(|c| c.interval);
                    let _ = write!(
                        s,
                        ",{},{}",
                        opt(i.map(|i| i.low.to_string())),
                        opt(i.map(|i| i.high.to_string()))
                    );
                }
            }
            s.push('\n');
        }
        s
    }
}

/// What a cell of `stat` is, for the line under a table.
pub(super) fn stat_legend(stat: Statistic) -> &'static str {
    match stat {
        Statistic::Mean => "Mean over complete trials of the final best return",
        Statistic::Median => "Median over complete trials of the final best return",
        Statistic::Iqm => {
            "Interquartile mean (sorted, floor(n/4) dropped from each end, the rest \
             averaged) over complete trials of the final best return"
        }
        Statistic::Success => {
            "Fraction of complete trials that reached the goal (an episode of the run ended \
             on the task's goal, whatever its return), with the count"
        }
        Statistic::StepsToGoal => {
            "Median over complete trials of the charged env steps at the first goal \
             episode, a trial that never reached the goal counting as more than the \
             budget (`> budget`: half or more never reached it)"
        }
    }
}

/// A Markdown cell's number: three significant digits; for steps to the goal, `> budget`
/// for a censored median and `n/a` where older records cannot tell.
pub(super) fn cell_number(stat: Statistic, v: f64) -> String {
    if stat == Statistic::StepsToGoal {
        if v.is_nan() {
            return "n/a".into();
        }
        if v == f64::INFINITY {
            return "> budget".into();
        }
    }
    format_sig(v, MD_DIGITS)
}

/// One cell from its complete trials (in trial order); `None` for none.
pub(super) fn cell(
    env: &str,
    trials: &[TrialOutcome],
    options: TableOptions,
) -> Result<Option<Cell>, TableError> {
    let stat = options.stat;
    let finals: Vec<f64> = trials.iter().map(|t| t.best_return).collect();
    let scores = stat.scores(env, trials)?;
    let Some(value) = stat.aggregate(&scores) else { return Ok(None) };
    let interval = options.ci.then(|| {
        bootstrap::percentile_interval(
            &scores,
            |s| stat.aggregate(s).unwrap_or(f64::NAN),
            bootstrap::RESAMPLES,
            CI_ALPHA,
            bootstrap::SEED,
        )
    });
    Ok(Some(Cell {
        n: finals.len(),
        value,
        std_error: if stat == Statistic::Mean {
            super::aggregates::std_error(&finals)
        } else {
            None
        },
        // The indicators are 0 or 1, so their sum is the count.
        successes: (stat == Statistic::Success)
            .then(|| scores.iter().filter(|&&x| x > 0.0).count()),
        interval: interval.flatten(),
        best: false,
        best_on_fewer_trials: false,
    }))
}

/// Bold on the best value of each algorithm in each env (every config on a tie): the
/// highest, or for steps to the goal the lowest that is known and within the budget.
fn mark_best(rows: &mut [Row], n_envs: usize, stat: Statistic, min_trials: usize) {
    for e in 0..n_envs {
        let mut algos: Vec<String> = rows.iter().map(|r| r.algo.clone()).collect();
        algos.dedup();
        for algo in &algos {
            let cells = || rows.iter().filter(|r| &r.algo == algo).filter_map(|r| r.cells[e]);
            let most = cells().map(|c| c.n).max().unwrap_or(0);
            let values = cells().filter(|c| c.n >= min_trials).map(|c| c.value);
            let best = if stat.higher_is_better() {
                values.max_by(f64::total_cmp)
            } else {
                values.filter(|v| v.is_finite()).min_by(f64::total_cmp)
            };
            for r in rows.iter_mut().filter(|r| &r.algo == algo) {
                if let Some(c) = r.cells[e].as_mut() {
                    c.best = c.n >= min_trials && Some(c.value) == best;
                    c.best_on_fewer_trials = c.best && c.n < most;
                }
            }
        }
    }
}

/// One markdown cell: the statistic, its standard error and interval when asked for,
/// bold when best, and its successes or trial count.
fn markdown_cell(stat: Statistic, stderr: bool, common_n: Option<usize>, c: &Cell) -> String {
    let mut t = cell_number(stat, c.value);
    if stderr && let Some(se) = c.std_error {
        let _ = write!(t, " ± {}", format_sig(se, MD_DIGITS));
    }
    if let Some(i) = c.interval {
        let _ = write!(t, " [{}, {}]", cell_number(stat, i.low), cell_number(stat, i.high));
    }
    if c.best {
        t = format!("**{t}**");
    }
    if let Some(k) = c.successes {
        let _ = write!(t, " ({k}/{})", c.n);
    } else if common_n.is_none() {
        let _ = write!(t, " (n={})", c.n);
    }
    if c.best_on_fewer_trials {
        t.push_str(FEWER_TRIALS_MARK);
    }
    t
}
