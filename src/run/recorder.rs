//! The step budget and the learning-curve recorder (docs/design.md §2 "Counting", §3).
//!
//! Every env step an algorithm takes reaches the recorder as part of an episode
//! (`Recorder::episode`); the recorder counts them, tracks the best episode return, and
//! keeps the curve rows: one at each new best, one at least every 1% of the budget, and a
//! final one. The budget is a cap checked between episodes (`Recorder::exhausted`): the
//! episode in progress finishes and is counted.
//!
//! Files: `trial-<k>.json` and `trial-<k>.csv` under `<out>/<env>/<algo>-<config>/`, both
//! written atomically (temporary file, then rename) at the start with status `running`
//! and again at the end with status `complete`, so a killed run never looks complete.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use thiserror::Error;

use super::background_writer::BackgroundWriter;

pub(crate) use crate::rollout::Cut;
pub use crate::run::record::{
    BestPolicy, Count, Identity, RunLocation, RunRecord, RunSetup, Status,
};

/// Why the recorder could not write a run's files, or refuses to call the run complete.
#[derive(Debug, Error)]
pub enum RecordWriteError {
    /// A run file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A step budget of zero.
    #[error("the step budget must be at least 1 env step, got {0}")]
    ZeroBudget(u64),
    #[error(
        "every one of the run's {episodes} episodes was cut short by the physics engine \
         (diverged or warned); the run is recorded as failed in {}",
        path.display()
    )]
    /// Every episode was cut short by the physics engine; the run is recorded as failed.
    AllEpisodesCut {
        /// Episodes that ran.
        episodes: u64,
        /// The file concerned.
        path: PathBuf,
    },
}

/// Notified as a run progresses (a progress bar, a sweep's overall counter).
pub trait Progress: Sync {
    /// After each episode: charged steps so far, the budget and the best return.
    fn on_episode(&self, _env_steps: u64, _budget: u64, _best_return: f64) {}
    /// A line for the user (a refused checkpoint, a warning).
    fn on_message(&self, _message: &str) {}
    /// A line the user must see (a resumed run, a checkpoint not used): stderr.
    fn on_note(&self, line: &str) {
        crate::stderr::line(line);
    }
}

/// A progress sink that ignores everything but notes.
pub struct NoProgress;
impl Progress for NoProgress {}

/// Who a run is: everything the JSON record states besides the results.
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// What the run was asked to do.
    pub setup: RunSetup,
    /// The algorithm's noise source and forward kernel.
    pub identity: Identity,
    /// How episodes are charged against the budget.
    pub count: Count,
    /// What one episode is charged, whatever its length (`--count nominal` for MCTSPO
    /// and Deep GA: the horizon); `None` charges the steps that ran.
    pub charge_per_episode: Option<u64>,
}

impl RunInfo {
    pub(crate) fn location(&self) -> RunLocation {
        self.setup.location()
    }
}

/// One row of the learning curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveRow {
    pub(crate) env_steps: u64,
    pub(crate) episodes: u64,
    pub(crate) best_return: f64,
    pub(crate) wall_s: f64,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Charged env steps (the budget's unit).
    pub env_steps: u64,
    /// The env.step calls that ran.
    pub real_env_steps: u64,
    /// Episodes that ran.
    pub episodes: u64,
    /// The best episode's return.
    pub best_return: f64,
    /// Search time in seconds (setup excluded).
    pub wall_s: f64,
    /// Episodes whose observations went non-finite and were reset.
    pub nan_resets: u64,
    /// The record's path.
    pub json_path: PathBuf,
}

pub(crate) use super::record::CSV_HEADER;

/// How often a run in flight rewrites its files with the curve so far, at the latest
/// (besides every 1% of the budget), so its progress can be watched from them.
pub(crate) const REFRESH_EVERY: Duration = Duration::from_secs(30);

/// A run's bookkeeping: counts every episode against the budget, keeps the best return and writes the record and the curve.
pub struct Recorder<'p> {
    info: RunInfo,
    json_path: PathBuf,
    csv_path: PathBuf,
    /// The counts and curve a checkpoint saves; its `wall_s` is the search seconds of
    /// the runs this one resumes (0 for a fresh run), the clock below adds this run's.
    counts: RecorderState,
    /// The engine cut the episode about to be counted ([`Recorder::note_cut`]).
    cut_pending: bool,
    periodic_every: u64,
    started: Option<Instant>,
    last_refresh: Instant,
    /// The periodic rewrites, off the search's thread.
    writer: BackgroundWriter,
    progress: &'p dyn Progress,
}

