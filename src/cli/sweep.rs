//! `mctspo sweep`: a grid of runs ([`mctspo::sweep`]).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;

use mctspo::algos::Algo;
use mctspo::run::recorder::Count;
use mctspo::sweep::{self, PresetName, parse_workers};

#[derive(Args)]
pub struct SweepArgs {
    /// table1 (the paper's grid: MCTSPO, Deep GA, TRPO), table1-best (its bold cells),
    /// baselines (OpenAI-ES and novelty search on the paper's tasks, budgets and trials),
    /// quick (every family on every task, a few minutes) or difficulty (the paper's
    /// difficulty remark).
    #[arg(long, value_enum)]
    preset: PresetName,
    #[arg(long, value_delimiter = ',')]
    envs: Option<Vec<String>>,
    #[arg(long, value_delimiter = ',', value_enum)]
    algos: Option<Vec<Algo>>,
    /// Keep only these configs: labels as in the records (`p500`, `k0.3_a0.3_c1.414`) or
    /// with the algorithm in front as in a run's directory (`deep-ga-p500`); each must be
    /// a config of the preset on the selected envs.
    #[arg(long, value_delimiter = ',', value_name = "LABEL[,LABEL]")]
    configs: Option<Vec<String>>,
    /// A grid over an algorithm flag, ALGO.KEY=V1,V2 (`mctspo.k=0.2,0.4`; each value is
    /// checked by the flag's own range), or one task's budget, ENV.steps=N
    /// (`hopper.steps=2e6`). Repeatable; several grids of one algorithm multiply; values
    /// must be distinct, and a sweep plans at most 1000000 runs.
    #[arg(long = "set", value_name = "ALGO.KEY=V1,V2|ENV.steps=N")]
    sets: Vec<String>,
    /// How episodes are charged against the budget (see `run --help`).
    #[arg(long, value_enum, default_value_t = Count::Nominal)]
    count: Count,
    /// Trials per setting, 1 to 10000 (default: the preset's).
    #[arg(long)]
    trials: Option<u32>,
    /// Multiply every budget by F (rounded up to at least one horizon).
    #[arg(long)]
    scale: Option<f64>,
    /// Runs side by side, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = parse_workers)]
    jobs: Option<usize>,
    /// Threads per run, 1 to 1024 (default 1).
    #[arg(long, value_parser = parse_workers)]
    threads: Option<usize>,
    /// MCTSPO leaves evaluated per round in every mctspo run (default 1, the paper's search).
    #[arg(long = "parallel-leaves")]
    parallel_leaves: Option<usize>,
    /// A grid over an env parameter: KEY=V1,V2 with distinct values (repeatable; a sweep
    /// plans at most 1000000 runs).
    #[arg(long = "param", value_name = "KEY=V1,V2")]
    params: Vec<String>,
    /// Another MJCF body for every selected MuJoCo task (as `run --model`); its runs carry
    /// `@model=<first 8 hex of the file's SHA-256>` in their env label.
    #[arg(long, value_name = "PATH")]
    model: Option<PathBuf>,
    /// Print the runs and the total, run nothing.
    #[arg(long = "dry-run")]
    dry_run: bool,
    /// Same as --dry-run (one line per run with a stable index).
    #[arg(long)]
    list: bool,
    /// Run again the runs a previous sweep recorded as failed.
    #[arg(long = "retry-failed")]
    retry_failed: bool,
    /// Replace complete records made under another plan (budget, count, seed, settings,
    /// body); without it they are kept, listed, and the sweep exits 2.
    #[arg(long = "rerun-mismatched")]
    rerun_mismatched: bool,
    /// Time about 1% of every distinct (env, algo, config) cell of the grid (at least one
    /// episode, in a temporary directory: nothing is written under --out) and print each
    /// cell's extrapolated core seconds and the grid's core hours and wall hours on --jobs.
    #[arg(long)]
    estimate: bool,
    /// Run exactly the run with this index.
    #[arg(long)]
    only: Option<usize>,
    /// Run shard I of N (I in 0..N).
    #[arg(long)]
    shard: Option<String>,
    /// Seconds of search between checkpoints (trial-<k>.ckpt; fractions allowed; 0 turns
    /// them off). A run also checkpoints on SIGTERM/SIGINT, and resumes from a valid
    /// checkpoint.
    #[arg(long = "checkpoint-every", value_name = "S", default_value = "60", value_parser = mctspo::run::checkpoint_file::parse_every)]
    checkpoint_every: f64,
    #[arg(long)]
    out: PathBuf,
}

pub fn sweep(a: &SweepArgs) -> Result<ExitCode> {
    let opts = sweep::SweepOptions {
        envs: a.envs.clone(),
        algos: a.algos.clone(),
        trials: a.trials,
        scale: a.scale,
        params: a.params.clone(),
        threads: a.threads.unwrap_or(1),
        parallel_leaves: a.parallel_leaves,
        count: a.count,
        retry_failed: a.retry_failed,
        rerun_mismatched: a.rerun_mismatched,
        checkpoint_every: mctspo::run::checkpoint_file::period(a.checkpoint_every),
        configs: a.configs.clone(),
        sets: a.sets.clone(),
        model: a.model.clone(),
    };
    let runs = sweep::plan(&a.preset.preset(), &opts, &a.out)?;
    let subset = sweep::outcome::Subset::new(a.only, a.shard.as_deref(), runs.len())?;
    let jobs = a.jobs.unwrap_or_else(sweep::default_threads);
    if a.dry_run || a.list {
        for r in &runs {
            crate::emit(&r.list_line());
        }
        crate::emit(&sweep::total_line(&runs));
        return Ok(ExitCode::SUCCESS);
    }
    if a.estimate {
        let e = sweep::estimate::estimate(&runs, jobs)?;
        for c in &e.cells {
            crate::emit(&c.line());
        }
        crate::emit(&e.total_line());
        return Ok(ExitCode::SUCCESS);
    }
    sweep::single::prepare_out_dir(&a.out)?;
    // The whole plan, before selecting, so every task of a sharded sweep writes the same.
    sweep::write_plan(&runs, &a.out)?;
    let runs = subset.select(runs);
    let state = std::sync::Arc::new(sweep::SweepState::default());
    sweep::signals::stop_on_signals(Some(state.clone()))
        .context("cannot install the signal handlers")?;
    let bar =
        mctspo::progress::SweepBar::new(!std::io::IsTerminal::is_terminal(&std::io::stderr()));
    let summary = sweep::execute(&runs, jobs, subset.held_runs(), &state, &bar)?;
    bar.finish();
    let end = sweep::outcome::conclude(
        &summary,
        mctspo::run::stop::stop_signal(),
        a.checkpoint_every > 0.0,
    );
    if let Some(line) = &end.line {
        crate::emit(line);
    }
    for line in &end.notes {
        note!("{line}");
    }
    Ok(ExitCode::from(end.code))
}
