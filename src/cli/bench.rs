//! `mctspo bench`: throughput measurements as `key=value` lines.

use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub struct BenchArgs {
    #[arg(long)]
    env: Option<String>,
    /// What to measure (default: all).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(mctspo::bench::whats()))]
    what: Option<String>,
    /// Bound on each measurement, in seconds (at most 3600).
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
}

pub fn bench(a: &BenchArgs) -> Result<ExitCode> {
    mctspo::bench::run(a.what.as_deref(), a.env.as_deref(), a.seconds, &mut |line| {
        crate::emit(line)
    })?;
    Ok(ExitCode::SUCCESS)
}
