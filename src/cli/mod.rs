//! The command line's arguments: one file per command (its clap struct and the calls it
//! makes), the arguments several commands share here. Every decision is the library's;
//! these files parse, call and hand lines to [`crate::emit`].

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};

use mctspo::algos::RawSettings;
use mctspo::algos::registry::all_flags;

mod bench;
mod check;
mod compare;
mod export;
mod plot;
mod replay;
mod rollout;
mod run;
mod sweep;
mod table;
mod video;

#[derive(Parser)]
#[command(
    name = "mctspo",
    version,
    about = "MCTSPO and other policy search algorithms (`mctspo run --help` lists them) on sparse-reward control tasks"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// List the tasks: name, obs dim, act dim, horizon, params.
    Envs,
    /// Run a file of actions through a task and print every step.
    Rollout(rollout::RolloutArgs),
    /// One run of one algorithm on one task.
    Run(Box<run::RunArgs>),
    /// A grid of runs (`--preset`: table1, table1-best, baselines, quick, difficulty).
    Sweep(Box<sweep::SweepArgs>),
    /// Table 1 from a sweep directory.
    Table(table::TableArgs),
    /// Figure 2 (SVG) from a sweep directory.
    Plot(plot::PlotArgs),
    /// Tidy CSV files of a sweep directory: PREFIX-runs.csv (a row per run) and
    /// PREFIX-curves.csv (long format, every 1% of each run's budget).
    Export(export::ExportArgs),
    /// Compare final mean best returns with a thresholds file.
    Check(check::CheckArgs),
    /// Judge the cells of a sweep directory NEW against those of BASE.
    Compare(compare::CompareArgs),
    /// Rebuild a run's best policy and rerun it.
    Replay(replay::ReplayArgs),
    /// Throughput measurements as key=value lines.
    Bench(bench::BenchArgs),
    /// Draw a record's best episode (or a file of actions) into an MP4 or GIF.
    Video(video::VideoArgs),
}

/// Runs one command; its exit status, or the error `main` reports with exit 2.
pub fn dispatch(command: Command) -> Result<ExitCode> {
    match command {
        Command::Envs => {
            crate::emit_text(&mctspo::envs::registry::describe_all());
            Ok(ExitCode::SUCCESS)
        }
        Command::Rollout(a) => rollout::rollout(&a),
        Command::Run(a) => run::run(&a),
        Command::Sweep(a) => sweep::sweep(&a),
        Command::Table(a) => table::table(&a),
        Command::Plot(a) => plot::plot(&a),
        Command::Export(a) => export::export(&a),
        Command::Check(a) => check::check(&a),
        Command::Compare(a) => compare::compare(&a),
        Command::Replay(a) => replay::replay(&a),
        Command::Bench(a) => bench::bench(&a),
        Command::Video(a) => video::video(&a),
    }
}

/// A task as `--env`, `--param` and `--model` name it (`rollout`, `run`).
#[derive(Args)]
pub struct EnvArgs {
    /// Task name (see `mctspo envs`).
    #[arg(long)]
    env: String,
    /// Task parameter KEY=VALUE (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Another MJCF model for a MuJoCo task (resolved against the working directory).
    #[arg(long)]
    model: Option<PathBuf>,
}

impl EnvArgs {
    pub fn config(&self) -> Result<mctspo::envs::EnvConfig> {
        Ok(mctspo::envs::EnvConfig::from_strings(&self.env, &self.params, self.model.clone())?)
    }
}

/// Algorithm flags; which apply depends on --algo. Each flag, its help line and its
/// default come from the algorithm's settings declaration (its `algo_settings!` block, listed
/// by `algos::registry::all_flags`), so this list never goes out of step with the
/// library.
#[derive(Clone, Default)]
pub struct AlgoFlags {
    pub settings: RawSettings,
}

impl clap::FromArgMatches for AlgoFlags {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let mut s = Self::default();
        s.update_from_arg_matches(m)?;
        Ok(s)
    }
    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        for (def, _) in all_flags() {
            if let Some(values) = m.get_many::<String>(def.flag) {
                for v in values {
                    self.settings.insert_once(def.flag, v).map_err(|e| {
                        clap::Error::raw(clap::error::ErrorKind::ArgumentConflict, format!("{e}\n"))
                    })?;
                }
            }
        }
        Ok(())
    }
}

impl Args for AlgoFlags {
    fn augment_args(mut cmd: clap::Command) -> clap::Command {
        for (def, algos) in all_flags() {
            let mut help = format!("[{}] {} (default {})", algos.join(", "), def.help, def.default);
            if let Some(choices) = def.choices {
                help.push_str(&format!(" [values: {}]", choices.join(", ")));
            }
            cmd = cmd.arg(
                clap::Arg::new(def.flag)
                    .long(def.flag)
                    .value_name("VALUE")
                    .help(help)
                    .action(clap::ArgAction::Append)
                    .allow_negative_numbers(true),
            );
        }
        cmd
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}
