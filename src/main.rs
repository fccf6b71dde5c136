//! The `mctspo` command line: parse, call the library, print. No logic of its own.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};

use mctspo::algos::settings::all_flags;
use mctspo::algos::{Algo, RawSettings};
use mctspo::run::recorder::Count;
use mctspo::sweep::PresetName;

/// A line on stderr that never panics (a closed stderr stops the process as SIGPIPE
/// would; see `mctspo::stderr`).
macro_rules! note {
    ($($arg:tt)*) => {
        mctspo::stderr::line(&format!($($arg)*))
    };
}

#[derive(Parser)]
#[command(
    name = "mctspo",
    version,
    about = "MCTSPO and other policy search algorithms (`mctspo run --help` lists them) on sparse-reward control tasks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the tasks: name, obs dim, act dim, horizon, params.
    Envs,
    /// Run a file of actions through a task and print every step.
    Rollout(RolloutArgs),
    /// One run of one algorithm on one task.
    Run(Box<RunArgs>),
    /// A grid of runs (presets table1 and quick).
    Sweep(SweepArgs),
    /// Table 1 from a sweep directory.
    Table(TableArgs),
    /// Figure 2 (SVG) from a sweep directory.
    Plot(PlotArgs),
    /// Tidy CSV files of a sweep directory: PREFIX-runs.csv (a row per run) and
    /// PREFIX-curves.csv (long format, every 1% of each run's budget).
    Export(ExportArgs),
    /// Compare final mean best returns with a thresholds file.
    Check(CheckArgs),
    /// Judge the cells of a sweep directory NEW against those of BASE.
    Compare(CompareArgs),
    /// Rebuild a run's best policy and rerun it.
    Replay(ReplayArgs),
    /// Throughput measurements as key=value lines.
    Bench(BenchArgs),
}

