//! `mctspo check`: final mean best returns against a thresholds file; exit 1 on a
//! shortfall.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub struct CheckArgs {
    dir: PathBuf,
    #[arg(long)]
    thresholds: PathBuf,
}

pub fn check(a: &CheckArgs) -> Result<ExitCode> {
    let records = mctspo::report::records::scan(&a.dir)?;
    mctspo::report::records::check_curves(&records)?;
    let report = mctspo::report::check::check(&records, &a.thresholds)?;
    for name in &report.incomplete {
        note!("note: incomplete run, not averaged: {name}");
    }
    crate::emit_text(&report.render());
    Ok(if report.passed() { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
