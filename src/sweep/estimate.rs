//! `mctspo sweep ... --estimate`: what a grid will cost before it is run.
//!
//! Every distinct (env, algo, config) cell of the planned runs gets one short slice: its
//! first run (trial 0's seed) at `SLICE_FRACTION` of its budget, and never less than one
//! horizon (one episode), each in a temporary directory removed afterwards: nothing is
//! written under the sweep's `--out`.
//!
//! The slices run one at a time and are timed in the process's CPU seconds (on Linux;
//! wall seconds elsewhere), so other users of the machine do not inflate the figures:
//! they are core seconds, what a cluster bills. The clock ticks in hundredths of a
//! second, so a slice that takes less than `MIN_SLICE_S` is run again at four times
//! the steps (up to the full budget) until it takes longer. A cell then costs
//! `core_s = runs x budget x seconds per step of its slice`. The wall time is the sweep's
//! own schedule replayed with those durations: `jobs` workers taking the runs in plan
//! order, each run on cores of its own.
//!
//! A slice sees only the start of a run: an algorithm whose cost per step changes as it
//! learns (a tree that grows, episodes that end early at the goal) is extrapolated from
//! its first percent.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use crate::run::recorder::NoProgress;
use crate::sweep::{PlannedRun, SweepError};

/// The share of a cell's budget its slice runs.
pub(crate) const SLICE_FRACTION: f64 = 0.01;
/// A slice shorter than this (in measured seconds) is run again with more steps.
pub(crate) const MIN_SLICE_S: f64 = 0.5;

/// One cell's measurement and extrapolation.
#[derive(Clone, Debug, PartialEq)]
pub struct CellEstimate {
    pub(crate) env: String,
    pub(crate) algo: String,
    pub(crate) config: String,
    pub(crate) runs: usize,
    /// Env steps the (last) slice ran, and its (CPU) seconds.
    pub(crate) slice_steps: u64,
    pub(crate) slice_s: f64,
    /// Seconds (as measured: CPU or wall) of one run at its full budget.
    pub(crate) run_s: f64,
    /// Core seconds of all the cell's runs (rounded to 1 ms, as printed).
    pub(crate) core_s: f64,
}

impl CellEstimate {
    /// The cell's line of the estimate table.
    pub fn line(&self) -> String {
        format!(
            "estimate env={} algo={} config={} runs={} core_s={:.3} slice_steps={} slice_s={:.2} \
             steps_per_s={:.0}",
            self.env,
            self.algo,
            self.config,
            self.runs,
            self.core_s,
            self.slice_steps,
            self.slice_s,
            self.slice_steps as f64 / self.slice_s.max(1e-9)
        )
    }
}

/// The whole grid's estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// One estimate per cell.
    pub cells: Vec<CellEstimate>,
    pub(crate) jobs: usize,
    pub(crate) wall_s: f64,
}

impl Estimate {
    /// The sum of the cells' (printed) core seconds, in hours.
    pub(crate) fn total_core_hours(&self) -> f64 {
        self.cells.iter().map(|c| c.core_s).sum::<f64>() / 3600.0
    }
    /// `estimate total_core_hours=... jobs=<n> wall_hours=...`.
    pub fn total_line(&self) -> String {
        format!(
            "estimate total_core_hours={:.4} jobs={} wall_hours={:.4}",
            self.total_core_hours(),
            self.jobs,
            self.wall_s / 3600.0
        )
    }
}

type CellKey = (String, String, String);

fn cell_key(run: &PlannedRun) -> CellKey {
    (run.spec.env.label(), run.algo.algo_name().to_string(), run.spec.config_label(&run.algo))
}

/// A fresh directory under the system's temporary directory for one slice.
fn scratch_dir(cell: usize) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    std::env::temp_dir().join(format!("mctspo-estimate-{}-{nanos}-{cell}", std::process::id()))
}

/// This process's CPU seconds (user + system, every thread), if the system says.
fn process_cpu_s() -> Option<f64> {
    // CLOCK_PROCESS_CPUTIME_ID: every thread's CPU time, exited ones included, to the
    // nanosecond (/proc/self/stat counts in 10 ms ticks, longer than a tiny slice).
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ProcessCPUTime);
    Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

/// A clock: process CPU seconds where available, else wall seconds.
struct Clock {
    wall: Instant,
    cpu: bool,
}

