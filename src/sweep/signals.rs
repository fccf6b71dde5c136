//! What SIGINT and SIGTERM do to a `run` or a sweep of this process, for the command line
//! and any other front end that wants the same (docs/design.md §5, Checkpoints).

use std::sync::Arc;
use std::sync::atomic::Ordering;

use super::SweepState;
use crate::run::stop::{request_stop, signal_name};

/// The exit status of a process a signal stopped: 128 + its number, as a shell reports a
/// process the signal killed.
pub fn signal_exit_code(signal: i32) -> u8 {
    128 + signal.clamp(1, 127) as u8
}

/// Installs the handlers. On the first SIGINT or SIGTERM every run of the process writes
/// its checkpoint at its next safe point and stops (`request_stop`); a sweep starts no
/// more runs, says how far it got, and exits with 128 + the signal's number (the caller
/// does, from [`super::outcome::conclude`]). A second signal exits at once: a sweep's runs
/// in flight (`state`) give up their claims, so a resume reruns them from their last
/// checkpoint (their records say `running`, with the curve so far).
pub fn stop_on_signals(state: Option<Arc<SweepState>>) -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::spawn(move || {
        let mut signals = signals.forever();
        if let Some(sig) = signals.next() {
            request_stop(sig);
        }
        if let Some(sig) = signals.next() {
            crate::stderr::line(&second_signal(sig, state.as_deref()));
            std::process::exit(signal_exit_code(sig).into());
        }
    });
    Ok(())
}

/// What a second signal does before the process exits: frees the claims of the runs in
/// flight and says what a resume reruns.
fn second_signal(sig: i32, state: Option<&SweepState>) -> String {
    let name = signal_name(sig);
    let Some(state) = state else {
        return format!("run: stopped by {name} (twice), without a checkpoint");
    };
    let finished = state.finished.load(Ordering::Relaxed);
    let in_flight = state.in_flight.lock().map(|v| v.clone()).unwrap_or_default();
    let left = state.left_running();
    let rerun = if left.is_empty() { "none".to_string() } else { left.join(",") };
    // The runs in flight are given up: free them for the resume at once.
    for (_, claim) in &in_flight {
        let _ = std::fs::remove_file(claim);
    }
    format!(
        "sweep: stopped by {name} (twice): {finished} run(s) finished; in flight, rerun on resume: {rerun}"
    )
}