/// Everything the recorder has counted, as a checkpoint saves it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct RecorderState {
    /// Charged against the budget.
    pub(crate) env_steps: u64,
    pub(crate) real_env_steps: u64,
    pub(crate) episodes: u64,
    pub(crate) best_return: f64,
    /// The best episode ended on the task's goal.
    pub(crate) best_reached_goal: bool,
    /// Charged env steps when the first goal episode was counted.
    pub(crate) first_goal_env_steps: Option<u64>,
    pub(crate) nan_resets: u64,
    pub(crate) engine_warnings: u64,
    pub(crate) rows: Vec<CurveRow>,
    /// The next env-step count at which a periodic row is due (every 1% of the budget).
    pub(crate) next_periodic: u64,
    /// Search seconds so far: the resumed clock starts there.
    pub(crate) wall_s: f64,
}

impl RecorderState {
    /// Whether saved counts can go on under `budget`: the curve's steps and bests never
    /// go back, and it ends at or before the counts.
    pub(crate) fn check_restored(&self, budget: u64) -> Result<(), String> {
        if self.real_env_steps > 0 && self.episodes == 0 {
            return Err("env steps without an episode".into());
        }
        if self.env_steps > budget.saturating_mul(2).saturating_add(1 << 40) {
            return Err(format!("{} env steps under a budget of {budget}", self.env_steps));
        }
        let mut prev: Option<&CurveRow> = None;
        for r in &self.rows {
            if r.env_steps > self.env_steps || r.episodes > self.episodes {
                return Err("a curve row beyond the counts".into());
            }
            if let Some(p) = prev
                && (r.env_steps < p.env_steps || r.best_return < p.best_return)
            {
                return Err("a curve row that goes back".into());
            }
            prev = Some(r);
        }
        if prev.is_some_and(|p| p.best_return > self.best_return) {
            return Err("a curve above the best return".into());
        }
        Ok(())
    }
}

impl<'p> Recorder<'p> {
    /// Creates the run directory and writes the `running` record and an empty curve.
    pub fn start(
        out: &Path,
        info: RunInfo,
        progress: &'p dyn Progress,
    ) -> Result<Self, RecordWriteError> {
        if info.setup.budget == 0 {
            return Err(RecordWriteError::ZeroBudget(0));
        }
        let location = info.location();
        let dir = location.dir(out);
        fs::create_dir_all(&dir)
            .map_err(|source| RecordWriteError::Io { path: dir.clone(), source })?;
        // The run's writer holds its claim: temporaries a killed writer left are garbage.
        for path in [
            location.json_path(out),
            location.csv_path(out),
            location.params_path(out),
            location.checkpoint_path(out),
        ] {
            crate::atomic_write::remove_stale_tmps(&path);
        }
        let periodic_every = info.setup.budget.div_ceil(100).max(1);
        let rec = Recorder {
            json_path: location.json_path(out),
            csv_path: location.csv_path(out),
            info,
            counts: RecorderState {
                env_steps: 0,
                real_env_steps: 0,
                episodes: 0,
                best_return: f64::NEG_INFINITY,
                best_reached_goal: false,
                first_goal_env_steps: None,
                nan_resets: 0,
                engine_warnings: 0,
                rows: Vec::new(),
                next_periodic: periodic_every,
                wall_s: 0.0,
            },
            cut_pending: false,
            periodic_every,
            started: None,
            last_refresh: Instant::now(),
            writer: BackgroundWriter::default(),
            progress,
        };
        rec.write_csv()?;
        rec.write_json(Status::Running, None, &Map::new())?;
        Ok(rec)
    }

    /// As [`Recorder::start`], going on from a checkpoint's counts and curve: the
    /// `running` files are rewritten with the saved rows, and the search clock goes on
    /// from the saved seconds.
    pub(crate) fn resume(
        out: &Path,
        info: RunInfo,
        progress: &'p dyn Progress,
        saved: &RecorderState,
    ) -> Result<Self, RecordWriteError> {
        let mut rec = Recorder::start(out, info, progress)?;
        rec.counts = saved.clone();
        rec.refresh();
        Ok(rec)
    }

    /// The counts and curve so far, for a checkpoint.
    pub(crate) fn state(&self) -> RecorderState {
        RecorderState { wall_s: self.wall_s(), ..self.counts.clone() }
    }

