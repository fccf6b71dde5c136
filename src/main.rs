//! The `mctspo` command line: parse, call the library, print. No logic of its own.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use mctspo::algos::AlgoSettings;

#[derive(Parser)]
#[command(
    name = "mctspo",
    version,
    about = "MCTSPO, Deep GA and TRPO on sparse-reward control tasks"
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
    /// Compare final mean best returns with a thresholds file.
    Check(CheckArgs),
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

/// Algorithm flags; which apply depends on --algo (design.md §6).
#[derive(Args, Clone, Default)]
struct AlgoFlags {
    /// MCTSPO widening coefficient k (default 0.5).
    #[arg(long)]
    k: Option<f64>,
    /// MCTSPO widening exponent alpha in (0, 1] (default 0.5).
    #[arg(long)]
    alpha: Option<f64>,
    /// MCTSPO UCB constant (default 1.414 classic, 10 MuJoCo).
    #[arg(long)]
    c: Option<f64>,
    /// Safe-mutation divergence bound Dmax (default 1.0).
    #[arg(long)]
    dmax: Option<f64>,
    /// MCTSPO candidate actions per node (default 4).
    #[arg(long = "n-ca")]
    n_ca: Option<usize>,
    /// MCTSPO initial edge value: zero (paper-era code, default) or neg-inf (2021 code).
    #[arg(long)]
    q0: Option<String>,
    /// Hidden activation of the deterministic MLP: relu (authors' code, default) or tanh (paper text).
    #[arg(long = "hidden-activation")]
    hidden_activation: Option<String>,
    /// MCTSPO leaves evaluated per round (default 1: the paper's sequential search).
    #[arg(long = "parallel-leaves")]
    parallel_leaves: Option<usize>,
    /// Deep GA population (default 100).
    #[arg(long)]
    population: Option<usize>,
    /// Deep GA truncation size (default 20).
    #[arg(long)]
    truncation: Option<usize>,
    /// Deep GA elites kept unmutated (default 3).
    #[arg(long)]
    elites: Option<usize>,
    /// Deep GA episodes per evaluation (default 1; the authors' argparser reads 5).
    #[arg(long = "episodes-per-eval")]
    episodes_per_eval: Option<usize>,
    /// TRPO max KL (default 0.1).
    #[arg(long = "max-kl")]
    max_kl: Option<f64>,
    /// TRPO batch in env steps (default 1000 classic, 5000 MuJoCo).
    #[arg(long)]
    batch: Option<usize>,
    /// TRPO conjugate-gradient iterations (default 10).
    #[arg(long = "cg-iters")]
    cg_iters: Option<usize>,
    /// TRPO discount (default 0.99).
    #[arg(long)]
    discount: Option<f64>,
    /// TRPO GAE lambda (default 1.0).
    #[arg(long = "gae-lambda")]
    gae_lambda: Option<f64>,
}

impl AlgoFlags {
    fn settings(&self) -> AlgoSettings {
        AlgoSettings {
            k: self.k,
            alpha: self.alpha,
            c: self.c,
            dmax: self.dmax,
            n_ca: self.n_ca,
            q0: self.q0.clone(),
            hidden_activation: self.hidden_activation.clone(),
            parallel_leaves: self.parallel_leaves,
            population: self.population,
            truncation: self.truncation,
            elites: self.elites,
            episodes_per_eval: self.episodes_per_eval,
            max_kl: self.max_kl,
            batch: self.batch,
            cg_iters: self.cg_iters,
            discount: self.discount,
            gae_lambda: self.gae_lambda,
        }
    }
}

