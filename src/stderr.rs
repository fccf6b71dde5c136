//! Lines for the user on stderr that can never panic. `eprintln!` panics when stderr is
//! a pipe whose reader has gone (`mctspo sweep ... 2>&1 | head -1`), which in a sweep's
//! worker thread left the sweep hanging. Here a closed stderr is treated as the SIGPIPE
//! it stands for: the process is asked to stop as a signal asks it (runs checkpoint at
//! their next safe point, a sweep exits 128 + 13 = 141), and nothing more is written.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// SIGPIPE's number, whose exit status 141 (128 + 13) a closed pipe ends with.
pub(crate) const SIGPIPE: i32 = 13;

static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `line` and a line end to stderr; see the module notes for a closed stderr.
pub fn line(line: &str) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut err = std::io::stderr().lock();
    let written = err.write_all(line.as_bytes()).and_then(|()| err.write_all(b"\n"));
    if let Err(e) = written {
        CLOSED.store(true, Ordering::Relaxed);
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            crate::stop::request_stop(SIGPIPE);
        }
    }
}

/// Whether a write to stderr has failed (nothing is written after that).
pub fn closed() -> bool {
    CLOSED.load(Ordering::Relaxed)
}
