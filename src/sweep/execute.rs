//! Running a plan: a pool of workers that claim each run, run it, and report its `done`
//! line; resume, held runs and the stop request.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::*;
use crate::algos::RunError;
use crate::run::recorder::Progress;
use crate::sweep::claim::{Claim, HEARTBEAT, Heartbeat};

/// Told about a sweep's progress.
pub trait SweepProgress: Sync {
    /// The sweep starts: runs and their env steps.
    fn start(&self, _runs: usize, _env_steps: u64) {}
    /// A run took `delta` more env steps.
    fn run_steps(&self, _delta: u64) {}
    /// A run finished; `line` reports it.
    fn run_finished(&self, _line: &str) {}
    /// A line to show as it is (a run that resume will run again, and why).
    fn note(&self, _line: &str) {}
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct SweepSummary {
    pub(crate) ran: usize,
    pub(crate) skipped_complete: usize,
    /// Runs recorded as failed by an earlier sweep, not run again.
    pub(crate) failed_before: Vec<String>,
    /// Runs another process holds (its sweep will finish them).
    pub(crate) held_elsewhere: Vec<String>,
    /// Of those, the runs whose claim or takeover lock names no holder (a crash between
    /// creating and writing it): nobody may be running them, and the file is judged by
    /// its age alone ([`super::claim::STALE_AFTER`]).
    pub(crate) held_unnamed: Vec<String>,
    /// The planned runs without a complete record when the sweep ended (failed, of
    /// another plan, stopped, or held elsewhere and not finished meanwhile).
    pub(crate) undone: usize,
    /// Runs whose record was there but did not count, with the reason.
    pub reruns: Vec<String>,
    /// Runs whose complete record is of another plan: not overwritten (one line each).
    pub(crate) mismatched: Vec<String>,
    pub(crate) failed: Vec<String>,
    /// Runs a stop request (SIGTERM, SIGINT) ended before their budget; they resume
    /// from their checkpoints.
    pub(crate) stopped: Vec<String>,
    pub(crate) env_steps: u64,
    pub(crate) wall_s: f64,
}

/// Forwards one run's episodes to the sweep's overall counter.
struct RunProgress<'a> {
    sweep: &'a dyn SweepProgress,
    last: AtomicU64,
}

impl Progress for RunProgress<'_> {
    fn on_episode(&self, env_steps: u64, _budget: u64, _best: f64) {
        let prev = self.last.swap(env_steps, Ordering::Relaxed);
        self.sweep.run_steps(env_steps.saturating_sub(prev));
    }
    fn on_note(&self, line: &str) {
        self.sweep.note(line);
    }
}

/// How a sweep treats runs that another process holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeldRuns {
    /// Skip them and say so (a whole sweep: the holder will finish them).
    Skip,
    /// Wait for the holder, then run what it left undone (`--only`: the caller's exit
    /// status must say whether the run is done).
    Wait,
}

/// What the sweep's workers share: for the progress line on a signal.
#[derive(Debug, Default)]
pub struct SweepState {
    pub(crate) finished: AtomicUsize,
    /// The `--list` lines of the runs in flight, with the claim each holds.
    pub(crate) in_flight: Mutex<Vec<(String, PathBuf)>>,
    /// The `--list` lines of the runs a stop request ended: their records stay `running`
    /// and they resume from their checkpoints. The one list of them: the summary's
    /// `stopped` is read from here.
    pub(crate) stopped: Mutex<Vec<String>>,
}

/// A lock no code panics under: poisoning would mean a bug, not a state to recover.
fn locked<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().expect("no panics under the lock")
}

impl SweepState {
    /// The indices of the runs a resume reruns: those in flight and those stopped.
    pub(crate) fn left_running(&self) -> Vec<String> {
        let index = |l: &str| l.split(' ').next().unwrap_or("?").to_string();
        let mut out: Vec<String> =
            self.stopped.lock().map(|v| v.iter().map(|l| index(l)).collect()).unwrap_or_default();
        if let Ok(v) = self.in_flight.lock() {
            out.extend(v.iter().map(|(l, _)| index(l)));
        }
        out.sort_by_key(|i| i.parse::<usize>().unwrap_or(usize::MAX));
        out.dedup();
        out
    }

