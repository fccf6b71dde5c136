//! `mctspo export`: the tidy CSV files of a sweep directory (docs/outputs.md).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub struct ExportArgs {
    dir: PathBuf,
    /// Path prefix of the two files (`out/quick` writes out/quick-runs.csv and
    /// out/quick-curves.csv).
    #[arg(long, value_name = "PREFIX")]
    out: PathBuf,
}

pub fn export(a: &ExportArgs) -> Result<ExitCode> {
    let export = mctspo::report::export::export(&a.dir)?;
    for path in mctspo::report::export::write(&export, &a.out)? {
        crate::emit(&format!("wrote {}", path.display()));
    }
    Ok(ExitCode::SUCCESS)
}
