//! Two sweep directories, BASE and NEW, judged cell by cell: for every (env, algo,
//! config) with complete trials in both, the statistic on each side, their difference
//! NEW - BASE with a two-sided (1 - alpha) percentile-bootstrap interval (each side's
//! trials resampled on its own, in trial-index order, from the fixed seed), and the
//! probability that a random NEW trial beats a random BASE trial (ties count half), both
//! on the statistic's per-trial scores. The verdict is `worse` when the whole interval
//! lies below zero, `better` when above, else `same`. Cells in only one directory, cells
//! without a complete trial on one side and runs that are not complete are listed in
//! notes, not judged; a budget that differs between the sides is noted, not refused.

use std::cmp::Ordering;
use std::fmt::Write as _;

use thiserror::Error;

use super::aggregates::bootstrap::{self, Interval};
use super::aggregates::improvement::probability_of_improvement;
use super::goal::GoalError;
use super::order;
use super::records::ScannedRun;
use super::statistic::Statistic;
use super::summary::{Group, Summary};

/// Why two sets of runs could not be compared.
#[derive(Debug, Error)]
pub enum CompareError {
    #[error(
        "--alpha {}: expected a number strictly between 0 and 1",
        crate::number_text::shortest(*.0)
    )]
    /// A significance level outside (0, 1).
    Alpha(f64),
    /// With the notes on what was left out, one `note:` line each after the error.
    #[error(
        "no (env, algo, config) cell has complete trials in both directories (base: {base} \
         such cells, new: {new}){}",
        note_lines(.notes)
    )]
    NoSharedCell {
        /// Runs in the base set.
        base: usize,
        /// Runs in the new set.
        new: usize,
        /// How the sets differ.
        notes: Vec<String>,
    },
    /// A `GoalError`, passed through.
    #[error(transparent)]
    Goal(#[from] GoalError),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Verdict {
    Better,
    Worse,
    Same,
}

impl Verdict {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Verdict::Better => "better",
            Verdict::Worse => "worse",
            Verdict::Same => "same",
        }
    }

    /// `worse` iff the interval lies wholly below zero, `better` iff wholly above.
    pub(crate) fn of(interval: Interval) -> Verdict {
        if interval.high < 0.0 {
            Verdict::Worse
        } else if interval.low > 0.0 {
            Verdict::Better
        } else {
            Verdict::Same
        }
    }
}

/// One judged cell.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CellComparison {
    pub(crate) env: String,
    pub(crate) algo: String,
    pub(crate) config: String,
    pub(crate) n_base: usize,
    pub(crate) n_new: usize,
    pub(crate) base: f64,
    pub(crate) new: f64,
    /// `new - base`.
    pub(crate) diff: f64,
    pub(crate) interval: Interval,
    pub(crate) p_improve: f64,
    pub(crate) verdict: Verdict,
    /// `compare --by-env`: the BASE cell (`algo-config`) this NEW cell was judged
    /// against; `None` when both are the same cell.
    pub(crate) base_cell: Option<String>,
}

impl CellComparison {
    /// `compare env=... algo=... config=... n_base=... ... verdict=...`.
    pub(crate) fn line(&self) -> String {
        format!(
            "compare env={} algo={} config={} n_base={} n_new={} base={} new={} diff={} \
             ci_low={} ci_high={} p_improve={} verdict={}",
            self.env,
            self.algo,
            self.config,
            self.n_base,
            self.n_new,
            number(self.base),
            number(self.new),
            number(self.diff),
            number(self.interval.low),
            number(self.interval.high),
            number(self.p_improve),
            self.verdict.name()
        ) + &self.base_cell.as_ref().map(|c| format!(" base_cell={c}")).unwrap_or_default()
    }
}

/// Every judged cell in report order, and the notes on what was not judged.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub(crate) cells: Vec<CellComparison>,
    /// One line each, in report order: runs not complete, cells not judged, budgets that
    /// differ.
    pub notes: Vec<String>,
}

impl Comparison {
    /// Whether any cell is judged worse.
    pub fn any_worse(&self) -> bool {
        self.cells.iter().any(|c| c.verdict == Verdict::Worse)
    }

    /// The `compare ...` lines, one per judged cell.
    pub fn render(&self) -> String {
        let mut s = String::new();
        for c in &self.cells {
            let _ = writeln!(s, "{}", c.line());
        }
        s
    }
}