    fn begin(&self, line: String, claim: PathBuf) {
        locked(&self.in_flight).push((line, claim));
    }

    fn end(&self, line: &str) {
        locked(&self.in_flight).retain(|(l, _)| l != line);
    }
}

/// The runs a sweep has to do, and what it says about those it does not, from their
/// resume states.
struct Triage<'r> {
    todo: Vec<&'r PlannedRun>,
    reruns: Vec<String>,
    failed_before: Vec<String>,
    mismatched_before: Vec<String>,
}

impl<'r> Triage<'r> {
    fn of(runs: &'r [PlannedRun], progress: &dyn SweepProgress) -> Self {
        let mut t = Triage {
            todo: Vec::new(),
            reruns: Vec::new(),
            failed_before: Vec::new(),
            mismatched_before: Vec::new(),
        };
        for r in runs {
            match r.resume_state() {
                ResumeState::Complete => {}
                ResumeState::Failed => {
                    let line = format!(
                        "failed before, not rerun (--retry-failed runs it) {}",
                        r.list_line()
                    );
                    progress.note(&line);
                    t.failed_before.push(line);
                }
                ResumeState::NotStarted => t.todo.push(r),
                ResumeState::Rerun(why) => {
                    let line = format!("rerun {}: {why}", r.list_line());
                    progress.note(&line);
                    t.reruns.push(line);
                    t.todo.push(r);
                }
                ResumeState::Mismatched(why) => {
                    let line = mismatched_line(r, &why);
                    progress.note(&line);
                    t.mismatched_before.push(line);
                }
                ResumeState::DamagedRecord(why) => {
                    let line = format!(
                        "rerun {}: damaged record {}: {why}",
                        r.list_line(),
                        r.json_path().display()
                    );
                    progress.note(&line);
                    t.reruns.push(line);
                    t.todo.push(r);
                }
            }
        }
        t
    }
}

/// What the workers report about the runs they did not finish.
#[derive(Default)]
struct Reports {
    failed: Vec<String>,
    /// With each run's index, to look again at the end whether its holder finished it.
    held_elsewhere: Vec<(usize, String)>,
    held_unnamed: Vec<String>,
    mismatched: Vec<String>,
}

/// The sweep's workers: each takes the next run to do until none is left or a stop is
/// requested.
struct WorkerPool<'a> {
    todo: &'a [&'a PlannedRun],
    held: HeldRuns,
    state: &'a SweepState,
    progress: &'a dyn SweepProgress,
    heartbeat: Heartbeat,
    next: AtomicUsize,
    ran: AtomicUsize,
    done_meanwhile: AtomicUsize,
    env_steps: AtomicU64,
    reports: Mutex<Reports>,
}

