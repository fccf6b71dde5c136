//! `mctspo rollout`: a file of actions through a task, every step printed.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;

use mctspo::rollout_csv::{RolloutError, read_actions, run_rollout};

use super::EnvArgs;

#[derive(Args)]
pub struct RolloutArgs {
    #[command(flatten)]
    env: EnvArgs,
    /// CSV of actions with header a0,...,a{n-1}, one row per step.
    #[arg(long)]
    actions: PathBuf,
    /// Write the rollout here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn rollout(a: &RolloutArgs) -> Result<ExitCode> {
    let config = a.env.config()?;
    let actions = read_actions(&a.actions, &config)?;
    match &a.out {
        Some(path) => {
            mctspo::atomic_write::write_atomically(path, |w| run_rollout(&config, &actions, w))
                .with_context(|| format!("rollout to {}", path.display()))?;
        }
        None => {
            let mut w = std::io::BufWriter::new(std::io::stdout().lock());
            match run_rollout(&config, &actions, &mut w) {
                // The reader left (`| head`): quietly, as every command ends on a closed pipe.
                Err(RolloutError::Write(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                    std::process::exit(141)
                }
                other => {
                    other?;
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
