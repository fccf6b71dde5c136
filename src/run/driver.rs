//! The run skeleton every algorithm shares: [`drive`] starts the recorder (fresh or from
//! the checkpoint), hands the search its recorder and safe points, and finishes the curve
//! and record with the search's outcome. An algorithm runs under it through the
//! algorithms' `run_algorithm`, beside their registry (docs/extending.md "The run contract").

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::RunError;
use super::checkpoint_file::Checkpointer;
use super::outcome::Outcome;
use super::recorder::{Progress, Recorder, RecorderState, RunInfo, RunSummary};
use super::safe_point::{Resumable, safe_point, start_recorder};

#[derive(Serialize, Deserialize)]
#[serde(bound(serialize = "S: Serialize", deserialize = "S: DeserializeOwned"))]
pub(crate) struct SavedRun<S> {
    pub(crate) recorder: RecorderState,
    pub(crate) algorithm: S,
}

impl<S: Serialize + DeserializeOwned> Resumable for SavedRun<S> {
    fn recorder(&self) -> &RecorderState {
        &self.recorder
    }
}

/// The places a search may be checkpointed or stopped.
pub struct SafePoints {
    checkpoints: Checkpointer,
    record: PathBuf,
}

impl SafePoints {
    /// Called between two steps of a search, where `state()` is everything the rest of
    /// the run reads besides the recorder: writes the checkpoint when it is due, and
    /// after SIGTERM or SIGINT ends the search with [`RunError::Stopped`].
    pub(crate) fn reach<S: Serialize>(
        &mut self,
        recorder: &Recorder<'_>,
        state: impl FnOnce() -> S,
    ) -> Result<(), RunError> {
        safe_point(&mut self.checkpoints, &self.record, || SavedRun {
            recorder: recorder.state(),
            algorithm: state(),
        })
    }
}

/// What a search works with: the recorder every episode goes through, and its safe
/// points. Separate fields, so a search can lend the recorder out and still reach a
/// safe point.
pub struct Run<'p> {
    pub(crate) recorder: Recorder<'p>,
    pub(crate) points: SafePoints,
}

/// Runs `search` from a fresh recorder, or from the checkpoint `checkpoints` holds,
/// to the end: the final curve and record with the outcome's best policy and `extra`
/// (after `extra_first`, keys an algorithm's caller adds), then the checkpoint removed.
pub(crate) fn drive<S, F>(
    info: RunInfo,
    out: &Path,
    checkpoints: Checkpointer,
    progress: &dyn Progress,
    extra_first: Map<String, Value>,
    check: &dyn Fn(&S) -> Result<(), String>,
    search: F,
) -> Result<RunSummary, RunError>
where
    S: Serialize + DeserializeOwned,
    F: FnOnce(&mut Run<'_>, Option<S>) -> Result<Outcome, RunError>,
{
    let check_saved = |s: &SavedRun<S>| check(&s.algorithm);
    let (recorder, saved) =
        start_recorder::<SavedRun<S>>(out, info, progress, &checkpoints, &check_saved)?;
    let record = recorder.json_path().to_path_buf();
    let mut run = Run { recorder, points: SafePoints { checkpoints, record } };
    let outcome = search(&mut run, saved.map(|s| s.algorithm))?;
    let Run { recorder, points } = run;
    let mut extra = extra_first;
    extra.extend(outcome.extra);
    let finished = recorder.finish(outcome.best_policy, extra);
    points.checkpoints.remove();
    Ok(finished?)
}
