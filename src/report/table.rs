//! Table 1: rows algorithm x config, columns the envs, each cell the mean over complete
//! trials of the final best return; the best config of each algorithm in each env in bold
//! (Markdown); optional +- standard error. A pure function of the records: no path, time
//! or wall-clock figure appears in it. Runs still running are named in notes, never
//! averaged.

use std::fmt::Write as _;

use thiserror::Error;

use super::records::ScannedRun;
use super::stats::format_sig;
use super::summary::Summary;

#[derive(Debug, Error)]
pub enum TableError {
    #[error("unknown table format `{0}`: expected md or csv")]
    Format(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Markdown,
    Csv,
}

impl Format {
    pub fn parse(s: &str) -> Result<Self, TableError> {
        match s {
            "md" => Ok(Format::Markdown),
            "csv" => Ok(Format::Csv),
            other => Err(TableError::Format(other.to_string())),
        }
    }
}

/// Significant digits of the Markdown cells (Table 1 prints three: 0.684, -14.3, 741).
pub const MD_DIGITS: usize = 3;

/// One cell's statistics over the complete trials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    pub n: usize,
    pub mean: f64,
    /// Sample std / sqrt(n); `None` for a single trial.
    pub std_error: Option<f64>,
    /// The best config of its algorithm in this env (ties all count as best).
    pub best: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub algo: String,
    pub config: String,
    /// One per env column; `None` where the row has no complete trial in that env.
    pub cells: Vec<Option<Cell>>,
}

/// Table 1 built from run records.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub envs: Vec<String>,
    pub rows: Vec<Row>,
    /// One line per run that is not complete, in report order.
    pub incomplete: Vec<String>,
}

impl Table {
    pub fn from_records(records: &[ScannedRun]) -> Table {
        let summary = Summary::new(records);
        let envs = summary.envs();
        let rows = summary
            .rows()
            .into_iter()
            .map(|(algo, config)| Row {
                algo: algo.to_string(),
                config: config.to_string(),
                cells: envs
                    .iter()
                    .map(|env| {
                        let g = summary.get(env, algo, config)?;
                        let mean = g.mean()?;
                        Some(Cell {
                            n: g.complete.len(),
                            mean,
                            std_error: g.std_error(),
                            best: summary.best_mean(env, algo) == Some(mean),
                        })
                    })
                    .collect(),
            })
            .collect();
        let incomplete = summary
            .incomplete()
            .map(|r| format!("{}: running, {} of {} env steps", r.name(), r.env_steps, r.budget))
            .collect();
        Table { envs: envs.into_iter().map(String::from).collect(), rows, incomplete }
    }

    pub fn render(&self, format: Format, with_stderr: bool) -> String {
        match format {
            Format::Markdown => self.to_markdown(with_stderr),
            Format::Csv => self.to_csv(with_stderr),
        }
    }

    /// The trial count shared by every non-empty cell, if they all share one.
    fn common_n(&self) -> Option<usize> {
        let mut ns = self.rows.iter().flat_map(|r| r.cells.iter().flatten().map(|c| c.n));
        let first = ns.next()?;
        ns.all(|n| n == first).then_some(first)
    }

    /// Markdown: the table, a legend line, then the incomplete runs if any.
    pub fn to_markdown(&self, with_stderr: bool) -> String {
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
                    Some(c) => {
                        let mut t = format_sig(c.mean, MD_DIGITS);
                        if with_stderr {
                            if let Some(se) = c.std_error {
                                let _ = write!(t, " ± {}", format_sig(se, MD_DIGITS));
                            }
                        }
                        if c.best {
                            t = format!("**{t}**");
                        }
                        if common_n.is_none() {
                            let _ = write!(t, " (n={})", c.n);
                        }
                        t
                    }
                };
                let _ = write!(s, " {text} |");
            }
            s.push('\n');
        }
        s.push_str("\nMean over complete trials of the final best return");
        if with_stderr {
            s.push_str(" ± standard error (sample std / sqrt(n))");
        }
        s.push_str("; bold: the best config of each algorithm in that env");
        match common_n {
            Some(n) => {
                let _ = write!(s, "; n = {n} trial{} per cell.", if n == 1 { "" } else { "s" });
            }
            None => s.push_str("; n = the cell's complete trials."),
        }
        s.push('\n');
        if !self.incomplete.is_empty() {
            s.push_str("\nIncomplete runs (not averaged):\n");
            for line in &self.incomplete {
                let _ = writeln!(s, "- {line}");
            }
        }
        s
    }

    /// CSV: `algo,config,<env>...` (with `--stderr`, `<env>_stderr` after each env),
    /// full-precision numbers, empty cells where a row has no complete trial. Notes about
    /// incomplete runs are not part of it (see [`Table::incomplete`]).
    pub fn to_csv(&self, with_stderr: bool) -> String {
        let mut s = String::from("algo,config");
        for env in &self.envs {
            let _ = write!(s, ",{env}");
            if with_stderr {
                let _ = write!(s, ",{env}_stderr");
            }
        }
        s.push('\n');
        for row in &self.rows {
            let _ = write!(s, "{},{}", row.algo, row.config);
            for cell in &row.cells {
                let mean = cell.map(|c| c.mean.to_string()).unwrap_or_default();
                let _ = write!(s, ",{mean}");
                if with_stderr {
                    let se = cell.and_then(|c| c.std_error).map(|v| v.to_string());
                    let _ = write!(s, ",{}", se.unwrap_or_default());
                }
            }
            s.push('\n');
        }
        s
    }
}
