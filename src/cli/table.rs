//! `mctspo table`: Table 1, or the difficulty study's tables, from a sweep directory.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use mctspo::report::by_param::ParamStudy;
use mctspo::report::records;
use mctspo::report::statistic::Statistic;
use mctspo::report::table::{Format, Table, TableOptions};

#[derive(Args)]
pub struct TableArgs {
    dir: PathBuf,
    /// Markdown or CSV.
    #[arg(long, value_enum, default_value = "md")]
    format: Format,
    /// Add +- standard error.
    #[arg(long)]
    stderr: bool,
    /// The statistic of each cell over its complete trials' final best returns.
    #[arg(long, value_enum, default_value = "mean")]
    stat: Statistic,
    /// Add a 95% percentile-bootstrap interval per cell.
    #[arg(long)]
    ci: bool,
    /// The difficulty study: one table per task with a column per value of this task
    /// parameter (`power`, `target_x`), read from the env labels (the task's default
    /// where a label does not name it).
    #[arg(long = "by-param", value_name = "KEY")]
    by_param: Option<String>,
    /// Bold only among cells of at least N complete trials (default: every cell competes,
    /// and a bold cell with fewer trials than its algorithm's largest cell is marked †).
    #[arg(long = "min-trials", value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    min_trials: Option<u32>,
}

pub fn table(a: &TableArgs) -> Result<ExitCode> {
    let min_trials = a.min_trials.unwrap_or(0) as usize;
    let options = TableOptions { stat: a.stat, stderr: a.stderr, ci: a.ci, min_trials };
    let mut records = records::scan(&a.dir)?;
    records::check_curves(&records)?;
    records::infer_legacy_goals(&mut records)?;
    if let Some(key) = &a.by_param {
        if a.min_trials.is_some() {
            anyhow::bail!("--min-trials chooses Table 1's bold cells: not with --by-param");
        }
        let study = ParamStudy::build(&records, key, options)?;
        crate::emit_text(&match a.format {
            Format::Markdown => study.to_markdown(),
            Format::Csv => study.to_csv(),
        });
        if a.format == Format::Csv {
            for line in &study.incomplete {
                note!("note: run not counted: {line}");
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let table = Table::build(&records, options)?;
    crate::emit_text(&table.render(a.format));
    if a.format == Format::Csv {
        for line in &table.incomplete {
            note!("note: incomplete run, not averaged: {line}");
        }
        for line in &table.failed {
            note!("note: failed run, not averaged: {line}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
