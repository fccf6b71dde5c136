//! What the `bench` measurements share, from the policy's to each algorithm's: how long
//! one call takes, and the batch they time a forward pass over.

use std::time::{Duration, Instant};

/// Rows of the batched pass (one classic episode).
pub(crate) const BATCH_ROWS: usize = 100;

/// Seconds per call of `f`: ten rounds within `seconds`, the fastest round's mean (the
/// machine is shared, and interference only ever slows a round down).
pub(crate) fn time_per_call(seconds: f64, mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    let mut calls = 0u64;
    // Calibrate: about a twentieth of the budget.
    while calls < 3 || t0.elapsed().as_secs_f64() < seconds / 20.0 {
        f();
        calls += 1;
    }
    let per = t0.elapsed().as_secs_f64() / calls as f64;
    let rounds = 10;
    let per_round = ((seconds * 0.9 / rounds as f64) / per).max(1.0) as u64;
    let deadline = t0 + Duration::from_secs_f64(seconds);
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let r = Instant::now();
        for _ in 0..per_round {
            f();
        }
        best = best.min(r.elapsed().as_secs_f64() / per_round as f64);
        if Instant::now() >= deadline {
            break;
        }
    }
    best
}
