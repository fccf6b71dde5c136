//! A record's best policy through the record's own algorithm: `mctspo replay` reruns it
//! (`replay_record`), `mctspo.load_policy` hands it out as an actor
//! ([`load_best_policy`]). A record of an algorithm this build lacks, or one without a
//! best policy, is refused.

use std::path::Path;

use super::ReplayOutcome;
use super::registry::{ALGO_NAMES, Algo, AlgoConfig};
use super::replay::{bad, env_from_record};
use crate::envs::EnvConfig;
use crate::run::RunError;
use crate::run::record::{RunRecord, Status};

/// A record's best policy as an actor, with the task it ran on: what
/// `mctspo.load_policy` hands out. The same checks as `replay_record`.
pub fn load_best_policy(
    path: &Path,
) -> Result<(Box<dyn crate::rollout::Actor + Send>, EnvConfig), RunError> {
    let record = RunRecord::read(path)?;
    let (settings, env) = replayable(&record, path)?;
    Ok((settings.best_actor(&record, &env, path)?, env))
}

/// Reruns the best policy of a complete record read from `path`, through its
/// algorithm's own replay.
pub(crate) fn replay_record(record: &RunRecord, path: &Path) -> Result<ReplayOutcome, RunError> {
    let (settings, env) = replayable(record, path)?;
    settings.replay(record, &env, path)
}

/// The settings and task of a record that has a best policy to rebuild.
fn replayable(record: &RunRecord, path: &Path) -> Result<(AlgoConfig, EnvConfig), RunError> {
    let Some(algo) = Algo::parse(&record.setup.algo) else {
        return Err(bad(
            path,
            format!(
                "its algorithm `{}` is not in this build (known: {}), so it cannot be replayed",
                record.setup.algo,
                ALGO_NAMES.join(", ")
            ),
        ));
    };
    if record.status != Status::Complete {
        return Err(bad(
            path,
            format!(
                "its status is `{}`: only a complete run has a best policy to replay",
                record.status.name()
            ),
        ));
    }
    if record.best_return.is_none() {
        return Err(bad(path, "a complete record without best_return"));
    }
    if record.best_policy.is_none() {
        return Err(bad(path, "the record has no best_policy"));
    }
    let env = env_from_record(record)?;
    let settings = AlgoConfig::from_record(algo, env.spec.family, &record.setup.config)?;
    Ok((settings, env))
}