#[derive(Args)]
struct EnvArgs {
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

#[derive(Args)]
struct RolloutArgs {
    #[command(flatten)]
    env: EnvArgs,
    /// CSV of actions with header a0,...,a{n-1}, one row per step.
    #[arg(long)]
    actions: PathBuf,
    /// Write the rollout here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Algorithm flags; which apply depends on --algo. Each flag, its help line and its
/// default come from the algorithm's settings declaration (`algos::config`), so this
/// list never goes out of step with the library.
#[derive(Clone, Default)]
struct AlgoFlags {
    settings: RawSettings,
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

/// `--format` of `table`.
#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Md,
    Csv,
}

impl FormatArg {
    fn format(self) -> mctspo::report::table::Format {
        match self {
            FormatArg::Md => mctspo::report::table::Format::Markdown,
            FormatArg::Csv => mctspo::report::table::Format::Csv,
        }
    }
}

#[derive(Args)]
struct RunArgs {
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

#[derive(Args)]
struct SweepArgs {
    /// table1 (the paper's grid), table1-best (its bold cells) or quick (every family on
    /// every task, a few minutes).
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

#[derive(Args)]
struct TableArgs {
    dir: PathBuf,
    /// Markdown or CSV.
    #[arg(long, value_enum, default_value = "md")]
    format: FormatArg,
    /// Add +- standard error.
    #[arg(long)]
    stderr: bool,
    /// The statistic of each cell over its complete trials' final best returns.
    #[arg(long, value_enum, default_value_t = TableStat::Mean)]
    stat: TableStat,
    /// Add a 95% percentile-bootstrap interval per cell.
    #[arg(long)]
    ci: bool,
    /// The difficulty study: one table per task with a column per value of this task
    /// parameter (`power`, `target_x`), read from the env labels (the task's default
    /// where a label does not name it).
    #[arg(long = "by-param", value_name = "KEY")]
    by_param: Option<String>,
}

#[derive(Clone, Copy, ValueEnum)]
enum TableStat {
    /// Mean final best return.
    Mean,
    /// Median final best return.
    Median,
    /// Interquartile mean: floor(n/4) trials dropped from each end.
    Iqm,
    /// Fraction of trials that reached the goal.
    Success,
    /// Median charged steps to the first goal episode (censored: `> budget`).
    StepsToGoal,
}

impl TableStat {
    fn statistic(self) -> mctspo::report::statistic::Statistic {
        use mctspo::report::statistic::Statistic;
        match self {
            TableStat::Mean => Statistic::Mean,
            TableStat::Median => Statistic::Median,
            TableStat::Iqm => Statistic::Iqm,
            TableStat::Success => Statistic::Success,
            TableStat::StepsToGoal => Statistic::StepsToGoal,
        }
    }
}

#[derive(Args)]
struct CompareArgs {
    /// The reference sweep directory (say, the last release's records).
    base: PathBuf,
    /// The sweep directory to judge.
    new: PathBuf,
    /// The statistic compared.
    #[arg(long, value_enum, default_value_t = CompareStat::Mean)]
    stat: CompareStat,
    /// The interval is two-sided at level 1 - alpha.
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    alpha: f64,
}

#[derive(Clone, Copy, ValueEnum)]
enum CompareStat {
    /// Mean final best return.
    Mean,
    /// Fraction of trials that reached the goal.
    Success,
}

#[derive(Args)]
struct PlotArgs {
    dir: PathBuf,
    #[arg(long)]
    out: PathBuf,
    /// Draw these configs (labels or algo-label) instead of each family's best.
    #[arg(long, value_delimiter = ',', value_name = "LABEL[,LABEL]")]
    configs: Option<Vec<String>>,
    /// Only these envs (labels as in the records), in this order.
    #[arg(long, value_delimiter = ',')]
    envs: Option<Vec<String>>,
    /// A logarithmic env-steps axis.
    #[arg(long)]
    logx: bool,
    /// The band around each mean: se (std/sqrt(n), the paper's), ci (95% bootstrap
    /// interval of the mean) or none.
    #[arg(long, value_enum, default_value_t = BandArg::Se)]
    band: BandArg,
    /// Thin per-trial lines under each mean.
    #[arg(long)]
    trials: bool,
    /// The difficulty study's figure: x = this task parameter, y = --stat, one line per
    /// algorithm config, one panel per task (the curve options do not apply).
    #[arg(long = "by-param", value_name = "KEY")]
    by_param: Option<String>,
    /// With --by-param: the statistic on the y axis.
    #[arg(long, value_enum)]
    stat: Option<TableStat>,
}

#[derive(Clone, Copy, ValueEnum)]
enum BandArg {
    Se,
    Ci,
    None,
}

#[derive(Args)]
struct ExportArgs {
    dir: PathBuf,
    /// Path prefix of the two files (`out/quick` writes out/quick-runs.csv and
    /// out/quick-curves.csv).
    #[arg(long, value_name = "PREFIX")]
    out: PathBuf,
}

#[derive(Args)]
struct CheckArgs {
    dir: PathBuf,
    #[arg(long)]
    thresholds: PathBuf,
}

#[derive(Args)]
struct ReplayArgs {
    file: PathBuf,
}

#[derive(Args)]
struct BenchArgs {
    #[arg(long)]
    env: Option<String>,
    /// What to measure (default: all).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(mctspo::bench::whats()))]
    what: Option<String>,
    /// Bound on each measurement, in seconds (at most 3600).
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_end(&e),
    };
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            note!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Where clap ends the program itself: help and version go through [`emit_text`], so a
/// full or closed stdout is reported (or ends quietly) as for every other output; a
/// missing command is one `error:` line; a usage error is clap's `error:` line and usage.
fn clap_end(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            emit_text(&e.render().to_string());
            ExitCode::SUCCESS
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            note!("error: a command is required (`mctspo --help` lists them)");
            ExitCode::from(2)
        }
        _ => {
            note!("{}", e.render().to_string().trim_end());
            ExitCode::from(2)
        }
    }
}

fn dispatch(command: Command) -> Result<ExitCode> {
    match command {
        Command::Envs => {
            emit_text(&mctspo::envs::registry::describe_all());
            Ok(ExitCode::SUCCESS)
        }
        Command::Run(args) => cmd_run(&args),
        Command::Replay(args) => cmd_replay(&args),
        Command::Sweep(args) => cmd_sweep(&args),
        Command::Rollout(a) => rollout(&a),
        Command::Bench(a) => bench(&a),
        Command::Table(a) => {
            let format = a.format.format();
            let stat = a.stat.statistic();
            let options = mctspo::report::table::TableOptions { stat, stderr: a.stderr, ci: a.ci };
            let mut records = mctspo::report::records::scan(&a.dir)?;
            mctspo::report::records::check_curves(&records)?;
            mctspo::report::records::infer_legacy_goals(&mut records)?;
            if let Some(key) = &a.by_param {
                use mctspo::report::by_param::ParamStudy;
                let study = ParamStudy::build(&records, key, options)?;
                emit_text(&match format {
                    mctspo::report::table::Format::Markdown => study.to_markdown(),
                    mctspo::report::table::Format::Csv => study.to_csv(),
                });
                if format == mctspo::report::table::Format::Csv {
                    for line in &study.incomplete {
                        note!("note: run not counted: {line}");
                    }
                }
                return Ok(ExitCode::SUCCESS);
            }
            let table = mctspo::report::table::Table::build(&records, options)?;
            emit_text(&table.render(format));
            if format == mctspo::report::table::Format::Csv {
                for line in &table.incomplete {
                    note!("note: incomplete run, not averaged: {line}");
                }
                for line in &table.failed {
                    note!("note: failed run, not averaged: {line}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Export(a) => {
            let export = mctspo::report::export::export(&a.dir)?;
            for path in mctspo::report::export::write(&export, &a.out)? {
                emit(&format!("wrote {}", path.display()));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Plot(a) => {
            let mut records = mctspo::report::records::scan(&a.dir)?;
            mctspo::report::records::infer_legacy_goals(&mut records)?;
            if let Some(key) = &a.by_param {
                use mctspo::report::by_param::ParamStudy;
                if a.configs.is_some() || a.envs.is_some() || a.logx || a.trials {
                    bail!(
                        "--by-param draws one line per config against {key}: --configs, \
                         --envs, --logx and --trials are options of the curves figure"
                    );
                }
                mctspo::report::records::check_curves(&records)?;
                let stat = a.stat.unwrap_or(TableStat::Success).statistic();
                let options =
                    mctspo::report::table::TableOptions { stat, stderr: false, ci: false };
                let study = ParamStudy::build(&records, key, options)?;
                study.write_svg(&a.out)?;
                emit_text(&study.describe());
                emit(&format!("wrote {} ({} panels)", a.out.display(), study.panels.len()));
                for line in &study.incomplete {
                    note!("note: run not counted: {line}");
                }
                return Ok(ExitCode::SUCCESS);
            }
            if a.stat.is_some() {
                bail!("--stat goes with --by-param (the curves figure draws best returns)");
            }
            use mctspo::report::plot::{Band, Figure, PlotOptions};
            let options = PlotOptions {
                configs: a.configs.clone(),
                envs: a.envs.clone(),
                logx: a.logx,
                band: match a.band {
                    BandArg::Se => Band::StdError,
                    BandArg::Ci => Band::Bootstrap,
                    BandArg::None => Band::None,
                },
                trials: a.trials,
            };
            let figure = Figure::with_options(&records, &options)?;
            figure.write_svg(&a.out)?;
            emit_text(&figure.describe());
            emit(&format!("wrote {} ({} panels)", a.out.display(), figure.panels.len()));
            for name in &figure.incomplete {
                note!("note: incomplete run, not drawn: {name}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Check(a) => {
            let records = mctspo::report::records::scan(&a.dir)?;
            mctspo::report::records::check_curves(&records)?;
            let report = mctspo::report::check::check(&records, &a.thresholds)?;
            for name in &report.incomplete {
                note!("note: incomplete run, not averaged: {name}");
            }
            emit_text(&report.render());
            Ok(if report.passed() { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        Command::Compare(a) => {
            use mctspo::report::statistic::Statistic;
            let stat = match a.stat {
                CompareStat::Mean => Statistic::Mean,
                CompareStat::Success => Statistic::Success,
            };
            mctspo::report::compare::check_alpha(a.alpha)?;
            let base = mctspo::report::records::scan(&a.base)?;
            let new = mctspo::report::records::scan(&a.new)?;
            let comparison = mctspo::report::compare::compare(&base, &new, stat, a.alpha)?;
            for note in &comparison.notes {
                note!("note: {note}");
            }
            emit_text(&comparison.render());
            Ok(if comparison.any_worse() { ExitCode::from(1) } else { ExitCode::SUCCESS })
        }
    }
}

fn rollout(a: &RolloutArgs) -> Result<ExitCode> {
    use mctspo::rollout_csv::{read_actions, run_rollout};
    let config = env_config(&a.env)?;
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
                Err(mctspo::rollout_csv::RolloutError::Write(e))
                    if e.kind() == std::io::ErrorKind::BrokenPipe =>
                {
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

fn bench(a: &BenchArgs) -> Result<ExitCode> {
    mctspo::bench::run(a.what.as_deref(), a.env.as_deref(), a.seconds, &mut |line| emit(line))?;
    Ok(ExitCode::SUCCESS)
}

fn env_config(a: &EnvArgs) -> Result<mctspo::envs::EnvConfig> {
    Ok(mctspo::envs::EnvConfig::from_strings(&a.env, &a.params, a.model.clone())?)
}

/// `--steps` accepts `5e6`-style numbers; only whole, positive step counts.
fn parse_steps(s: &str) -> Result<u64> {
    let v: f64 = s.trim().parse().with_context(|| format!("--steps {s}: not a number"))?;
    if !(v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v <= mctspo::sweep::MAX_BUDGET as f64) {
        bail!(
            "--steps {s}: expected a whole number of env steps from 1 to {:e}",
            mctspo::sweep::MAX_BUDGET
        );
    }
    Ok(v as u64)
}

/// The most worker threads or side-by-side runs a process starts.
const MAX_WORKERS: usize = 1024;

/// `--threads` / `--jobs`: a whole number of workers in 1..=1024.
fn parse_workers(s: &str) -> std::result::Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_WORKERS).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number of workers from 1 to {MAX_WORKERS}")),
    }
}

fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n: &usize| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .min(MAX_WORKERS)
}

fn cmd_run(a: &RunArgs) -> Result<ExitCode> {
    let env = env_config(&a.env)?;
    let family = env.spec.family;
    let algo = mctspo::algos::AlgoConfig::new(a.algo, family, &a.algo_flags.settings)?;
    let steps = match &a.steps {
        Some(s) => parse_steps(s)?,
        None => mctspo::run::default_budget(family),
    };
    let spec = mctspo::run::RunSpec {
        env,
        algo,
        steps,
        count: a.count,
        seed: a.seed,
        trial: a.trial.unwrap_or(a.seed),
        threads: a.threads.unwrap_or_else(default_threads),
        out: a.out.clone(),
        checkpoint_every: mctspo::run::checkpoint_file::period(a.checkpoint_every),
    };
    let bar = mctspo::progress::RunBar::new(steps, a.quiet);
    stop_on_signals(None)?;
    let summary = match mctspo::sweep::single::run_single(&spec, &bar, a.rerun_mismatched) {
        Ok(summary) => summary,
        Err(mctspo::sweep::single::SingleRunError::Run(
            e @ mctspo::algos::RunError::Stopped { signal, .. },
        )) => {
            bar.finish();
            note!("run: {e}");
            return Ok(ExitCode::from(128 + signal.clamp(1, 127) as u8));
        }
        Err(e) => return Err(e.into()),
    };
    bar.finish();
    emit(&format!(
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

fn cmd_replay(a: &ReplayArgs) -> Result<ExitCode> {
    let r = mctspo::algos::replay(&a.file)?;
    emit(&format!("return={}", r.ret));
    if let Some(m) = r.mean_policy_return {
        emit(&format!("mean_policy_return={m}"));
    }
    if r.ret == r.recorded {
        Ok(ExitCode::SUCCESS)
    } else {
        note!("replay: return {} differs from the recorded best_return {}", r.ret, r.recorded);
        if r.forward_kernel != r.recorded_kernel {
            note!(
                "replay: the record ran forward kernel `{}`, this build `{}`: other arithmetic \
                 gives other floats",
                r.recorded_kernel,
                r.forward_kernel
            );
        }
        Ok(ExitCode::from(1))
    }
}

fn cmd_sweep(a: &SweepArgs) -> Result<ExitCode> {
    use mctspo::sweep;
    let preset = a.preset.preset();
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
    let mut runs = sweep::plan(&preset, &opts, &a.out)?;
    let shard = a.shard.as_deref().map(sweep::parse_shard).transpose()?;
    if let Some(i) = a.only {
        if i >= runs.len() {
            bail!("--only {i}: the sweep has runs 0..{}", runs.len() - 1);
        }
        if let Some((k, n)) = shard
            && i % n != k
        {
            bail!("--only {i} is not in --shard {k}/{n}: the two select no run together");
        }
    }
    if a.dry_run || a.list {
        for r in &runs {
            emit(&r.list_line());
        }
        emit(&sweep::total_line(&runs));
        return Ok(ExitCode::SUCCESS);
    }
    if a.estimate {
        let e = mctspo::sweep::estimate::estimate(&runs, a.jobs.unwrap_or_else(default_threads))?;
        for c in &e.cells {
            emit(&c.line());
        }
        emit(&e.total_line());
        return Ok(ExitCode::SUCCESS);
    }
    mctspo::sweep::single::prepare_out_dir(&a.out)?;
    // The whole plan, before selecting, so every task of a sharded sweep writes the same.
    sweep::write_plan(&runs, &a.out)?;
    if let Some(i) = a.only {
        runs = vec![runs.swap_remove(i)];
    }
    if let Some((i, n)) = shard {
        runs.retain(|r| r.index % n == i);
    }
    let jobs = a.jobs.unwrap_or_else(default_threads);
    let held = if a.only.is_some() { sweep::HeldRuns::Wait } else { sweep::HeldRuns::Skip };
    let state = std::sync::Arc::new(sweep::SweepState::default());
    stop_on_signals(Some(state.clone()))?;
    let bar =
        mctspo::progress::SweepBar::new(!std::io::IsTerminal::is_terminal(&std::io::stderr()));
    let summary = sweep::execute(&runs, jobs, held, &state, &bar)?;
    bar.finish();
    if let Some(signal) = mctspo::run::stop::stop_signal() {
        let finished = summary.ran - summary.stopped.len();
        let rerun = if summary.stopped.is_empty() {
            "none".to_string()
        } else {
            let indices: Vec<&str> =
                summary.stopped.iter().map(|l| l.split(' ').next().unwrap_or("?")).collect();
            indices.join(",")
        };
        let how = if a.checkpoint_every > 0.0 && !summary.stopped.is_empty() {
            " (from their checkpoints)"
        } else {
            ""
        };
        note!(
            "sweep: stopped by {}: {finished} run(s) finished; in flight, rerun on resume: {rerun}{how}",
            mctspo::run::stop::signal_name(signal)
        );
        return Ok(ExitCode::from(128 + signal.clamp(1, 127) as u8));
    }
    emit(&format!(
        // Keys scripts read keep their places; new ones go at the end.
        "sweep ran={} skipped_complete={} failed={} env_steps={} wall_s={:.1} steps_per_s={:.0} held_elsewhere={} failed_before={} mismatched={} undone={}",
        summary.ran,
        summary.skipped_complete,
        summary.failed.len(),
        summary.env_steps,
        summary.wall_s,
        summary.env_steps as f64 / summary.wall_s.max(1e-9),
        summary.held_elsewhere.len(),
        summary.failed_before.len(),
        summary.mismatched.len(),
        summary.undone
    ));
    let failed = summary.failed.len() + summary.failed_before.len();
    if failed == 0 && !summary.mismatched.is_empty() {
        // Listed one per line above (as notes); the grid is not what was asked for.
        note!(
            "error: {} complete run(s) of another plan were not overwritten (--rerun-mismatched \
             replaces them)",
            summary.mismatched.len()
        );
        return Ok(ExitCode::from(2));
    }
    if failed == 0 && !summary.held_unnamed.is_empty() {
        // Listed one per line above (as notes). A live holder finishes what it holds;
        // these runs may have none, and the grid is not whole.
        note!(
            "error: {} planned run(s) left undone: their claim or takeover lock names no \
             holder (a crash between creating and writing it), so nobody may be running them; \
             such a file is abandoned once {}s old, and the sweep run again then runs them",
            summary.held_unnamed.len(),
            mctspo::sweep::claim::STALE_AFTER.as_secs()
        );
        return Ok(ExitCode::from(1));
    }
    if failed == 0 {
        Ok(ExitCode::SUCCESS)
    } else {
        // A grid with a failed run is not whole: Slurm's afterok report must not run.
        let all: Vec<&String> = summary.failed.iter().chain(&summary.failed_before).collect();
        let joined: Vec<&str> = all.iter().map(|s| s.as_str()).collect();
        note!("error: {failed} run(s) failed: {}", joined.join("; "));
        Ok(ExitCode::from(1))
    }
}

/// On the first SIGINT or SIGTERM every run of the process writes its checkpoint at its
/// next safe point and stops ([`mctspo::run::stop::request_stop`]); a sweep starts no
/// more runs, says how far it got, and exits with 128 + the signal's number. A second
/// signal exits at once: a sweep's runs in flight then rerun on resume from their last
/// checkpoint (their records say `running`, with the curve so far).
fn stop_on_signals(state: Option<std::sync::Arc<mctspo::sweep::SweepState>>) -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
        .context("cannot install the signal handlers")?;
    std::thread::spawn(move || {
        let mut signals = signals.forever();
        if let Some(sig) = signals.next() {
            mctspo::run::stop::request_stop(sig);
        }
        if let Some(sig) = signals.next() {
            let name = mctspo::run::stop::signal_name(sig);
            match &state {
                Some(state) => {
                    let finished = state.finished.load(std::sync::atomic::Ordering::Relaxed);
                    let in_flight = state.in_flight.lock().map(|v| v.clone()).unwrap_or_default();
                    let left = state.left_running();
                    let rerun = if left.is_empty() { "none".to_string() } else { left.join(",") };
                    // The runs in flight are given up: free them for the resume at once.
                    for (_, claim) in &in_flight {
                        let _ = std::fs::remove_file(claim);
                    }
                    note!(
                        "sweep: stopped by {name} (twice): {finished} run(s) finished; in flight, rerun on resume: {rerun}"
                    );
                }
                None => note!("run: stopped by {name} (twice), without a checkpoint"),
            }
            std::process::exit(128 + sig);
        }
    });
    Ok(())
}

/// Prints one line on stdout. A reader that has gone (`| head -1`) ends the program
/// quietly with the status a process killed by SIGPIPE has, never a panic.
fn emit(line: &str) {
    emit_text(&format!("{line}\n"));
}

/// As [`emit`], for text that brings its own line ends.
fn emit_text(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(141);
        }
        note!("error: cannot write to stdout: {e}");
        std::process::exit(2);
    }
}
