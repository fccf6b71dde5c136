//! The plan files under `<out>/.sweep/`.

use std::path::Path;

use crate::algos::RunError;
use crate::run::recorder::write_atomic;
use crate::sweep::*;

/// Writes the whole sweep's `--list` lines to `<out>/.sweep/plan.txt` (the latest) and to
/// `<out>/.sweep/plans/plan-<hash>.txt` (one per distinct plan). Call it with every
/// run of the plan (before `--only`/`--shard` select some), so that every process of a
/// sharded sweep writes the same content; the atomic write makes concurrent writers safe.
pub fn write_plan(runs: &[PlannedRun], out: &Path) -> Result<(), SweepError> {
    let state = out.join(".sweep");
    std::fs::create_dir_all(&state)
        .map_err(|e| SweepError::Bad(format!("cannot create {}: {e}", state.display())))?;
    let plan_text: String = runs.iter().map(|r| r.list_line() + "\n").collect();
    write_atomic(&state.join("plan.txt"), plan_text.as_bytes()).map_err(RunError::from)?;
    // Every invocation's plan is kept, named by its content: the shards of one sweep
    // share a file, a later sweep with other filters adds its own.
    use sha2::Digest;
    let digest = sha2::Sha256::digest(plan_text.as_bytes());
    let name: String = digest[..6].iter().map(|b| format!("{b:02x}")).collect();
    let plans = state.join("plans");
    std::fs::create_dir_all(&plans)
        .map_err(|e| SweepError::Bad(format!("cannot create {}: {e}", plans.display())))?;
    write_atomic(&plans.join(format!("plan-{name}.txt")), plan_text.as_bytes())
        .map_err(RunError::from)?;
    Ok(())
}
