//! `mctspo sweep ... --estimate`: what a grid will cost before it is run.
//!
//! Every distinct (env, algo, config) cell of the planned runs gets one short slice: its
//! first run (trial 0's seed) at [`SLICE_FRACTION`] of its budget, and never less than one
//! horizon (one episode). The slices run `jobs` at a time, as the sweep itself would run
//! them (so they meet the same contention), each in a temporary directory removed
//! afterwards: nothing is written under the sweep's `--out`. A cell's measured env steps
//! per second then give its runs' seconds at their full budgets, and
//! `core_s = runs x budget / rate x threads per run`. The wall time is the sweep's own
//! schedule replayed with those durations: `jobs` workers taking the runs in plan order.
//!
//! A slice sees only the start of a run: an algorithm whose cost per step changes as it
//! learns (a tree that grows, episodes that end early at the goal) is extrapolated from
//! its first percent.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use crate::algos::{RunError, RunSpec};
use crate::record::NoProgress;
use crate::sweep::{PlannedRun, SweepError};

/// The share of a cell's budget its slice runs.
pub const SLICE_FRACTION: f64 = 0.01;

/// One cell's measurement and extrapolation.
#[derive(Clone, Debug, PartialEq)]
pub struct CellEstimate {
    pub env: String,
    pub algo: String,
    pub config: String,
    pub runs: usize,
    /// Env steps the slice ran, and its wall seconds.
    pub slice_steps: u64,
    pub slice_s: f64,
    /// Seconds of one run at its full budget.
    pub run_s: f64,
    /// Core seconds of all the cell's runs (rounded to 0.1 s, as printed).
    pub core_s: f64,
}

impl CellEstimate {
    pub fn line(&self) -> String {
        format!(
            "estimate env={} algo={} config={} runs={} core_s={:.1} slice_steps={} slice_s={:.2} \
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
    pub cells: Vec<CellEstimate>,
    pub jobs: usize,
    pub wall_s: f64,
}

impl Estimate {
    /// The sum of the cells' (printed) core seconds, in hours.
    pub fn total_core_hours(&self) -> f64 {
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

fn cell_key(spec: &RunSpec) -> CellKey {
    (spec.env.label(), spec.algo.algo_name().to_string(), spec.config_label())
}

/// A fresh directory under the system's temporary directory for one slice.
fn scratch_dir(cell: usize) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    std::env::temp_dir().join(format!("mctspo-estimate-{}-{nanos}-{cell}", std::process::id()))
}

/// Runs one slice of `spec`; returns (env steps, wall seconds).
fn run_slice(spec: &RunSpec, cell: usize) -> Result<(u64, f64), SweepError> {
    let dir = scratch_dir(cell);
    let mut slice = spec.clone();
    let horizon = spec.env.horizon() as u64;
    slice.steps = ((spec.steps as f64 * SLICE_FRACTION).ceil() as u64).max(horizon).min(spec.steps);
    slice.out = dir.clone();
    let t0 = Instant::now();
    let result = crate::algos::run(&slice, &NoProgress);
    let wall = t0.elapsed().as_secs_f64();
    // The slice's files are of no use to anyone; a failure to remove them is harmless.
    let _ = std::fs::remove_dir_all(&dir);
    let summary = result?;
    Ok((summary.env_steps, wall))
}

/// Measures a slice of every distinct cell of `runs` (`jobs` at a time) and extrapolates.
pub fn estimate(runs: &[PlannedRun], jobs: usize) -> Result<Estimate, SweepError> {
    let jobs = jobs.max(1);
    // Cells in plan order, each with its runs' count and its first run.
    let mut order: Vec<CellKey> = Vec::new();
    let mut cells: BTreeMap<CellKey, (usize, &RunSpec)> = BTreeMap::new();
    for r in runs {
        let key = cell_key(&r.spec);
        match cells.get_mut(&key) {
            Some((n, _)) => *n += 1,
            None => {
                order.push(key.clone());
                cells.insert(key, (1, &r.spec));
            }
        }
    }
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<(u64, f64), SweepError>>>> =
        Mutex::new((0..order.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(order.len()) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(key) = order.get(i) else { break };
                    let r = run_slice(cells[key].1, i);
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                }
            });
        }
    });
    let mut rate: BTreeMap<CellKey, f64> = BTreeMap::new();
    let mut out = Vec::with_capacity(order.len());
    let measured = results.into_inner().unwrap_or_else(|e| e.into_inner());
    for (key, r) in order.iter().zip(measured) {
        let (slice_steps, slice_s) =
            r.unwrap_or_else(|| Err(SweepError::Bad("a slice did not run".into())))?;
        if slice_steps == 0 {
            return Err(RunError::Other(format!("the slice of {key:?} ran no env steps")).into());
        }
        let (n, spec) = cells[key];
        let per_step = slice_s / slice_steps as f64;
        rate.insert(key.clone(), per_step);
        let run_s = spec.steps as f64 * per_step;
        let core_s = (n as f64 * run_s * spec.threads.max(1) as f64 * 10.0).round() / 10.0;
        out.push(CellEstimate {
            env: key.0.clone(),
            algo: key.1.clone(),
            config: key.2.clone(),
            runs: n,
            slice_steps,
            slice_s,
            run_s,
            core_s,
        });
    }
    // The sweep's schedule: each run goes to the worker that frees up first, in order.
    let mut free_at = vec![0.0f64; jobs];
    for r in runs {
        let d = r.spec.steps as f64 * rate[&cell_key(&r.spec)];
        let w = (0..jobs)
            .min_by(|&a, &b| free_at[a].total_cmp(&free_at[b]))
            .expect("at least one worker");
        free_at[w] += d;
    }
    let wall_s = free_at.iter().copied().fold(0.0, f64::max);
    Ok(Estimate { cells: out, jobs, wall_s })
}