impl WorkerPool<'_> {
    /// One worker's loop.
    fn work(&self) {
        while !crate::run::stop::stop_requested() {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            let Some(run) = self.todo.get(i) else { break };
            let Some(claim) = self.claim(run) else { continue };
            if !self.run_claimed(run, claim) {
                break;
            }
        }
    }

    /// Claims `run`, or reports why it is not this worker's to run.
    fn claim(&self, run: &PlannedRun) -> Option<Claim> {
        match claim_run(run, self.held) {
            Ok(Claimed::Yes(c, set_aside)) => {
                if let Some(line) = set_aside {
                    self.progress.note(&line);
                }
                Some(c)
            }
            Ok(Claimed::Elsewhere(holder, named)) => {
                let line = format!("held elsewhere ({holder}) {}", run.list_line());
                self.progress.note(&line);
                let mut reports = locked(&self.reports);
                if !named {
                    reports.held_unnamed.push(line.clone());
                }
                reports.held_elsewhere.push((run.index, line));
                None
            }
            Ok(Claimed::DoneMeanwhile) => {
                self.done_meanwhile.fetch_add(1, Ordering::Relaxed);
                None
            }
            Ok(Claimed::Mismatched(why)) => {
                // Another process finished it under another plan meanwhile.
                let line = mismatched_line(run, &why);
                self.progress.note(&line);
                locked(&self.reports).mismatched.push(line);
                None
            }
            Err(e) => {
                let msg = format!("FAILED {}: {e}", run.list_line());
                self.progress.run_finished(&msg);
                locked(&self.reports).failed.push(msg);
                None
            }
        }
    }

    /// Runs a claimed run and reports its end; false when a stop request ended it (it
    /// resumes from its checkpoint).
    fn run_claimed(&self, run: &PlannedRun, claim: Claim) -> bool {
        self.heartbeat.hold(&claim);
        self.state.begin(run.list_line(), claim.path().to_path_buf());
        self.ran.fetch_add(1, Ordering::Relaxed);
        let rp = RunProgress { sweep: self.progress, last: AtomicU64::new(0) };
        // `None`: a stop request ended the run.
        let line = match crate::run::run(&run.spec, &run.algo, &rp) {
            Ok(s) => {
                self.env_steps.fetch_add(s.env_steps, Ordering::Relaxed);
                Some(format!(
                    "done {} best_return={} env_steps={} wall_s={:.1}",
                    run.list_line(),
                    s.best_return,
                    s.env_steps,
                    s.wall_s
                ))
            }
            Err(RunError::Stopped { .. }) => None,
            Err(e) => {
                let msg = format!("FAILED {}: {e}", run.list_line());
                locked(&self.reports).failed.push(msg.clone());
                Some(msg)
            }
        };
        // A stopped run is listed before it leaves the in-flight list, so a second
        // signal in between still names it.
        if line.is_none() {
            locked(&self.state.stopped).push(run.list_line());
        }
        self.heartbeat.release(&claim);
        drop(claim);
        self.state.end(&run.list_line());
        let Some(line) = line else { return false };
        self.state.finished.fetch_add(1, Ordering::Relaxed);
        self.progress.run_finished(&line);
        true
    }
}

/// Refreshes the claims `heartbeat` holds every [`HEARTBEAT`] until no worker is left.
fn beat_while_working(heartbeat: &Heartbeat, workers_left: &AtomicUsize) {
    let tick = Duration::from_millis(200);
    let mut since = Duration::ZERO;
    while workers_left.load(Ordering::Acquire) > 0 {
        std::thread::sleep(tick);
        since += tick;
        if since >= HEARTBEAT {
            heartbeat.beat();
            since = Duration::ZERO;
        }
    }
}

