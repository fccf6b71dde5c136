//! `mctspo compare`: the cells of NEW judged against BASE; exit 1 when one is worse.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};

use mctspo::report::compare::COMPARED;
use mctspo::report::statistic::Statistic;

#[derive(Args)]
pub struct CompareArgs {
    /// The reference sweep directory (say, the last release's records).
    base: PathBuf,
    /// The sweep directory to judge.
    new: PathBuf,
    /// The statistic compared.
    #[arg(long, default_value = "mean", value_parser = compared_statistic())]
    stat: Statistic,
    /// The interval is two-sided at level 1 - alpha.
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    alpha: f64,
    /// Judge every NEW cell against BASE's one cell of the same task (another method
    /// against a published cell); the line adds base_cell=ALGO-CONFIG.
    #[arg(long)]
    by_env: bool,
}

/// The statistics of [`COMPARED`], by their names.
fn compared_statistic() -> impl TypedValueParser<Value = Statistic> {
    PossibleValuesParser::new(COMPARED.iter().filter_map(|s| s.to_possible_value())).map(|name| {
        COMPARED.into_iter().find(|s| s.name() == name).expect("a value the parser offered")
    })
}

pub fn compare(a: &CompareArgs) -> Result<ExitCode> {
    mctspo::report::compare::check_alpha(a.alpha)?;
    let base = mctspo::report::records::scan(&a.base)?;
    let new = mctspo::report::records::scan(&a.new)?;
    let comparison = if a.by_env {
        mctspo::report::compare::compare_by_env(&base, &new, a.stat, a.alpha)?
    } else {
        mctspo::report::compare::compare(&base, &new, a.stat, a.alpha)?
    };
    for note in &comparison.notes {
        note!("note: {note}");
    }
    crate::emit_text(&comparison.render());
    Ok(if comparison.any_worse() { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