fn note_lines(notes: &[String]) -> String {
    notes.iter().map(|n| format!("\nnote: {n}")).collect()
}

/// A number in a compare line: rounded to 6 significant digits, printed in its shortest
/// plain form (`0.302`, `-0.333333`, `1000.5`).
pub(crate) fn number(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let r: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    // No `-0`: a difference that rounds to zero is zero.
    if r == 0.0 { "0".to_string() } else { r.to_string() }
}

fn key_cmp(a: (&str, &str, &str), b: (&str, &str, &str)) -> Ordering {
    order::cmp_env(a.0, b.0)
        .then_with(|| order::cmp_algo(a.1, b.1))
        .then_with(|| order::cmp_config(a.2, b.2))
}

fn cell_name(env: &str, algo: &str, config: &str) -> String {
    format!("env={env} algo={algo} config={config}")
}

/// The budgets of a group's runs, distinct, ascending, `/`-joined.
fn budgets(g: &Group) -> String {
    let mut b: Vec<u64> = g.complete.iter().map(|r| r.budget).collect();
    b.sort_unstable();
    b.dedup();
    b.iter().map(u64::to_string).collect::<Vec<_>>().join("/")
}

fn not_complete_note(side: &str, r: &ScannedRun) -> String {
    format!(
        "{side}: {} is {} ({} of {} env steps), not judged",
        r.name(),
        r.status.name(),
        r.env_steps,
        r.budget
    )
}

/// `alpha` must lie strictly between 0 and 1.
pub fn check_alpha(alpha: f64) -> Result<(), CompareError> {
    if alpha > 0.0 && alpha < 1.0 { Ok(()) } else { Err(CompareError::Alpha(alpha)) }
}

/// The statistics `compare --stat` takes: those with a per-trial score to resample.
pub const COMPARED: [Statistic; 2] = [Statistic::Mean, Statistic::Success];

/// Judges NEW against BASE with `stat` at level 1 - `alpha`.
pub fn compare(
    base: &[ScannedRun],
    new: &[ScannedRun],
    stat: Statistic,
    alpha: f64,
) -> Result<Comparison, CompareError> {
    check_alpha(alpha)?;
    let (sb, sn) = (Summary::new(base), Summary::new(new));
    let mut keys: Vec<(&str, &str, &str)> =
        sb.groups.iter().chain(&sn.groups).map(|g| (g.env, g.algo, g.config)).collect();
    keys.sort_by(|a, b| key_cmp(*a, *b));
    keys.dedup();

    let mut cells = Vec::new();
    let mut notes = Vec::new();
    for (env, algo, config) in keys {
        let gb = sb.get(env, algo, config);
        let gn = sn.get(env, algo, config);
        for (side, g) in [("base", gb), ("new", gn)] {
            for r in g.map_or(&[][..], |g| &g.incomplete[..]) {
                notes.push(not_complete_note(side, r));
            }
        }
        let name = cell_name(env, algo, config);
        let (gb, gn) = match (gb, gn) {
            (Some(b), Some(n)) if !b.complete.is_empty() && !n.complete.is_empty() => (b, n),
            (Some(b), Some(_)) => {
                let side = if b.complete.is_empty() { "base" } else { "new" };
                notes.push(format!("no complete trial in {side}, not judged: {name}"));
                continue;
            }
            (Some(b), None) => {
                notes.push(format!("only in base, not judged: {name} (n={})", b.complete.len()));
                continue;
            }
            (None, Some(n)) => {
                notes.push(format!("only in new, not judged: {name} (n={})", n.complete.len()));
                continue;
            }
            (None, None) => continue,
        };
        let (bb, bn) = (budgets(gb), budgets(gn));
        if bb != bn {
            notes.push(format!("budget differs, compared anyway: {name} base={bb} new={bn}"));
        }
        cells.push(judge(gb, gn, stat, alpha)?);
    }
    judged(cells, notes, &sb, &sn)
}