/// Runs every run not yet complete on `jobs` workers (one run per worker at a time).
/// Each run is claimed first (see `super::claim`), so processes sharing the output
/// directory never run one run twice; whether it is still to do is decided under the
/// claim.
pub fn execute(
    runs: &[PlannedRun],
    jobs: usize,
    held: HeldRuns,
    state: &SweepState,
    progress: &dyn SweepProgress,
) -> Result<SweepSummary, SweepError> {
    let Triage { todo, reruns, failed_before, mismatched_before } = Triage::of(runs, progress);
    let skipped = runs.len() - todo.len() - failed_before.len() - mismatched_before.len();
    progress.start(todo.len(), todo.iter().map(|r| r.spec.steps).sum());
    let pool = WorkerPool {
        todo: &todo,
        held,
        state,
        progress,
        heartbeat: Heartbeat::default(),
        next: AtomicUsize::new(0),
        ran: AtomicUsize::new(0),
        done_meanwhile: AtomicUsize::new(0),
        env_steps: AtomicU64::new(0),
        reports: Mutex::new(Reports { mismatched: mismatched_before, ..Reports::default() }),
    };
    let workers_left = AtomicUsize::new(jobs.max(1).min(todo.len().max(1)));
    let started = Instant::now();
    std::thread::scope(|scope| {
        scope.spawn(|| beat_while_working(&pool.heartbeat, &workers_left));
        for _ in 0..workers_left.load(Ordering::Acquire) {
            scope.spawn(|| {
                pool.work();
                workers_left.fetch_sub(1, Ordering::AcqRel);
            });
        }
    });
    let Reports { failed, held_elsewhere, held_unnamed, mismatched } =
        pool.reports.into_inner().expect("workers done");
    let stopped = locked(&state.stopped).clone();
    // A held run its holder finished meanwhile is done; every other run listed is not.
    let held_undone = held_elsewhere
        .iter()
        .filter(|(i, _)| {
            !runs.binary_search_by_key(i, |r| r.index).is_ok_and(|at| runs[at].is_complete())
        })
        .count();
    let undone =
        failed.len() + failed_before.len() + mismatched.len() + stopped.len() + held_undone;
    Ok(SweepSummary {
        ran: pool.ran.into_inner(),
        skipped_complete: skipped + pool.done_meanwhile.into_inner(),
        held_elsewhere: held_elsewhere.into_iter().map(|(_, l)| l).collect(),
        held_unnamed,
        undone,
        failed_before,
        reruns,
        mismatched,
        failed,
        stopped,
        env_steps: pool.env_steps.into_inner(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

enum Claimed {
    /// Claimed, with the note on a damaged record set aside under the claim, if any.
    Yes(crate::sweep::claim::Claim, Option<String>),
    /// The holder, and whether its file names it.
    Elsewhere(String, bool),
    /// Another process finished it between planning and claiming.
    DoneMeanwhile,
    /// Another process finished it under another plan meanwhile.
    Mismatched(String),
}

/// The note for a run whose complete record is of another plan.
fn mismatched_line(run: &PlannedRun, why: &str) -> String {
    format!(
        "not overwritten (a complete record of another plan; --rerun-mismatched replaces it) {}: {why}",
        run.list_line()
    )
}

/// Claims `run`; under the claim, looks again whether it is still to do, and sets a
/// damaged record aside before the run replaces it.
fn claim_run(run: &PlannedRun, held: HeldRuns) -> Result<Claimed, String> {
    use crate::sweep::claim::{ClaimOutcome, try_claim};
    let path = run.spec.location(&run.algo).claim_path(&run.spec.out);
    let cannot_claim = |e: std::io::Error| format!("cannot claim it: {e}");
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(cannot_claim)?;
    }
    loop {
        match try_claim(&path).map_err(cannot_claim)? {
            ClaimOutcome::Claimed(c) => {
                return Ok(match run.resume_state() {
                    ResumeState::Complete => Claimed::DoneMeanwhile,
                    ResumeState::Mismatched(why) => Claimed::Mismatched(why),
                    ResumeState::DamagedRecord(_) => {
                        let json = run.json_path();
                        let moved = set_aside_damaged(&json).map_err(|e| {
                            format!("cannot set aside the damaged record {}: {e}", json.display())
                        })?;
                        let names: Vec<String> = moved
                            .iter()
                            .map(|p| p.file_name().unwrap_or_default().to_string_lossy().into())
                            .collect();
                        let line = format!(
                            "set aside the damaged record {} as {}",
                            json.display(),
                            names.join(", ")
                        );
                        Claimed::Yes(c, Some(line))
                    }
                    _ => Claimed::Yes(c, None),
                });
            }
            ClaimOutcome::HeldElsewhere { holder, named } => match held {
                HeldRuns::Skip => return Ok(Claimed::Elsewhere(holder, named)),
                HeldRuns::Wait if crate::run::stop::stop_requested() => {
                    return Ok(Claimed::Elsewhere(holder, named));
                }
                HeldRuns::Wait => std::thread::sleep(std::time::Duration::from_secs(1)),
            },
        }
    }
}