impl Clock {
    fn start() -> Self {
        Clock { wall: Instant::now(), cpu: process_cpu_s().is_some() }
    }
    fn now(&self) -> f64 {
        if self.cpu { process_cpu_s().unwrap_or(0.0) } else { self.wall.elapsed().as_secs_f64() }
    }
}

/// What one slice measured.
struct Slice {
    /// Whether the seconds are CPU seconds of every thread (else wall seconds).
    cpu: bool,
    steps: u64,
    seconds: f64,
}

/// Runs `spec` for `steps` env steps in a scratch directory.
fn run_slice(run: &PlannedRun, steps: u64, cell: usize) -> Result<Slice, SweepError> {
    let dir = scratch_dir(cell);
    let mut slice = run.spec.clone();
    slice.steps = steps;
    slice.out = dir.clone();
    let clock = Clock::start();
    let t0 = clock.now();
    let result = crate::run::run(&slice, &run.algo, &NoProgress);
    let seconds = (clock.now() - t0).max(0.0);
    // The slice's files are of no use to anyone; a failure to remove them is harmless.
    let _ = std::fs::remove_dir_all(&dir);
    let summary = result?;
    if summary.env_steps == 0 {
        return Err(SweepError::Bad(format!("the slice of cell {cell} ran no env steps")));
    }
    Ok(Slice { cpu: clock.cpu, steps: summary.env_steps, seconds })
}

/// The slice of one cell: 1% of the budget (at least one horizon), longer if too short
/// to time.
fn measure_cell(run: &PlannedRun, cell: usize) -> Result<Slice, SweepError> {
    let spec = &run.spec;
    let horizon = spec.env.horizon() as u64;
    let mut steps =
        ((spec.steps as f64 * SLICE_FRACTION).ceil() as u64).max(horizon).min(spec.steps);
    loop {
        let m = run_slice(run, steps, cell)?;
        if m.seconds >= MIN_SLICE_S || steps >= spec.steps {
            return Ok(m);
        }
        steps = (steps * 4).min(spec.steps);
    }
}

/// Measures a slice of every distinct cell of `runs` (one at a time) and extrapolates
/// to the runs on `jobs` workers.
pub fn estimate(runs: &[PlannedRun], jobs: usize) -> Result<Estimate, SweepError> {
    let jobs = jobs.max(1);
    // Cells in plan order, each with its runs' count and its first run.
    let mut order: Vec<CellKey> = Vec::new();
    let mut cells: BTreeMap<CellKey, (usize, &PlannedRun)> = BTreeMap::new();
    for r in runs {
        let key = cell_key(r);
        match cells.get_mut(&key) {
            Some((n, _)) => *n += 1,
            None => {
                order.push(key.clone());
                cells.insert(key, (1, r));
            }
        }
    }
    // Per cell: wall seconds per env step of one run on cores of its own.
    let mut cost: BTreeMap<CellKey, f64> = BTreeMap::new();
    let mut out = Vec::with_capacity(order.len());
    for (i, key) in order.iter().enumerate() {
        let (n, run) = cells[key];
        let m = measure_cell(run, i)?;
        let threads = run.spec.threads.max(1) as f64;
        // CPU seconds are already core seconds; wall seconds hold `threads` cores.
        let (cores_per_s, wall_per_s) = if m.cpu { (1.0, 1.0 / threads) } else { (threads, 1.0) };
        let per_step_s = m.seconds / m.steps as f64;
        cost.insert(key.clone(), per_step_s * wall_per_s);
        let run_s = run.spec.steps as f64 * per_step_s;
        let core_s = (n as f64 * run_s * cores_per_s * 1000.0).round() / 1000.0;
        out.push(CellEstimate {
            env: key.0.clone(),
            algo: key.1.clone(),
            config: key.2.clone(),
            runs: n,
            slice_steps: m.steps,
            slice_s: m.seconds,
            run_s,
            core_s,
        });
    }
    // The sweep's schedule: each run goes to the worker that frees up first, in order.
    let mut free_at = vec![0.0f64; jobs];
    for r in runs {
        let d = r.spec.steps as f64 * cost[&cell_key(r)];
        let w = (0..jobs)
            .min_by(|&a, &b| free_at[a].total_cmp(&free_at[b]))
            .expect("at least one worker");
        free_at[w] += d;
    }
    let wall_s = free_at.iter().copied().fold(0.0, f64::max);
    Ok(Estimate { cells: out, jobs, wall_s })
}