    /// Starts the search clock (`wall_s` covers the search loop only). Called by the
    /// algorithm right before its first env step; otherwise the first episode starts it.
    pub(crate) fn mark_search_start(&mut self) {
        if self.started.is_none() {
            self.started = Some(Instant::now());
        }
    }

    fn wall_s(&self) -> f64 {
        self.counts.wall_s + self.started.map_or(0.0, |t| t.elapsed().as_secs_f64())
    }

    /// What an episode of `steps` env steps is charged.
    pub(crate) fn charge(&self, steps: u64) -> u64 {
        self.info.charge_per_episode.unwrap_or(steps)
    }

    /// Counts one finished episode of `steps` env steps with return `ret`, which ended on
    /// the task's goal if `reached_goal`. Returns true when it is a new best (strictly
    /// greater), so the caller can keep that policy. Every 1% of the budget (or
    /// [`REFRESH_EVERY`]) the files are rewritten with the curve so far; a failed rewrite
    /// is left for the final write to report.
    pub(crate) fn episode(&mut self, steps: u64, ret: f64, reached_goal: bool) -> bool {
        self.mark_search_start();
        self.counts.env_steps += self.charge(steps);
        self.counts.real_env_steps += steps;
        self.counts.episodes += 1;
        // An episode the engine cut short is charged but never a result: its return is
        // the score of a fall, not of anything the policy did, so it ranks below every
        // episode that ran to its end (a run of cut episodes alone ends `failed`).
        let cut = std::mem::take(&mut self.cut_pending);
        let reached_goal = reached_goal && !cut;
        if reached_goal && self.counts.first_goal_env_steps.is_none() {
            // Charged steps including this episode's: the cost of finding the goal.
            self.counts.first_goal_env_steps = Some(self.counts.env_steps);
        }
        let new_best = !cut && ret > self.counts.best_return;
        if new_best {
            self.counts.best_return = ret;
            self.counts.best_reached_goal = reached_goal;
        }
        let periodic = self.counts.env_steps >= self.counts.next_periodic;
        if periodic {
            let k = self.counts.env_steps / self.periodic_every;
            self.counts.next_periodic = (k + 1) * self.periodic_every;
        }
        if new_best || periodic {
            self.push_row();
        }
        if periodic || self.last_refresh.elapsed() >= REFRESH_EVERY {
            self.refresh();
        }
        self.progress.on_episode(self.counts.env_steps, self.budget(), self.counts.best_return);
        new_best
    }

    /// Counts an episode the caller gave up before the task ended it or the horizon came
    /// (a Python method that reset mid-episode): its steps are charged as any episode's,
    /// but a prefix of an episode is not an episode's return, so it never sets a best.
    pub(crate) fn abandoned_episode(&mut self, steps: u64) {
        self.cut_pending = false;
        self.mark_search_start();
        self.counts.env_steps += self.charge(steps);
        self.counts.real_env_steps += steps;
        self.counts.episodes += 1;
        let periodic = self.counts.env_steps >= self.counts.next_periodic;
        if periodic {
            let k = self.counts.env_steps / self.periodic_every;
            self.counts.next_periodic = (k + 1) * self.periodic_every;
            self.push_row();
            self.refresh();
        }
        self.progress.on_episode(self.counts.env_steps, self.budget(), self.counts.best_return);
    }

    /// Ends the run as `failed` with `message` (what the method raised): the curve so far
    /// and a record that states no result, so no sweep or table takes it for a result.
    pub(crate) fn fail(mut self, message: &str) -> Result<(), RecordWriteError> {
        self.push_row();
        self.write_csv()?;
        let mut record = self.record(Status::Failed, None, &Map::new());
        record.error = Some(message.to_string());
        self.writer.wait_idle();
        write_atomic(&self.json_path, record.to_json_pretty().as_bytes())
    }

    /// Rewrites the `running` files with the curve so far, on the background writer.
    fn refresh(&mut self) {
        self.last_refresh = Instant::now();
        let mut snapshot = self.counts.rows.clone();
        snapshot.push(self.current_row());
        // Best effort: a full disk shows up at the final write, which does fail the run.
        let csv = self.csv_text(&snapshot).into_bytes();
        let json = self.record(Status::Running, None, &Map::new()).to_json_pretty().into_bytes();
        self.writer.submit(vec![(self.csv_path.clone(), csv), (self.json_path.clone(), json)]);
    }

