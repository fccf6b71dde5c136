//! How a run uses its checkpoint file ([`super::checkpoint_file`]), for the driver
//! ([`super::driver::drive`]): the recorder starts fresh or from the saved counts, and the
//! search reaches [`safe_point`] between two of its steps.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::RunError;
use super::checkpoint_file::Checkpointer;
use crate::run::recorder::{Progress, Recorder, RecorderState, RunInfo};
use crate::stop::stop_signal;

/// An algorithm's saved state: its own part and the recorder's.
pub(crate) trait Resumable: Serialize + DeserializeOwned {
    fn recorder(&self) -> &RecorderState;
}

/// Starts the run's recorder: from the checkpoint's counts and curve when `ck` holds a
/// usable checkpoint (saying so in one line, `resumed <record> from checkpoint at
/// env_steps=<n>`), else from zero. Returns the saved state to go on from. A checkpoint
/// is usable only if its decoded state passes `check` (every index in range, every
/// invariant the search relies on): a damaged payload whose checksum was recomputed
/// gives the usual one-line warning and a start from zero, never a panic later.
pub(crate) fn start_recorder<'p, S: Resumable>(
    out: &Path,
    info: RunInfo,
    progress: &'p dyn Progress,
    ck: &Checkpointer,
    check: &dyn Fn(&S) -> Result<(), String>,
) -> Result<(Recorder<'p>, Option<S>), RunError> {
    let saved = ck.load::<S>(progress).and_then(|saved| {
        let fits = saved.recorder().check_restored(info.setup.budget).and_then(|()| check(&saved));
        match fits {
            Ok(()) => Some(saved),
            Err(why) => {
                progress.on_note(&format!(
                    "warning: checkpoint {} not used: its state does not fit this run ({why}); \
                     starting from zero",
                    ck.path().display()
                ));
                None
            }
        }
    });
    match saved {
        Some(saved) => {
            let rec = Recorder::resume(out, info, progress, saved.recorder())?;
            progress.on_note(&format!(
                "resumed {} from checkpoint at env_steps={}",
                rec.json_path().display(),
                rec.env_steps()
            ));
            Ok((rec, Some(saved)))
        }
        None => Ok((Recorder::start(out, info, progress)?, None)),
    }
}

/// Called between two steps of a search, where `state()` is everything the rest of the
/// run depends on: writes the checkpoint when it is due, and after a stop request
/// (SIGTERM, SIGINT) ends the run with [`RunError::Stopped`], its checkpoint written
/// first when checkpoints are on.
pub(crate) fn safe_point<S: Serialize>(
    ck: &mut Checkpointer,
    record: &Path,
    state: impl FnOnce() -> S,
) -> Result<(), RunError> {
    let stop = stop_signal();
    if ck.due() {
        ck.save(&state())?;
    }
    match stop {
        Some(signal) => Err(RunError::Stopped {
            signal,
            record: record.to_path_buf(),
            checkpoint: ck.enabled().then(|| ck.path().to_path_buf()),
        }),
        None => Ok(()),
    }
}