#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    env: EnvArgs,
    /// mctspo, deep-ga or trpo.
    #[arg(long)]
    algo: String,
    #[command(flatten)]
    algo_flags: AlgoFlags,
    /// Env-step budget (accepts 5e6; default 5e6 classic, 2e7 MuJoCo).
    #[arg(long)]
    steps: Option<String>,
    /// Run seed (default 0).
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Trial index for the file names (default: the seed).
    #[arg(long)]
    trial: Option<u32>,
    /// Worker threads (default: RAYON_NUM_THREADS if set, else all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct SweepArgs {
    /// table1 (the paper's grid) or quick (every family on every task, a few minutes).
    #[arg(long)]
    preset: String,
    #[arg(long, value_delimiter = ',')]
    envs: Option<Vec<String>>,
    #[arg(long, value_delimiter = ',')]
    algos: Option<Vec<String>>,
    #[arg(long)]
    trials: Option<u32>,
    /// Multiply every budget by F (rounded up to at least one horizon).
    #[arg(long)]
    scale: Option<f64>,
    /// Runs side by side (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Threads per run (default 1).
    #[arg(long)]
    threads: Option<usize>,
    /// MCTSPO leaves evaluated per round in every mctspo run (default 1, the paper's search).
    #[arg(long = "parallel-leaves")]
    parallel_leaves: Option<usize>,
    /// A grid over an env parameter: KEY=V1,V2 (repeatable).
    #[arg(long = "param", value_name = "KEY=V1,V2")]
    params: Vec<String>,
    /// Print the runs and the total, run nothing.
    #[arg(long = "dry-run")]
    dry_run: bool,
    /// Same as --dry-run (one line per run with a stable index).
    #[arg(long)]
    list: bool,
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
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
struct TableArgs {
    dir: PathBuf,
    /// md (default) or csv.
    #[arg(long, default_value = "md")]
    format: String,
    /// Add +- standard error.
    #[arg(long)]
    stderr: bool,
}