    /// Counts an episode the physics engine cut short, by why; call it right before that
    /// episode's [`Recorder::episode`].
    pub(crate) fn note_cut(&mut self, cut: Cut) {
        self.cut_pending = true;
        match cut {
            Cut::Diverged => self.counts.nan_resets += 1,
            Cut::Warning => self.counts.engine_warnings += 1,
        }
    }

    fn current_row(&self) -> CurveRow {
        CurveRow {
            env_steps: self.counts.env_steps,
            episodes: self.counts.episodes,
            best_return: self.counts.best_return,
            wall_s: self.wall_s(),
        }
    }

    fn push_row(&mut self) {
        let row = self.current_row();
        self.counts.rows.push(row);
    }

    /// Charged env steps so far.
    pub fn env_steps(&self) -> u64 {
        self.counts.env_steps
    }
    /// The env.step calls that ran (beside the charged count).
    pub fn real_env_steps(&self) -> u64 {
        self.counts.real_env_steps
    }
    /// Episodes counted so far.
    pub fn episodes(&self) -> u64 {
        self.counts.episodes
    }
    pub(crate) fn best_return(&self) -> f64 {
        self.counts.best_return
    }
    pub(crate) fn budget(&self) -> u64 {
        self.info.setup.budget
    }
    /// Charged steps left before the cap.
    pub(crate) fn remaining(&self) -> u64 {
        self.info.setup.budget.saturating_sub(self.counts.env_steps)
    }
    /// The cap, checked between episodes.
    pub(crate) fn exhausted(&self) -> bool {
        self.counts.env_steps >= self.info.setup.budget
    }
    pub(crate) fn info(&self) -> &RunInfo {
        &self.info
    }
    /// The learning-curve rows so far.
    pub fn rows(&self) -> &[CurveRow] {
        &self.counts.rows
    }
    pub(crate) fn progress(&self) -> &'p dyn Progress {
        self.progress
    }
    pub(crate) fn json_path(&self) -> &Path {
        &self.json_path
    }

    /// Writes the final row, the curve and the `complete` record. `best_policy` is what
    /// `replay` needs; `extra` adds algorithm-specific keys (tree size, failed line
    /// searches, ...). A run whose every episode the engine cut short has no result worth
    /// a table cell: it is recorded as `failed` and returns an error.
    pub(crate) fn finish(
        mut self,
        best_policy: Option<BestPolicy>,
        extra: Map<String, Value>,
    ) -> Result<RunSummary, RecordWriteError> {
        // The final row, unless the last episode already wrote one at these counts: then
        // that row takes the final wall time, so (run, env_steps) stays unique.
        let last_counts = self.counts.rows.last().map(|r| (r.env_steps, r.episodes));
        if last_counts == Some((self.counts.env_steps, self.counts.episodes)) {
            self.counts.rows.pop();
        }
        self.push_row();
        self.write_csv()?;
        if self.counts.episodes > 0
            && self.counts.nan_resets + self.counts.engine_warnings >= self.counts.episodes
        {
            self.write_json(Status::Failed, None, &extra)?;
            return Err(RecordWriteError::AllEpisodesCut {
                episodes: self.counts.episodes,
                path: self.json_path.clone(),
            });
        }
        self.write_json(Status::Complete, best_policy, &extra)?;
        Ok(RunSummary {
            env_steps: self.counts.env_steps,
            real_env_steps: self.counts.real_env_steps,
            episodes: self.counts.episodes,
            best_return: self.counts.best_return,
            wall_s: self.counts.rows.last().map_or(0.0, |r| r.wall_s),
            nan_resets: self.counts.nan_resets,
            json_path: self.json_path.clone(),
        })
    }

    fn csv_text(&self, rows: &[CurveRow]) -> String {
        let mut s = String::with_capacity(64 * (rows.len() + 1));
        s.push_str(CSV_HEADER);
        s.push('\n');
        for r in rows {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                self.info.setup.env,
                self.info.setup.algo,
                self.info.setup.config_label,
                self.info.setup.trial,
                r.env_steps,
                r.episodes,
                r.best_return,
                r.wall_s
            ));
        }
        s
    }

    /// Written inline, after any rewrite still in flight, so this is the file that stays.
    fn write_csv(&self) -> Result<(), RecordWriteError> {
        self.writer.wait_idle();
        write_atomic(&self.csv_path, self.csv_text(&self.counts.rows).as_bytes())
    }

    /// The record as it stands.
    pub(crate) fn record(
        &self,
        status: Status,
        best_policy: Option<BestPolicy>,
        extra: &Map<String, Value>,
    ) -> RunRecord {
        let i = &self.info;
        RunRecord {
            setup: i.setup.clone(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: option_env!("MCTSPO_GIT_COMMIT").unwrap_or("unknown").to_string(),
            status,
            count: i.count,
            env_steps: self.counts.env_steps,
            real_env_steps: Some(self.counts.real_env_steps),
            episodes: self.counts.episodes,
            wall_s: self.counts.rows.last().map_or(0.0, |r| r.wall_s),
            // A failed run states no result: nothing it found is a return of the task.
            best_return: (status != Status::Failed && self.counts.best_return.is_finite())
                .then_some(self.counts.best_return),
            best_reached_goal: Some(self.counts.best_reached_goal),
            first_goal_env_steps: self.counts.first_goal_env_steps,
            nan_resets: self.counts.nan_resets,
            engine_warnings: self.counts.engine_warnings,
            identity: i.identity.clone(),
            best_policy,
            error: None,
            extra: extra.clone(),
        }
    }

    fn write_json(
        &self,
        status: Status,
        best_policy: Option<BestPolicy>,
        extra: &Map<String, Value>,
    ) -> Result<(), RecordWriteError> {
        let text = self.record(status, best_policy, extra).to_json_pretty();
        self.writer.wait_idle();
        write_atomic(&self.json_path, text.as_bytes())
    }
}

