//! `mctspo run`: one run of one algorithm on one task ([`mctspo::sweep::single`]).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::Args;

use mctspo::algos::Algo;
use mctspo::run::recorder::Count;
use mctspo::sweep::parse_workers;
use mctspo::sweep::single::{SingleRunArgs, SingleRunArgsError, SingleRunError};

use super::{AlgoFlags, EnvArgs};

#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    env: EnvArgs,
    /// The algorithm.
    #[arg(long, value_enum)]
    algo: Algo,
    #[command(flatten)]
    algo_flags: AlgoFlags,
    /// Env-step budget in charged steps, 1 to 1e15 (accepts 5e6; default 5e6 classic, 2e7
    /// MuJoCo).
    #[arg(long)]
    steps: Option<String>,
    /// How episodes are charged against the budget: nominal (the authors' accounting:
    /// one horizon per MCTSPO or Deep GA episode, TRPO's real steps) or real (the env
    /// steps that ran).
    #[arg(long, value_enum, default_value_t = Count::Nominal)]
    count: Count,
    /// Run seed (default 0).
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Trial index for the file names (default: the seed).
    #[arg(long)]
    trial: Option<u32>,
    /// Worker threads, 1 to 1024 (default: RAYON_NUM_THREADS if set, else all cores).
    #[arg(long, value_parser = parse_workers)]
    threads: Option<usize>,
    /// Seconds of search between checkpoints (trial-<k>.ckpt; fractions allowed; 0 turns
    /// them off). A run also checkpoints on SIGTERM/SIGINT, and resumes from a valid
    /// checkpoint.
    #[arg(long = "checkpoint-every", value_name = "S", default_value = "60", value_parser = mctspo::run::checkpoint_file::parse_every)]
    checkpoint_every: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Replace a complete record of this run made under another plan (budget, count,
    /// seed, settings, body); without it such a record is never overwritten.
    #[arg(long = "rerun-mismatched")]
    rerun_mismatched: bool,
}

pub fn run(a: &RunArgs) -> Result<ExitCode> {
    let args = SingleRunArgs {
        env: a.env.config()?,
        algo: a.algo,
        settings: &a.algo_flags.settings,
        steps: a.steps.as_deref(),
        count: a.count,
        seed: a.seed,
        trial: a.trial,
        threads: a.threads.unwrap_or_else(mctspo::sweep::default_threads),
        out: a.out.clone(),
        checkpoint_every_s: a.checkpoint_every,
    };
    let (spec, algo) = args.plan().map_err(|e| match e {
        SingleRunArgsError::Steps { ref given, .. } => anyhow!("--steps {given}: {e}"),
        e => e.into(),
    })?;
    let bar = mctspo::progress::RunBar::new(spec.steps, a.quiet);
    mctspo::sweep::signals::stop_on_signals(None).context("cannot install the signal handlers")?;
    let summary = match mctspo::sweep::single::run_single(&spec, &algo, &bar, a.rerun_mismatched) {
        Ok(summary) => summary,
        Err(SingleRunError::Run(e @ mctspo::algos::RunError::Stopped { signal, .. })) => {
            bar.finish();
            note!("run: {e}");
            return Ok(ExitCode::from(mctspo::sweep::signals::signal_exit_code(signal)));
        }
        Err(e) => return Err(e.into()),
    };
    bar.finish();
    crate::emit(&format!(
        "env_steps={} real_env_steps={} episodes={} best_return={} wall_s={:.3} record={}",
        summary.env_steps,
        summary.real_env_steps,
        summary.episodes,
        summary.best_return,
        summary.wall_s,
        summary.json_path.display()
    ));
    Ok(ExitCode::SUCCESS)
}
