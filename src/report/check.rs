//! The CI regression check: final mean best returns against a thresholds file.
//!
//! The file is CSV with the header `env,algo,config,min_mean_best_return`; blank lines
//! and lines starting with `#` are skipped; spaces around fields are ignored. Config `*` matches every config of that env and algo that has a complete
//! run, and each must meet the minimum. A row that matches no complete run, or a file that
//! is not of this form, is an error (exit 2 at the command line); a mean below its minimum
//! is a shortfall (exit 1).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::records::ScannedRun;
use super::summary::Summary;

/// Why the thresholds could not be checked.
#[derive(Debug, Error)]
pub enum CheckError {
    /// The thresholds file could not be read.
    #[error("cannot read thresholds file {}: {reason}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A line of the thresholds file does not parse.
    #[error("thresholds file {} line {line}: {message}", path.display())]
    Malformed {
        /// The file concerned.
        path: PathBuf,
        /// The line number.
        line: u64,
        /// What went wrong.
        message: String,
    },
    #[error(
        "thresholds file {} line {line}: env={env} algo={algo} config={config} matches no complete run",
        path.display()
    )]
    /// A threshold no run matches.
    Unmatched {
        /// The file concerned.
        path: PathBuf,
        /// The line number.
        line: u64,
        /// The task's name.
        env: String,
        /// The algorithm's name.
        algo: String,
        /// The config label.
        config: String,
    },
}

/// The header a thresholds file must start with.
pub(crate) const THRESHOLD_COLUMNS: [&str; 4] = ["env", "algo", "config", "min_mean_best_return"];

/// One row of a thresholds file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Threshold {
    pub(crate) line: u64,
    pub(crate) env: String,
    pub(crate) algo: String,
    /// A config label, or `*` for every config of `env` and `algo`.
    pub(crate) config: String,
    pub(crate) min: f64,
}

/// Reads and validates a thresholds file.
pub(crate) fn read_thresholds(path: &Path) -> Result<Vec<Threshold>, CheckError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CheckError::Io { path: path.to_path_buf(), reason: e.to_string() })?;
    parse_thresholds(path, &text)
}

fn fields(line: &str) -> Vec<&str> {
    line.split(',').map(str::trim).collect()
}

/// Line-oriented on purpose (labels never hold a comma or quote, docs/design.md §3), so every
/// error names the file's own line number, blank and comment lines included.
fn parse_thresholds(path: &Path, text: &str) -> Result<Vec<Threshold>, CheckError> {
    let bad = |line: u64, message: String| CheckError::Malformed {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i as u64 + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(bad(
            1,
            format!("empty: expected the header `{}`", THRESHOLD_COLUMNS.join(",")),
        ));
    };
    if fields(header) != THRESHOLD_COLUMNS {
        return Err(bad(
            header_line,
            format!("header `{header}`: expected `{}`", THRESHOLD_COLUMNS.join(",")),
        ));
    }
    let mut rows = Vec::new();
    for (line, text) in lines {
        let f = fields(text);
        if f.len() != THRESHOLD_COLUMNS.len() {
            return Err(bad(line, format!("{} fields in `{text}`: expected 4", f.len())));
        }
        for (value, name) in f.iter().zip(THRESHOLD_COLUMNS).take(3) {
            if value.is_empty() {
                return Err(bad(line, format!("empty {name}")));
            }
        }
        let min: f64 = f[3].parse().map_err(|_| {
            bad(line, format!("min_mean_best_return `{}`: expected a number", f[3]))
        })?;
        if !min.is_finite() {
            return Err(bad(line, format!("min_mean_best_return {min}: expected a finite number")));
        }
        // A repeated (env, algo, config) would check one config twice, perhaps against
        // two different minimums.
        if let Some(first) = rows.iter().find(|r: &&Threshold| {
            (r.env.as_str(), r.algo.as_str(), r.config.as_str()) == (f[0], f[1], f[2])
        }) {
            return Err(bad(
                line,
                format!("{},{},{} repeats the row of line {}", f[0], f[1], f[2], first.line),
            ));
        }
        rows.push(Threshold {
            line,
            env: f[0].to_string(),
            algo: f[1].to_string(),
            config: f[2].to_string(),
            min,
        });
    }
    if rows.is_empty() {
        return Err(bad(header_line, "no threshold rows after the header".into()));
    }
    Ok(rows)
}

/// One (env, algo, config) compared with one threshold row.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Comparison {
    pub(crate) env: String,
    pub(crate) algo: String,
    pub(crate) config: String,
    /// Complete trials averaged.
    pub(crate) n: usize,
    pub(crate) mean: f64,
    pub(crate) min: f64,
    /// The thresholds file line it came from.
    pub(crate) line: u64,
}

impl Comparison {
    pub(crate) fn passed(&self) -> bool {
        self.mean >= self.min
    }
}

