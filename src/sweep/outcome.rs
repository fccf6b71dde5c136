//! Which runs of a plan a process runs (`--only`, `--shard`), and what a finished sweep
//! says and exits with (docs/design.md §6).

use super::{PlannedRun, SweepError, SweepSummary, parse_shard};
use crate::run::stop::signal_name;

/// `--only I` and `--shard I/N`: the part of a plan this process runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Subset {
    pub(crate) only: Option<usize>,
    pub(crate) shard: Option<(usize, usize)>,
}

impl Subset {
    /// Checks `--only` against a plan of `runs` runs and against `--shard` (`I/N`).
    pub fn new(only: Option<usize>, shard: Option<&str>, runs: usize) -> Result<Self, SweepError> {
        let shard = shard.map(parse_shard).transpose()?;
        if let Some(i) = only {
            if i >= runs {
                return Err(SweepError::Bad(format!(
                    "--only {i}: the sweep has runs 0..{}",
                    runs.saturating_sub(1)
                )));
            }
            if let Some((k, n)) = shard
                && i % n != k
            {
                return Err(SweepError::Bad(format!(
                    "--only {i} is not in --shard {k}/{n}: the two select no run together"
                )));
            }
        }
        Ok(Subset { only, shard })
    }

    /// The runs of the subset, in plan order.
    pub fn select(&self, mut runs: Vec<PlannedRun>) -> Vec<PlannedRun> {
        if let Some(i) = self.only {
            runs = vec![runs.swap_remove(i)];
        }
        if let Some((i, n)) = self.shard {
            runs.retain(|r| r.index % n == i);
        }
        runs
    }

    /// How the subset treats a run another process holds: `--only` waits for it (its
    /// exit status must say whether the run is done), a whole sweep or shard skips it.
    pub fn held_runs(&self) -> super::HeldRuns {
        if self.only.is_some() { super::HeldRuns::Wait } else { super::HeldRuns::Skip }
    }
}

/// What a finished sweep prints and its exit status.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Conclusion {
    /// The `sweep ran=...` line on stdout (none when a signal stopped the sweep).
    pub line: Option<String>,
    /// Lines for stderr, after it.
    pub notes: Vec<String>,
    /// 0 done; 1 a run failed (now or before) or was left undone under a claim that names
    /// no holder; 2 complete runs of another plan kept; 128 + N stopped by signal N.
    pub code: u8,
}

/// The conclusion of a sweep that ended with `summary`, `stop_signal` the signal that
/// stopped it (if any), `checkpoints` whether its runs write checkpoints.
pub fn conclude(summary: &SweepSummary, stop_signal: Option<i32>, checkpoints: bool) -> Conclusion {
    if let Some(signal) = stop_signal {
        let finished = summary.ran - summary.stopped.len();
        let rerun = if summary.stopped.is_empty() {
            "none".to_string()
        } else {
            let indices: Vec<&str> =
                summary.stopped.iter().map(|l| l.split(' ').next().unwrap_or("?")).collect();
            indices.join(",")
        };
        let how = if checkpoints && !summary.stopped.is_empty() {
            " (from their checkpoints)"
        } else {
            ""
        };
        return Conclusion {
            line: None,
            notes: vec![format!(
                "sweep: stopped by {}: {finished} run(s) finished; in flight, rerun on resume: {rerun}{how}",
                signal_name(signal)
            )],
            code: super::signals::signal_exit_code(signal),
        };
    }
    let line = format!(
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
    );
    let failed = summary.failed.len() + summary.failed_before.len();
    let (notes, code) = if failed == 0 && !summary.mismatched.is_empty() {
        // Listed one per line as the sweep went (as notes); the grid is not what was
        // asked for.
        let note = format!(
            "error: {} complete run(s) of another plan were not overwritten (--rerun-mismatched \
             replaces them)",
            summary.mismatched.len()
        );
        (vec![note], 2)
    } else if failed == 0 && !summary.held_unnamed.is_empty() {
        // Listed one per line as the sweep went (as notes). A live holder finishes what it
        // holds; these runs may have none, and the grid is not whole.
        let note = format!(
            "error: {} planned run(s) left undone: their claim or takeover lock names no \
             holder (a crash between creating and writing it), so nobody may be running them; \
             such a file is abandoned once {}s old, and the sweep run again then runs them",
            summary.held_unnamed.len(),
            super::claim::STALE_AFTER.as_secs()
        );
        (vec![note], 1)
    } else if failed == 0 {
        (vec![], 0)
    } else {
        // A grid with a failed run is not whole: Slurm's afterok report must not run.
        let all: Vec<&str> =
            summary.failed.iter().chain(&summary.failed_before).map(|s| s.as_str()).collect();
        (vec![format!("error: {failed} run(s) failed: {}", all.join("; "))], 1)
    };
    Conclusion { line: Some(line), notes, code }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_and_shard_are_checked_together() {
        assert!(Subset::new(Some(4), None, 4).is_err());
        assert!(Subset::new(Some(3), Some("0/2"), 4).is_err());
        assert_eq!(
            Subset::new(Some(3), Some("1/2"), 4).unwrap(),
            Subset { only: Some(3), shard: Some((1, 2)) }
        );
    }

    #[test]
    fn a_sweep_exits_by_what_it_left() {
        let mut s = SweepSummary { ran: 2, ..Default::default() };
        assert_eq!(conclude(&s, None, true).code, 0);
        s.mismatched.push("3 env=acrobot".into());
        assert_eq!(conclude(&s, None, true).code, 2);
        s.mismatched.clear();
        s.held_unnamed.push("2 env=acrobot".into());
        assert_eq!(conclude(&s, None, true).code, 1);
        s.failed.push("1 env=acrobot: boom".into());
        let c = conclude(&s, None, true);
        assert_eq!((c.code, c.notes.len()), (1, 1));
        assert!(c.line.unwrap().starts_with("sweep ran=2 skipped_complete=0 failed=1 "));
        s.stopped.push("0 env=acrobot".into());
        let c = conclude(&s, Some(15), true);
        assert_eq!(c.code, 143);
        assert_eq!(c.line, None);
        assert!(c.notes[0].ends_with("rerun on resume: 0 (from their checkpoints)"), "{c:?}");
    }
}
