//! A trial of a method written elsewhere (Python), under the paper's protocol: its
//! episodes go through the harness's own [`Recorder`], so they are charged as a run of
//! the harness charges them (`--count nominal`: one horizon per episode, as MCTSPO and
//! Deep GA are charged; `real`: the steps that ran), the curve gets a row at each new
//! best and every 1% of the budget, and `trial-<k>.json` and `trial-<k>.csv` are written
//! atomically in the record schema every report reads. The budget is a cap checked
//! between episodes, as in the harness: the episode in progress may finish, and a reset
//! past the cap is refused ([`TrialError::BudgetExhausted`]).

use std::path::PathBuf;

use serde_json::{Map, Value, json};
use thiserror::Error;

use super::episode::{EpisodeEnv, StepError, Transition};
use crate::envs::{EnvConfig, EnvError};
use crate::run::record::{RunRecord, Status};
use crate::run::recorder::{
    Count, Identity, NoProgress, RecordWriteError, Recorder, RunInfo, RunSetup, RunSummary,
};
use crate::sweep::claim::HeldClaim;

/// Why a trial refused a call or could not record.
#[derive(Debug, Error)]
pub enum TrialError {
    #[error(
        "the budget of {budget} env steps is spent ({env_steps} charged): a new episode is refused"
    )]
    /// A new episode after the budget was spent.
    BudgetExhausted {
        /// The step budget.
        budget: u64,
        /// Env steps counted.
        env_steps: u64,
    },
    /// A call after the trial ended.
    #[error("the trial has ended (finish() or fail() was called)")]
    Finished,
    /// A name (method or config label) that cannot name files.
    #[error("{what} `{text}`: {why}")]
    Name {
        /// What was checked.
        what: &'static str,
        /// The text given.
        text: String,
        /// Why it was refused.
        why: &'static str,
    },
    /// A budget out of range.
    #[error("budget={got}: {source}")]
    Budget {
        /// What was given.
        got: u64,
        /// The underlying error.
        source: crate::sweep::BudgetError,
    },
    #[error(
        "{} is a complete record of another plan (budget, seed, count or settings); pass \
         overwrite=True to replace it",
        path.display()
    )]
    /// A complete record of another plan is in the way.
    Exists {
        /// The file concerned.
        path: PathBuf,
    },
    #[error(
        "the trial stopped after {env_steps} of its {budget} charged env steps: recorded as \
         failed, not complete"
    )]
    /// The trial ended before its budget was spent.
    Unspent {
        /// Env steps counted.
        env_steps: u64,
        /// The step budget.
        budget: u64,
    },
    /// Another process is running the trial.
    #[error("{} is being run by another process ({holder}); its claim is {}", record.display(), claim.display())]
    Held {
        /// The run's record.
        record: PathBuf,
        /// The claim's holder.
        holder: String,
        /// The claim file.
        claim: PathBuf,
    },
    /// The trial could not be claimed.
    #[error("cannot claim the trial at {}: {source}", path.display())]
    Claim {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A vector env error, as text.
    #[error("{0}")]
    Vector(String),
    /// What `close_record` returns after recording a failure it was asked to record.
    #[error("the trial was recorded as failed")]
    Failed,
    /// A `StepError`, passed through.
    #[error(transparent)]
    Step(#[from] StepError),
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A `RecordWriteError`, passed through.
    #[error(transparent)]
    Record(#[from] RecordWriteError),
}

/// Who a trial is: what its record states besides the results.
#[derive(Clone, Debug)]
pub struct TrialSpec {
    /// The task.
    pub env: EnvConfig,
    /// The step budget, in charged env steps.
    pub budget: u64,
    /// How episodes are charged against the budget.
    pub count: Count,
    /// The trial index.
    pub trial: u32,
    /// The seed the method used (the record's `seed`).
    pub seed: u32,
    /// The method's name in the records (`random-search`).
    pub algo: String,
    /// The config label (`lr1e-3`): runs of one label form one table cell.
    pub config_label: String,
    /// The method's settings, as the record's `config` (the env parameters are added).
    pub settings: Map<String, Value>,
    /// The directory the trial's record and curve go to.
    pub out: PathBuf,
    /// Replace a complete record of this trial.
    pub overwrite: bool,
}

/// The characters a name in a run's path may have: those of the harness's own labels
/// (docs/design.md §3), not starting with the dot of a directory the readers skip.
fn check_name(what: &'static str, text: &str) -> Result<(), TrialError> {
    let bad = |why| Err(TrialError::Name { what, text: text.to_string(), why });
    if text.is_empty() {
        return bad("must not be empty");
    }
    if !text.chars().all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        || text.starts_with('.')
    {
        return bad("use letters, digits and . _ - only (it names a directory and a CSV cell)");
    }
    Ok(())
}

impl TrialSpec {
    fn check(&self) -> Result<(), TrialError> {
        check_name("algo", &self.algo)?;
        check_name("config", &self.config_label)?;
        if crate::algos::Algo::parse(&self.algo).is_some() {
            return Err(TrialError::Name {
                what: "algo",
                text: self.algo.clone(),
                why: "is an algorithm of the harness; name your method otherwise",
            });
        }
        crate::sweep::check_budget(self.budget)
            .map_err(|source| TrialError::Budget { got: self.budget, source })?;
        Ok(())
    }

    fn run_info(&self) -> RunInfo {
        let mut config = self.settings.clone();
        for (k, v) in self.env.params() {
            config.insert(k.clone(), json!(v));
        }
        if let Some(model) = &self.env.model {
            config.insert("model".into(), json!(model.display().to_string()));
        }
        let horizon = self.env.horizon() as u64;
        RunInfo {
            setup: RunSetup {
                env: self.env.label(),
                algo: self.algo.clone(),
                config_label: self.config_label.clone(),
                config,
                trial: self.trial,
                seed: self.seed,
                budget: self.budget,
                threads: 1,
            },
            identity: Identity { noise: json!("external"), forward_kernel: "external".into() },
            count: self.count,
            charge_per_episode: match self.count {
                Count::Nominal => Some(horizon),
                Count::Real => None,
            },
        }
    }
}

/// Checks the spec, takes the run's claim and starts its recorder (the `running` record
/// and an empty curve): what a trial of one env and one of a vector env share.
pub(crate) fn open_record(spec: &TrialSpec) -> Result<(Recorder<'static>, HeldClaim), TrialError> {
    spec.check()?;
    let info = spec.run_info();
    let json_path = info.location().json_path(&spec.out);
    let claim_path = info.location().claim_path(&spec.out);
    let claim = match HeldClaim::take(&claim_path) {
        Ok(Ok(claim)) => claim,
        Ok(Err(holder)) => {
            return Err(TrialError::Held { record: json_path, holder, claim: claim_path });
        }
        Err(source) => return Err(TrialError::Claim { path: claim_path, source }),
    };
    // As `mctspo run`: a complete record of another plan is kept unless asked; one of
    // this plan is run again.
    if let Ok(r) = RunRecord::read(&json_path)
        && r.status == Status::Complete
        && !spec.overwrite
        && (r.setup.budget, r.setup.seed, r.count, &r.setup.config)
            != (info.setup.budget, info.setup.seed, info.count, &info.setup.config)
    {
        return Err(TrialError::Exists { path: json_path });
    }
    let recorder = Recorder::start(&spec.out, info, &NoProgress)?;
    Ok((recorder, claim))
}

/// Ends a trial's record and releases its claim: `failed` with `message` when one is
/// given (then [`TrialError::Failed`]), else `complete` once the budget is spent, or
/// `failed` and [`TrialError::Unspent`] before.
pub(crate) fn close_record(
    recorder: &mut Option<Recorder<'static>>,
    claim: &mut Option<HeldClaim>,
    message: Option<&str>,
) -> Result<RunSummary, TrialError> {
    let recorder = recorder.take().ok_or(TrialError::Finished)?;
    let result = match message {
        Some(m) => recorder.fail(m).map_err(TrialError::from).and(Err(TrialError::Failed)),
        None if !recorder.exhausted() => {
            let (env_steps, budget) = (recorder.env_steps(), recorder.budget());
            let err = TrialError::Unspent { env_steps, budget };
            recorder.fail(&err.to_string()).map_err(TrialError::from).and(Err(err))
        }
        None => recorder.finish(None, Map::new()).map_err(TrialError::from),
    };
    *claim = None;
    result
}

/// A trial in progress: one env whose every episode is charged and recorded, under the
/// harness's claim on its run (so a second process on the same trial, a `mctspo run` or a
/// sweep included, is refused while this one lives).
pub struct Trial {
    env: EpisodeEnv,
    recorder: Option<Recorder<'static>>,
    /// Released when the trial ends (finish, fail) or is dropped.
    claim: Option<HeldClaim>,
    /// The current episode's return, summed in step order.
    ret: f64,
}

impl Trial {
    /// Checks the spec and writes the `running` record and an empty curve.
    pub fn start(spec: TrialSpec) -> Result<Self, TrialError> {
        let env = EpisodeEnv::new(&spec.env)?;
        let (recorder, claim) = open_record(&spec)?;
        Ok(Trial { env, recorder: Some(recorder), claim: Some(claim), ret: 0.0 })
    }

    fn recorder(&mut self) -> Result<&mut Recorder<'static>, TrialError> {
        self.recorder.as_mut().ok_or(TrialError::Finished)
    }

    /// Counts an episode left before its end as charged steps without a return.
    fn abandon_episode_in_progress(&mut self) -> Result<(), TrialError> {
        if self.env.in_episode() && self.env.steps() > 0 {
            let steps = self.env.steps() as u64;
            self.recorder()?.abandoned_episode(steps);
            self.env.abandon();
        }
        Ok(())
    }

    /// Starts an episode, unless the budget is spent.
    pub fn reset(&mut self, obs: &mut [f64]) -> Result<(), TrialError> {
        self.abandon_episode_in_progress()?;
        let recorder = self.recorder()?;
        if recorder.exhausted() {
            return Err(TrialError::BudgetExhausted {
                budget: recorder.budget(),
                env_steps: recorder.env_steps(),
            });
        }
        self.env.reset(obs);
        self.ret = 0.0;
        Ok(())
    }

    /// One step; the step that ends an episode counts it.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Transition, TrialError> {
        self.recorder()?;
        let t = self.env.step(action, obs)?;
        self.ret += t.reward;
        if t.ended() {
            let (steps, ret) = (self.env.steps() as u64, self.ret);
            let recorder = self.recorder()?;
            if let Some(cut) = t.cut {
                recorder.note_cut(cut);
            }
            recorder.episode(steps, ret, t.goal);
        }
        Ok(t)
    }

    /// Ends the trial: `complete` once the budget is spent, else `failed` (and
    /// [`TrialError::Unspent`]).
    pub fn finish(&mut self) -> Result<RunSummary, TrialError> {
        self.abandon_episode_in_progress()?;
        close_record(&mut self.recorder, &mut self.claim, None)
    }

    /// Ends the trial as `failed` with `message` (what the method raised).
    pub fn fail(&mut self, message: &str) -> Result<(), TrialError> {
        self.abandon_episode_in_progress()?;
        match close_record(&mut self.recorder, &mut self.claim, Some(message)) {
            Err(TrialError::Failed) => Ok(()),
            other => other.map(|_| ()),
        }
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }
    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.env.act_dim()
    }
    /// The episode length cap.
    pub fn horizon(&self) -> usize {
        self.env.horizon()
    }
    /// Charged env steps so far, the budget, the best return, and whether the cap is met.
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
    /// Whether the budget is spent.
    pub fn exhausted(&self) -> bool {
        self.recorder.as_ref().is_none_or(|r| r.exhausted())
    }
    /// The record's path, once the trial has one.
    pub fn json_path(&self) -> Option<PathBuf> {
        self.recorder.as_ref().map(|r| r.json_path().to_path_buf())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(dir: &std::path::Path, count: Count, budget: u64) -> TrialSpec {
        TrialSpec {
            env: EnvConfig::new("mountain-car", &[], None).unwrap(),
            budget,
            count,
            trial: 2,
            seed: 2,
            algo: "my-method".into(),
            config_label: "default".into(),
            settings: Map::new(),
            out: dir.to_path_buf(),
            overwrite: false,
        }
    }

    #[test]
    fn nominal_charges_a_horizon_per_episode_and_the_cap_is_between_episodes() {
        let dir = tempfile::tempdir().unwrap();
        let mut t = Trial::start(spec(dir.path(), Count::Nominal, 250)).unwrap();
        let mut obs = [0.0; 2];
        for episode in 0..3 {
            t.reset(&mut obs).unwrap();
            // Ten steps, then a reset: an abandoned episode, still charged 100.
            for _ in 0..10 {
                t.step(&[1.0], &mut obs).unwrap();
            }
            assert_eq!(t.env_steps(), 100 * episode);
        }
        assert!(matches!(
            t.reset(&mut obs),
            Err(TrialError::BudgetExhausted { budget: 250, env_steps: 300 })
        ));
        let s = t.finish().unwrap();
        let rec = RunRecord::read(&s.json_path).unwrap();
        assert_eq!(
            (rec.status, rec.env_steps, rec.real_env_steps),
            (Status::Complete, 300, Some(30))
        );
        // Abandoned episodes have no return.
        assert_eq!(rec.best_return, None);
        assert_eq!(rec.setup.algo, "my-method");
    }

    #[test]
    fn a_full_episode_sets_the_best_and_an_unspent_budget_is_failed() {
        let dir = tempfile::tempdir().unwrap();
        let mut t = Trial::start(spec(dir.path(), Count::Real, 1000)).unwrap();
        let mut obs = [0.0; 2];
        t.reset(&mut obs).unwrap();
        let mut ret = 0.0;
        loop {
            let tr = t.step(&[0.5], &mut obs).unwrap();
            ret += tr.reward;
            if tr.ended() {
                assert!(tr.truncated);
                break;
            }
        }
        assert_eq!((t.env_steps(), t.best_return()), (100, ret));
        let path = t.json_path().unwrap();
        assert!(matches!(t.finish(), Err(TrialError::Unspent { env_steps: 100, budget: 1000 })));
        let rec = RunRecord::read(&path).unwrap();
        assert_eq!(rec.status, Status::Failed);
        assert!(rec.error.unwrap().contains("100 of its 1000"));
        assert!(matches!(t.reset(&mut obs), Err(TrialError::Finished)));
    }

    #[test]
    fn a_second_trial_on_the_same_run_is_refused_while_the_first_holds_it() {
        let dir = tempfile::tempdir().unwrap();
        let first = Trial::start(spec(dir.path(), Count::Real, 100)).unwrap();
        let e = Trial::start(spec(dir.path(), Count::Real, 100)).err().expect("held");
        assert!(matches!(e, TrialError::Held { .. }), "{e}");
        assert!(e.to_string().contains("is being run by another process"), "{e}");
        drop(first);
        let mut again = Trial::start(spec(dir.path(), Count::Real, 100)).unwrap();
        let claim = again.claim.as_ref().unwrap().path().to_path_buf();
        assert!(claim.exists());
        let _ = again.fail("stopped");
        assert!(!claim.exists(), "an ended trial releases its claim");
    }

    #[test]
    fn a_budget_out_of_range_is_refused_with_the_budget_message() {
        let dir = tempfile::tempdir().unwrap();
        for budget in [0, crate::sweep::MAX_BUDGET + 1] {
            let err = Trial::start(spec(dir.path(), Count::Real, budget)).err().unwrap();
            assert!(matches!(err, TrialError::Budget { got, .. } if got == budget), "{err}");
            assert_eq!(err.to_string(), format!("budget={budget}: {}", crate::sweep::BudgetError));
        }
    }

    #[test]
    fn names_of_the_harness_and_odd_characters_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let refused = [
            ("mctspo", "a"),
            ("a/b", "a"),
            ("x", ""),
            ("x", "a,b"),
            (".x", "a"),
            ("x", "lr=1"),
            ("a+b", "a"),
            ("x", "a b"),
        ];
        for (algo, config) in refused {
            let mut s = spec(dir.path(), Count::Real, 10);
            s.algo = algo.into();
            s.config_label = config.into();
            assert!(matches!(Trial::start(s), Err(TrialError::Name { .. })), "{algo} {config}");
        }
    }
}