/// The comparison, or the refusal when no cell was judged.
fn judged(
    cells: Vec<CellComparison>,
    notes: Vec<String>,
    sb: &Summary,
    sn: &Summary,
) -> Result<Comparison, CompareError> {
    if cells.is_empty() {
        let with_complete =
            |s: &Summary| s.groups.iter().filter(|g| !g.complete.is_empty()).count();
        return Err(CompareError::NoSharedCell {
            base: with_complete(sb),
            new: with_complete(sn),
            notes,
        });
    }
    Ok(Comparison { cells, notes })
}

fn judge(
    base: &Group,
    new: &Group,
    stat: Statistic,
    alpha: f64,
) -> Result<CellComparison, CompareError> {
    let sb = stat.scores(base.env, &base.outcomes())?;
    let sn = stat.scores(new.env, &new.outcomes())?;
    let aggregate = |s: &[f64]| stat.aggregate(s).unwrap_or(f64::NAN);
    let (b, n) = (aggregate(&sb), aggregate(&sn));
    // Both sides are non-empty here, so the interval and the probability exist.
    let interval = bootstrap::difference_interval(
        &sb,
        &sn,
        aggregate,
        bootstrap::RESAMPLES,
        alpha,
        bootstrap::SEED,
    )
    .unwrap_or(Interval { low: f64::NAN, high: f64::NAN });
    Ok(CellComparison {
        env: base.env.to_string(),
        algo: base.algo.to_string(),
        config: base.config.to_string(),
        n_base: sb.len(),
        n_new: sn.len(),
        base: b,
        new: n,
        diff: n - b,
        interval,
        p_improve: probability_of_improvement(&sb, &sn).unwrap_or(f64::NAN),
        verdict: Verdict::of(interval),
        base_cell: None,
    })
}

/// `compare --by-env`: every NEW cell judged against BASE's one cell of the same task
/// (another method against a published cell: CMA-ES against MCTSPO's bold Hopper cell).
/// A task with no BASE cell, or with several, is a note and not judged.
pub fn compare_by_env(
    base: &[ScannedRun],
    new: &[ScannedRun],
    stat: Statistic,
    alpha: f64,
) -> Result<Comparison, CompareError> {
    check_alpha(alpha)?;
    let (sb, sn) = (Summary::new(base), Summary::new(new));
    let mut cells = Vec::new();
    let mut notes = Vec::new();
    let mut groups: Vec<&Group> = sn.groups.iter().filter(|g| !g.complete.is_empty()).collect();
    groups.sort_by(|a, b| key_cmp((a.env, a.algo, a.config), (b.env, b.algo, b.config)));
    for gn in groups {
        let name = cell_name(gn.env, gn.algo, gn.config);
        let bases: Vec<&Group> =
            sb.groups.iter().filter(|g| g.env == gn.env && !g.complete.is_empty()).collect();
        let gb = match bases[..] {
            [one] => one,
            [] => {
                notes.push(format!("no base cell of {}, not judged: {name}", gn.env));
                continue;
            }
            _ => {
                notes.push(format!(
                    "base has {} cells of {}, not judged: {name} (--by-env wants one a task)",
                    bases.len(),
                    gn.env
                ));
                continue;
            }
        };
        let (bb, bn) = (budgets(gb), budgets(gn));
        if bb != bn {
            notes.push(format!("budget differs, compared anyway: {name} base={bb} new={bn}"));
        }
        let mut c = judge(gb, gn, stat, alpha)?;
        c.algo = gn.algo.to_string();
        c.config = gn.config.to_string();
        c.base_cell = Some(format!("{}-{}", gb.algo, gb.config));
        cells.push(c);
    }
    judged(cells, notes, &sb, &sn)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_to_six_significant_digits() {
        assert_eq!(number(0.302), "0.302");
        assert_eq!(number(2.0 / 3.0), "0.666667");
        assert_eq!(number(-1.0 / 3.0), "-0.333333");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(1000.5), "1000.5");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(0.93466681969), "0.934667");
        assert_eq!(number(-0.0000851620790781453), "-0.0000851621");
    }

    #[test]
    fn verdict_needs_the_whole_interval_on_one_side() {
        let v = |low, high| Verdict::of(Interval { low, high });
        assert_eq!(v(-0.5, -0.1), Verdict::Worse);
        assert_eq!(v(-0.5, 0.0), Verdict::Same);
        assert_eq!(v(0.0, 0.0), Verdict::Same);
        assert_eq!(v(0.1, 0.5), Verdict::Better);
    }
}