/// The thresholds checked and how each cell compared.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckReport {
    pub(crate) thresholds: usize,
    pub(crate) comparisons: Vec<Comparison>,
    /// Runs of a checked env and algo that are not complete (not averaged).
    pub incomplete: Vec<String>,
}

impl CheckReport {
    /// Whether every cell met its threshold.
    pub fn passed(&self) -> bool {
        self.comparisons.iter().all(Comparison::passed)
    }

    /// The shortfalls (one line each) and a closing line, or one OK line.
    pub fn render(&self) -> String {
        // A config a specific row and a `*` row both check is one config.
        let distinct = |cs: &mut dyn Iterator<Item = &Comparison>| {
            let mut keys: Vec<(&str, &str, &str)> =
                cs.map(|c| (c.env.as_str(), c.algo.as_str(), c.config.as_str())).collect();
            keys.sort_unstable();
            keys.dedup();
            keys.len()
        };
        let total = distinct(&mut self.comparisons.iter());
        let failed: Vec<&Comparison> = self.comparisons.iter().filter(|c| !c.passed()).collect();
        let failed_configs = distinct(&mut failed.iter().copied());
        let mut s = String::new();
        for c in &failed {
            let _ = writeln!(
                s,
                "FAIL env={} algo={} config={}: mean best return {} over {} trial{} is below {} (thresholds line {})",
                c.env,
                c.algo,
                c.config,
                c.mean,
                c.n,
                if c.n == 1 { "" } else { "s" },
                c.min,
                c.line
            );
        }
        if failed.is_empty() {
            let _ = writeln!(
                s,
                "OK: {total} configs met the minimums of {} threshold rows",
                self.thresholds
            );
        } else {
            let _ = writeln!(
                s,
                "check failed: {failed_configs} of {total} configs below their minimum"
            );
        }
        s
    }
}

/// Compares the records with the thresholds file at `path`.
pub fn check(records: &[ScannedRun], path: &Path) -> Result<CheckReport, CheckError> {
    let thresholds = read_thresholds(path)?;
    compare(records, path, &thresholds)
}

fn compare(
    records: &[ScannedRun],
    path: &Path,
    thresholds: &[Threshold],
) -> Result<CheckReport, CheckError> {
    let summary = Summary::new(records);
    let mut comparisons = Vec::new();
    let mut incomplete = Vec::new();
    for t in thresholds {
        let mut matched = 0;
        for g in summary.groups.iter().filter(|g| {
            g.env == t.env && g.algo == t.algo && (t.config == "*" || g.config == t.config)
        }) {
            for r in &g.incomplete {
                let name = r.name();
                if !incomplete.contains(&name) {
                    incomplete.push(name);
                }
            }
            let Some(mean) = g.mean() else { continue };
            matched += 1;
            comparisons.push(Comparison {
                env: g.env.to_string(),
                algo: g.algo.to_string(),
                config: g.config.to_string(),
                n: g.complete.len(),
                mean,
                min: t.min,
                line: t.line,
            });
        }
        if matched == 0 {
            return Err(CheckError::Unmatched {
                path: path.to_path_buf(),
                line: t.line,
                env: t.env.clone(),
                algo: t.algo.clone(),
                config: t.config.clone(),
            });
        }
    }
    Ok(CheckReport { thresholds: thresholds.len(), comparisons, incomplete })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Threshold>, CheckError> {
        parse_thresholds(Path::new("t.csv"), text)
    }

    #[test]
    fn comments_blank_lines_and_spaces_are_accepted() {
        let t = parse(
            "# CI minimums\nenv,algo,config,min_mean_best_return\n\n acrobot , mctspo , * , 0.25\nant,trpo,kl0.1,-20\n",
        )
        .unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!((t[0].env.as_str(), t[0].config.as_str(), t[0].min), ("acrobot", "*", 0.25));
        assert_eq!((t[0].line, t[1].line), (4, 5));
        assert_eq!(t[1].min, -20.0);
    }

    #[test]
    fn malformed_files_name_the_line() {
        let line_of = |text: &str| match parse(text) {
            Err(CheckError::Malformed { line, .. }) => line,
            other => panic!("expected Malformed, got {other:?}"),
        };
        assert_eq!(line_of("env,algo,config,min\nacrobot,mctspo,*,1\n"), 1);
        assert_eq!(
            line_of(
                "env,algo,config,min_mean_best_return\nacrobot,mctspo,*,1\nacrobot,mctspo,*,2\n"
            ),
            3
        );
        assert_eq!(line_of("env,algo,config,min_mean_best_return\nacrobot,mctspo,*,high\n"), 2);
        assert_eq!(line_of("env,algo,config,min_mean_best_return\nacrobot,mctspo,*\n"), 2);
        assert_eq!(line_of("env,algo,config,min_mean_best_return\nacrobot,,*,1\n"), 2);
        assert_eq!(line_of("env,algo,config,min_mean_best_return\nacrobot,mctspo,*,NaN\n"), 2);
        assert_eq!(line_of("env,algo,config,min_mean_best_return\n"), 1);
    }
}