#[derive(Args)]
struct PlotArgs {
    dir: PathBuf,
    #[arg(long)]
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
    /// env, policy, mctspo, deep-ga or trpo (default: all).
    #[arg(long)]
    what: Option<String>,
    /// Bound on each measurement, in seconds.
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn dispatch(command: Command) -> Result<ExitCode> {
    match command {
        Command::Envs => {
            print!("{}", mctspo::envs::registry::describe_all());
            Ok(ExitCode::SUCCESS)
        }
        Command::Run(args) => cmd_run(&args),
        Command::Replay(args) => cmd_replay(&args),
        Command::Sweep(args) => cmd_sweep(&args),
        Command::Rollout(a) => rollout(&a),
        Command::Bench(a) => bench(&a),
        Command::Table(a) => {
            let format = mctspo::report::table::Format::parse(&a.format)?;
            let records = mctspo::report::records::scan(&a.dir)?;
            let table = mctspo::report::table::Table::from_records(&records);
            print!("{}", table.render(format, a.stderr));
            if format == mctspo::report::table::Format::Csv {
                for line in &table.incomplete {
                    eprintln!("note: incomplete run, not averaged: {line}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Plot(a) => {
            let records = mctspo::report::records::scan(&a.dir)?;
            let figure = mctspo::report::plot::Figure::from_records(&records)?;
            figure.write_svg(&a.out)?;
            print!("{}", figure.describe());
            println!("wrote {} ({} panels)", a.out.display(), figure.panels.len());
            for name in &figure.incomplete {
                eprintln!("note: incomplete run, not drawn: {name}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Check(a) => {
            let records = mctspo::report::records::scan(&a.dir)?;
            let report = mctspo::report::check::check(&records, &a.thresholds)?;
            for name in &report.incomplete {
                eprintln!("note: incomplete run, not averaged: {name}");
            }
            print!("{}", report.render());
            Ok(if report.passed() { ExitCode::SUCCESS } else { ExitCode::from(1) })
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
            run_rollout(&config, &actions, &mut w)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn bench(a: &BenchArgs) -> Result<ExitCode> {
    mctspo::bench::run(a.what.as_deref(), a.env.as_deref(), a.seconds, &mut |line| {
        println!("{line}")
    })?;
    Ok(ExitCode::SUCCESS)
}

fn env_config(a: &EnvArgs) -> Result<mctspo::envs::EnvConfig> {
    Ok(mctspo::envs::EnvConfig::from_strings(&a.env, &a.params, a.model.clone())?)
}

/// `--steps` accepts `5e6`-style numbers; only whole, positive step counts.
fn parse_steps(s: &str) -> Result<u64> {
    let v: f64 = s.trim().parse().with_context(|| format!("--steps {s}: not a number"))?;
    if !(v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v <= 1e15) {
        bail!("--steps {s}: expected a whole number of env steps >= 1");
    }
    Ok(v as u64)
}

fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n: &usize| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn cmd_run(a: &RunArgs) -> Result<ExitCode> {
    let env = env_config(&a.env)?;
    let family = env.spec.family;
    let algo = mctspo::algos::AlgoConfig::new(&a.algo, family, &a.algo_flags.settings())?;
    let steps = match &a.steps {
        Some(s) => parse_steps(s)?,
        None => mctspo::algos::default_budget(family),
    };
    let spec = mctspo::algos::RunSpec {
        env,
        algo,
        steps,
        seed: a.seed,
        trial: a.trial.unwrap_or(a.seed),
        threads: a.threads.unwrap_or_else(default_threads),
        out: a.out.clone(),
    };
    let bar = mctspo::progress::RunBar::new(steps, a.quiet);
    let summary = mctspo::algos::run(&spec, &bar)?;
    bar.finish();
    println!(
        "env_steps={} episodes={} best_return={} wall_s={:.3} record={}",
        summary.env_steps,
        summary.episodes,
        summary.best_return,
        summary.wall_s,
        summary.json_path.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_replay(a: &ReplayArgs) -> Result<ExitCode> {
    let r = mctspo::algos::replay(&a.file)?;
    println!("return={}", r.ret);
    if let Some(m) = r.mean_policy_return {
        println!("mean_policy_return={m}");
    }
    if r.ret == r.recorded {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("replay: return {} differs from the recorded best_return {}", r.ret, r.recorded);
        Ok(ExitCode::from(1))
    }
}

fn cmd_sweep(a: &SweepArgs) -> Result<ExitCode> {
    use mctspo::sweep;
    let preset = sweep::preset(&a.preset)?;
    let opts = sweep::SweepOptions {
        envs: a.envs.clone(),
        algos: a.algos.clone(),
        trials: a.trials,
        scale: a.scale,
        params: a.params.clone(),
        threads: a.threads.unwrap_or(1),
        parallel_leaves: a.parallel_leaves,
    };
    let mut runs = sweep::plan(&preset, &opts, &a.out)?;
    if a.dry_run || a.list {
        for r in &runs {
            println!("{}", r.list_line());
        }
        println!("{}", sweep::total_line(&runs));
        return Ok(ExitCode::SUCCESS);
    }
    if a.estimate {
        let e = mctspo::sweep_estimate::estimate(&runs, a.jobs.unwrap_or_else(default_threads))?;
        for c in &e.cells {
            println!("{}", c.line());
        }
        println!("{}", e.total_line());
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(i) = a.only
        && i >= runs.len()
    {
        bail!("--only {i}: the sweep has runs 0..{}", runs.len() - 1);
    }
    let shard = a.shard.as_deref().map(sweep::parse_shard).transpose()?;
    // The whole plan, before selecting, so every task of a sharded sweep writes the same.
    sweep::write_plan(&runs, &a.out)?;
    if let Some(i) = a.only {
        runs = vec![runs.swap_remove(i)];
    }
    if let Some((i, n)) = shard {
        runs.retain(|r| r.index % n == i);
    }
    let jobs = a.jobs.unwrap_or_else(default_threads);
    let bar =
        mctspo::progress::SweepBar::new(!std::io::IsTerminal::is_terminal(&std::io::stderr()));
    let summary = sweep::execute(&runs, jobs, &bar)?;
    bar.finish();
    println!(
        "sweep ran={} skipped_complete={} failed={} env_steps={} wall_s={:.1} steps_per_s={:.0}",
        summary.ran,
        summary.skipped_complete,
        summary.failed.len(),
        summary.env_steps,
        summary.wall_s,
        summary.env_steps as f64 / summary.wall_s.max(1e-9)
    );
    if summary.failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        bail!("{} run(s) failed: {}", summary.failed.len(), summary.failed.join("; "))
    }
}