/// Writes `bytes` to `path` through a temporary unique to this writer
/// (`<path>.<pid>-<n>.tmp`, [`crate::atomic_write`]) and a rename, so readers never see a
/// half-written file. A writer killed mid-write leaves its temporary, which the run's
/// next start removes under its claim.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RecordWriteError> {
    crate::atomic_write::write_bytes_atomically(path, bytes)
        .map_err(|source| RecordWriteError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concurrent_atomic_writes_of_one_file_never_mix() {
        // Many writers of the same path (as Slurm array tasks writing one plan file):
        // every write succeeds, the file ends as one writer's whole content, and no
        // temporary file is left behind.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plan.txt");
        let contents: Vec<String> =
            (0..8).map(|i| format!("{i}\n").repeat(20_000 + 1000 * i)).collect();
        std::thread::scope(|s| {
            for c in &contents {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..20 {
                        write_atomic(path, c.as_bytes()).unwrap();
                    }
                });
            }
        });
        let text = fs::read_to_string(&path).unwrap();
        assert!(contents.contains(&text));
        let names: Vec<_> =
            fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("plan.txt")]);
    }

    fn info(budget: u64) -> RunInfo {
        RunInfo {
            setup: RunSetup {
                env: "acrobot".into(),
                algo: "mctspo".into(),
                config_label: "k0.5_a0.5_c1.414".into(),
                config: Map::new(),
                trial: 3,
                seed: 3,
                budget,
                threads: 1,
            },
            identity: Identity {
                noise: serde_json::json!("test"),
                forward_kernel: "scalar".into(),
            },
            count: Count::Real,
            charge_per_episode: None,
        }
    }

    fn status(path: &Path) -> String {
        RunRecord::read(path).unwrap().status.name().to_string()
    }

    #[test]
    fn a_run_killed_midway_stays_running() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = Recorder::start(dir.path(), info(1000), &NoProgress).unwrap();
        r.episode(100, -0.1, false);
        let json = r.json_path().to_path_buf();
        assert_eq!(status(&json), "running");
        // Dropping the recorder without `finish` models a killed process.
        drop(r);
        assert_eq!(status(&json), "running");
        // The files were refreshed at the 1% mark with the curve so far.
        let csv = fs::read_to_string(info(1000).location().csv_path(dir.path())).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], CSV_HEADER);
        assert!(lines.last().unwrap().starts_with("acrobot,mctspo,k0.5_a0.5_c1.414,3,100,1,-0.1,"));
        let rec = RunRecord::read(&json).unwrap();
        assert_eq!((rec.env_steps, rec.episodes, rec.best_return), (100, 1, Some(-0.1)));
        assert!(!dir.path().join("acrobot/mctspo-k0.5_a0.5_c1.414/trial-3.json.tmp").exists());
    }

    #[test]
    fn rows_at_new_bests_every_percent_and_the_end() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = Recorder::start(dir.path(), info(1000), &NoProgress).unwrap();
        // 10-step episodes: a periodic row is due every 10 steps (1% of 1000).
        assert!(r.episode(10, -1.0, false));
        assert!(!r.episode(10, -2.0, false));
        assert!(r.episode(10, 0.5, false));
        assert_eq!(r.rows().len(), 3);
        while !r.exhausted() {
            r.episode(10, -3.0, false);
        }
        assert_eq!(r.env_steps(), 1000);
        assert_eq!(r.rows().len(), 100);
        let s = r.finish(None, Map::new()).unwrap();
        assert_eq!(s.best_return, 0.5);
        assert_eq!(status(&s.json_path), "complete");
        let csv = fs::read_to_string(info(1000).location().csv_path(dir.path())).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        // The header, then 100 rows: the last episode's 1% row is the final row (it is
        // not written twice), so no two rows share their env steps.
        assert_eq!(lines.len(), 101);
        assert!(lines[3].starts_with("acrobot,mctspo,k0.5_a0.5_c1.414,3,30,3,0.5,"));
        assert!(lines[100].starts_with("acrobot,mctspo,k0.5_a0.5_c1.414,3,1000,100,0.5,"));
        let steps: Vec<&str> = lines[1..].iter().map(|l| l.split(',').nth(4).unwrap()).collect();
        let mut unique = steps.clone();
        unique.dedup();
        assert_eq!(unique, steps);
    }

    #[test]
    fn a_cut_episode_is_never_the_best() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = Recorder::start(dir.path(), info(1000), &NoProgress).unwrap();
        // A diverged episode scored as a fall (-1), then a real one that did worse.
        r.note_cut(Cut::Diverged);
        assert!(!r.episode(10, -1.0, true), "a cut episode sets no best");
        assert_eq!(r.best_return(), f64::NEG_INFINITY);
        assert!(r.episode(10, -10.2, false));
        assert_eq!(r.best_return(), -10.2);
        // Only the episode after note_cut is cut.
        assert!(r.episode(10, -5.0, false));
        let s = r.finish(None, Map::new()).unwrap();
        assert_eq!(s.best_return, -5.0);
        let rec = RunRecord::read(&s.json_path).unwrap();
        assert_eq!((rec.nan_resets, rec.first_goal_env_steps), (1, None));
    }

    #[test]
    fn the_cap_lets_the_episode_in_progress_finish() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = Recorder::start(dir.path(), info(250), &NoProgress).unwrap();
        let mut n = 0;
        while !r.exhausted() {
            r.episode(100, 0.0, false);
            n += 1;
        }
        assert_eq!(n, 3);
        assert_eq!(r.env_steps(), 300);
    }

    #[test]
    fn nominal_counting_charges_a_horizon_per_episode_and_keeps_the_real_steps() {
        let dir = tempfile::tempdir().unwrap();
        let mut nominal = info(1000);
        nominal.count = Count::Nominal;
        nominal.charge_per_episode = Some(100);
        let mut r = Recorder::start(dir.path(), nominal, &NoProgress).unwrap();
        let mut n = 0;
        while !r.exhausted() {
            // Episodes that end early, after 37 steps.
            r.episode(37, -1.0, false);
            n += 1;
        }
        assert_eq!(n, 10);
        assert_eq!((r.env_steps(), r.real_env_steps()), (1000, 370));
        let s = r.finish(None, Map::new()).unwrap();
        let rec = RunRecord::read(&s.json_path).unwrap();
        assert_eq!(
            (rec.count, rec.env_steps, rec.real_env_steps),
            (Count::Nominal, 1000, Some(370))
        );

        // Counted as it ran: the same episodes charge 37 each, and the cap lets the
        // episode in progress finish.
        let dir = tempfile::tempdir().unwrap();
        let mut r = Recorder::start(dir.path(), info(1000), &NoProgress).unwrap();
        let mut n = 0;
        while !r.exhausted() {
            r.episode(37, -1.0, false);
            n += 1;
        }
        assert_eq!(n, 28);
        assert_eq!((r.env_steps(), r.real_env_steps()), (28 * 37, 28 * 37));
    }

    #[test]
    fn zero_budget_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(
            Recorder::start(dir.path(), info(0), &NoProgress),
            Err(RecordWriteError::ZeroBudget(0))
        ));
    }
}
