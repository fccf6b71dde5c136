//! One thread's rollouts of perturbed parameters, for the ES family (OpenAI-ES and
//! novelty search): episode `j` of a generation is `theta + sigma eps(seed j/2)` for even
//! `j` and `theta - sigma eps(seed j/2)` for odd `j` (antithetic pairs from the shared
//! noise table), or `theta` itself.

use crate::envs::EnvConfig;
use crate::policy::{MlpActor, MlpShape, Mutation, mutate_into};
use crate::rollout::{Cut, Episode, EpisodeRunner};
use crate::run::RunError;

/// Episode `j` of a generation: direction `j / 2`, `+sigma` for even `j`, `-sigma` odd.
pub(crate) fn perturbation(seeds: &[u32], sigma: f32, j: usize) -> Mutation {
    Mutation::new(seeds[j / 2], if j.is_multiple_of(2) { sigma } else { -sigma })
}

/// What the recorder needs of one episode.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EsRollout {
    pub(crate) steps: u64,
    pub(crate) ret: f64,
    pub(crate) reached_goal: bool,
    pub(crate) cut: Option<Cut>,
}

/// One thread's env, actor and episode buffer (reused: no allocation per episode).
pub(crate) struct PerturbationWorker {
    runner: EpisodeRunner,
    actor: MlpActor,
    episode: Episode,
}

impl PerturbationWorker {
    pub(crate) fn new(env: &EnvConfig, shape: &MlpShape) -> Result<Self, RunError> {
        Ok(PerturbationWorker {
            runner: EpisodeRunner::new(env)?,
            actor: MlpActor::zeros(shape.clone()),
            episode: Episode::default(),
        })
    }

    /// One episode of `theta` moved by `m`, or of `theta` itself.
    pub(crate) fn evaluate(
        &mut self,
        shape: &MlpShape,
        theta: &[f32],
        m: Option<Mutation>,
    ) -> Result<EsRollout, RunError> {
        match m {
            Some(m) => mutate_into(shape, theta, m, self.actor.params_mut())?,
            None => self.actor.set_params(theta)?,
        }
        let steps = self.runner.run(&mut self.actor, &mut self.episode)?;
        let ep = &self.episode;
        Ok(EsRollout {
            steps: steps as u64,
            ret: ep.ret,
            reached_goal: ep.reached_goal,
            cut: ep.cut,
        })
    }

    /// The behaviour characteristic of the last episode (the task's, docs/tasks.md §7).
    pub(crate) fn behaviour(&self) -> &[f64] {
        &self.episode.behaviour
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_share_a_direction_with_opposite_signs() {
        let seeds = [11, 22];
        let m: Vec<Mutation> = (0..4).map(|j| perturbation(&seeds, 0.5, j)).collect();
        assert_eq!(m[0], Mutation::new(11, 0.5));
        assert_eq!(m[1], Mutation::new(11, -0.5));
        assert_eq!(m[2], Mutation::new(22, 0.5));
        assert_eq!(m[3], Mutation::new(22, -0.5));
    }
}
