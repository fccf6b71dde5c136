//! A trial of a vectorised method: N sub-envs stepped together ([`VectorEnv`], next-step
//! autoreset), every finished sub-episode charged and recorded by the harness's
//! [`Recorder`] as one episode of the run, under the run's claim.
//!
//! The rules, so the record depends on the actions alone:
//! - Within a step, the sub-episodes that ended are recorded in sub-env index order
//!   (whatever `num_threads` is).
//! - A sub-env's autoreset step (the step after its episode ended) is no env step: it is
//!   not charged, and its return starts again at 0.
//! - The budget is a cap checked between steps: the step during which the charged steps
//!   reach the budget records every sub-episode that ended in it; then the sub-episodes
//!   still in flight are charged as abandoned (their steps, or one horizon each under
//!   `--count nominal`), without a return, and a further step or reset is refused
//!   ([`TrialError::BudgetExhausted`]).
//! - `reset` abandons the sub-episodes in flight (charged, no return) and starts N new.
//! - A step may leave sub-envs out (`active`): they are not stepped, charged or reset,
//!   so a population method can wait for its slowest episode without starting others.
//! - With N = 1 the record is the bytes a [`super::Trial`] of one env writes for the
//!   same actions.

use super::trial::{TrialError, TrialSpec, close_record, open_record};
use super::vector::{VectorEnv, VectorError, VectorOutputs};
use crate::rollout::Cut;
use crate::run::recorder::{Recorder, RunSummary};
use crate::sweep::claim::HeldClaim;

/// A vector env whose episodes are counted as one trial: the budget, the record and the claim.
pub struct VectorTrial {
    envs: VectorEnv,
    recorder: Option<Recorder<'static>>,
    claim: Option<HeldClaim>,
    /// Each sub-env's return so far in its episode, summed in step order.
    rets: Vec<f64>,
    /// Sub-env i's next step resets it (its episode ended on the last step).
    resets_next: Vec<bool>,
    /// The budget was reached and the sub-episodes in flight were charged.
    closed: bool,
}

fn vector(e: VectorError) -> TrialError {
    match e {
        VectorError::Step { source, .. } => TrialError::Step(source),
        VectorError::Env(e) => TrialError::Env(e),
        other => TrialError::Vector(other.to_string()),
    }
}

impl VectorTrial {
    /// Checks the spec, claims the run and writes the `running` record; `num_envs`
    /// sub-envs on `threads` threads.
    pub fn start(spec: TrialSpec, num_envs: usize, threads: usize) -> Result<Self, TrialError> {
        let envs = VectorEnv::new(&spec.env, num_envs, threads).map_err(vector)?;
        let (recorder, claim) = open_record(&spec)?;
        Ok(VectorTrial {
            envs,
            recorder: Some(recorder),
            claim: Some(claim),
            rets: vec![0.0; num_envs],
            resets_next: vec![false; num_envs],
            closed: false,
        })
    }

    /// The vector env.
    pub fn envs(&self) -> &VectorEnv {
        &self.envs
    }

