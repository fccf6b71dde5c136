//! The periodic rewrites of a run's files in flight, off the search's thread. Each
//! rewrite is an atomic write with an fsync (a few milliseconds on a disk, more on a
//! network file system); done inline, a hundred of them stall the search: the window
//! search's coordinator, which every leaf waits on, most of all. The writer keeps only
//! the newest snapshot (an older one that was not written yet is superseded, never
//! written after it), and a final write waits for it ([`BackgroundWriter::wait_idle`]),
//! so the last file on disk is always the final one.

use std::path::PathBuf;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// Files to write, each whole: (path, content).
pub(crate) type Snapshot = Vec<(PathBuf, Vec<u8>)>;

#[derive(Default)]
struct Slot {
    pending: Option<Snapshot>,
    writing: bool,
    stop: bool,
}

#[derive(Default)]
struct Shared {
    slot: Mutex<Slot>,
    changed: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Slot> {
        // The slot holds plain data, valid whatever a panicking holder left.
        self.slot.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A writer thread started at the first snapshot and joined on drop.
#[derive(Default)]
pub(crate) struct BackgroundWriter {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl BackgroundWriter {
    /// Queues `files` to be written atomically, replacing a snapshot not yet begun.
    /// Best effort, as the rewrites it serves: a failed write is left for the final one
    /// (written inline) to report. If no thread can be started, writes inline.
    pub(crate) fn submit(&mut self, files: Snapshot) {
        if self.thread.is_none() {
            let shared = Arc::clone(&self.shared);
            match std::thread::Builder::new()
                .name("mctspo-record-writer".into())
                .spawn(move || write_loop(&shared))
            {
                Ok(handle) => self.thread = Some(handle),
                Err(_) => return write_all(files),
            }
        }
        self.shared.lock().pending = Some(files);
        self.shared.changed.notify_all();
    }

    /// Waits until every submitted snapshot is written or superseded and none is being
    /// written: a write after this is never overtaken.
    pub(crate) fn wait_idle(&self) {
        let mut slot = self.shared.lock();
        while slot.writing || (slot.pending.is_some() && self.thread.is_some()) {
            slot = self.shared.changed.wait(slot).unwrap_or_else(|e| e.into_inner());
        }
    }
}

impl Drop for BackgroundWriter {
    fn drop(&mut self) {
        if let Some(handle) = self.thread.take() {
            self.shared.lock().stop = true;
            self.shared.changed.notify_all();
            let _ = handle.join();
        }
    }
}

fn write_loop(shared: &Shared) {
    let mut slot = shared.lock();
    loop {
        if let Some(files) = slot.pending.take() {
            slot.writing = true;
            drop(slot);
            // A panic must not end the thread with `writing` set: wait_idle would wait
            // for ever. The rewrites are best effort, so it is dropped like an error.
            let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| write_all(files)));
            slot = shared.lock();
            slot.writing = false;
            shared.changed.notify_all();
        } else if slot.stop {
            return;
        } else {
            slot = shared.changed.wait(slot).unwrap_or_else(|e| e.into_inner());
        }
    }
}

fn write_all(files: Snapshot) {
    for (path, bytes) in files {
        let _ = crate::atomic_write::write_bytes_atomically(&path, &bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_newest_snapshot_is_what_stays_once_idle() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("curve.csv");
        let mut writer = BackgroundWriter::default();
        for i in 0..200 {
            writer.submit(vec![(path.clone(), format!("row {i}\n").into_bytes())]);
        }
        writer.wait_idle();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "row 199\n");
        // An inline write after wait_idle is the last word: nothing queued lands after it.
        crate::atomic_write::write_bytes_atomically(&path, b"final\n").unwrap();
        drop(writer);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "final\n");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary left behind");
    }

    #[test]
    fn a_writer_never_used_starts_no_thread_and_never_waits() {
        let writer = BackgroundWriter::default();
        writer.wait_idle();
        assert!(writer.thread.is_none());
    }
}
