//! The stop request of this process: SIGTERM, SIGINT or a closed stderr asks every run to
//! checkpoint at its next safe point and stop, and a sweep to start nothing new
//! (docs/design.md §5). One flag, set from a signal handler and read at safe points.

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal that asked this process to stop; 0 while none has.
static STOP: AtomicI32 = AtomicI32::new(0);

/// Asks every run of this process to checkpoint at its next safe point and stop (what
/// SIGTERM and SIGINT do); `signal` is the one received.
pub(crate) fn request_stop(signal: i32) {
    STOP.store(signal.max(1), Ordering::SeqCst);
}

/// Withdraws the stop request, so a process that goes on after a stopped run (a Python
/// session that caught KeyboardInterrupt) can start the next one.
pub(crate) fn clear_stop_request() {
    STOP.store(0, Ordering::SeqCst);
}

/// Whether `request_stop` was called.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst) != 0
}

/// The signal passed to `request_stop`, if any.
pub fn stop_signal() -> Option<i32> {
    let s = STOP.load(Ordering::SeqCst);
    (s != 0).then_some(s)
}

/// `SIGINT` or `SIGTERM` (the signals a run stops on), else `signal N`.
pub(crate) fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}