    fn recorder(&mut self) -> Result<&mut Recorder<'static>, TrialError> {
        self.recorder.as_mut().ok_or(TrialError::Finished)
    }

    fn refuse_if_spent(&mut self) -> Result<(), TrialError> {
        let closed = self.closed;
        let recorder = self.recorder()?;
        if closed || recorder.exhausted() {
            return Err(TrialError::BudgetExhausted {
                budget: recorder.budget(),
                env_steps: recorder.env_steps(),
            });
        }
        Ok(())
    }

    /// Charges every sub-episode in flight (started, with steps, not ended) as
    /// abandoned, in index order.
    fn abandon_in_flight(&mut self) -> Result<(), TrialError> {
        let n = self.envs.num_envs();
        for i in 0..n {
            let env = self.envs.sub_env(i);
            if env.in_episode() && env.steps() > 0 && !self.resets_next[i] {
                let steps = env.steps() as u64;
                self.recorder()?.abandoned_episode(steps);
            }
        }
        Ok(())
    }

    /// Starts N episodes (after charging those in flight), unless the budget is spent.
    pub fn reset(&mut self, obs: &mut [f64]) -> Result<(), TrialError> {
        self.refuse_if_spent()?;
        self.abandon_in_flight()?;
        self.refuse_if_spent()?;
        self.envs.reset(obs).map_err(vector)?;
        self.rets.fill(0.0);
        self.resets_next.fill(false);
        Ok(())
    }

    /// One step of every sub-env; the sub-episodes that end in it are recorded.
    pub fn step(&mut self, actions: &[f64], out: VectorOutputs<'_>) -> Result<(), TrialError> {
        self.step_where(actions, None, out)
    }

    /// One step of the sub-envs `active` marks (`VectorEnv::step_where`): the others are
    /// not stepped, charged or reset, and their episodes stay as they were.
    pub fn step_where(
        &mut self,
        actions: &[f64],
        active: Option<&[bool]>,
        out: VectorOutputs<'_>,
    ) -> Result<(), TrialError> {
        self.refuse_if_spent()?;
        let mut out = out;
        self.envs.step_where(actions, active, out.reborrow()).map_err(vector)?;
        let VectorOutputs { rewards, terminated, truncated, goal, cut, .. } = out;
        for i in 0..self.envs.num_envs() {
            if active.is_some_and(|a| !a[i]) {
                continue;
            }
            if self.resets_next[i] {
                // The autoreset step: a new episode's start, no env step.
                self.resets_next[i] = false;
                self.rets[i] = 0.0;
                continue;
            }
            self.rets[i] += rewards[i];
            if terminated[i] || truncated[i] {
                let steps = self.envs.sub_env(i).steps() as u64;
                let (ret, reached) = (self.rets[i], goal[i]);
                let recorder = self.recorder()?;
                match cut[i] {
                    1 => recorder.note_cut(Cut::Diverged),
                    2 => recorder.note_cut(Cut::Warning),
                    _ => {}
                }
                recorder.episode(steps, ret, reached);
                self.resets_next[i] = true;
            }
        }
        if self.recorder()?.exhausted() {
            self.close_in_flight()?;
        }
        Ok(())
    }

    /// Ends the trial: `complete` once the budget is spent, else `failed`.
    pub fn finish(&mut self) -> Result<RunSummary, TrialError> {
        self.close_in_flight()?;
        close_record(&mut self.recorder, &mut self.claim, None)
    }

    /// Ends the trial as `failed` with `message`.
    pub fn fail(&mut self, message: &str) -> Result<(), TrialError> {
        self.close_in_flight()?;
        match close_record(&mut self.recorder, &mut self.claim, Some(message)) {
            Err(TrialError::Failed) => Ok(()),
            other => other.map(|_| ()),
        }
    }

    /// Charges the sub-episodes in flight, once.
    fn close_in_flight(&mut self) -> Result<(), TrialError> {
        if !self.closed {
            self.abandon_in_flight()?;
            self.closed = true;
        }
        Ok(())
    }

    /// Charged env steps so far.
    pub fn env_steps(&self) -> u64 {
        self.recorder.as_ref().map_or(0, |r| r.env_steps())
    }
    /// The step budget.
    pub fn budget(&self) -> u64 {
        self.recorder.as_ref().map_or(0, |r| r.budget())
    }
    /// The best episode's return so far.
    pub fn best_return(&self) -> f64 {
        self.recorder.as_ref().map_or(f64::NEG_INFINITY, |r| r.best_return())
    }
    /// Whether the budget is spent or the trial closed.
    pub fn exhausted(&self) -> bool {
        self.closed || self.recorder.as_ref().is_none_or(|r| r.exhausted())
    }
    /// The record's path, once the trial has one.
    pub fn json_path(&self) -> Option<std::path::PathBuf> {
        self.recorder.as_ref().map(|r| r.json_path().to_path_buf())
    }
}
