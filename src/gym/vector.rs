//! N tasks stepped together on T worker threads, with gymnasium 1.x's next-step
//! autoreset: a sub-env whose episode ended on one step is reset on its next step (that
//! step's action is ignored; it gives the first observation, reward 0, neither flag).
//! Sub-env i steps exactly as a lone [`EpisodeEnv`] given the same actions: each has its
//! own task, and the threads only split the index range into contiguous chunks.

use super::episode::{EpisodeEnv, StepError, Transition};
use crate::envs::{EnvConfig, EnvError};
use crate::rollout::Cut;

/// The caller's buffers one vector step writes (row-major, one row per sub-env).
pub struct VectorOutputs<'a> {
    /// Observations, `num_envs x obs_dim`.
    pub obs: &'a mut [f64],
    /// Rewards, one per sub-env.
    pub rewards: &'a mut [f64],
    /// Whether each sub-env's task terminated.
    pub terminated: &'a mut [bool],
    /// Whether each sub-env reached its horizon.
    pub truncated: &'a mut [bool],
    /// Whether each sub-env reached its goal.
    pub goal: &'a mut [bool],
    /// 0 no cut, 1 diverged, 2 engine warning (`cut_code`).
    pub cut: &'a mut [u8],
}

impl VectorOutputs<'_> {
    /// The same buffers, borrowed again: a caller that reads them after the step.
    pub(crate) fn reborrow(&mut self) -> VectorOutputs<'_> {
        VectorOutputs {
            obs: self.obs,
            rewards: self.rewards,
            terminated: self.terminated,
            truncated: self.truncated,
            goal: self.goal,
            cut: self.cut,
        }
    }
}

/// A cut as the vector's `cut` column spells it.
pub(crate) fn cut_code(cut: Option<Cut>) -> u8 {
    match cut {
        None => 0,
        Some(Cut::Diverged) => 1,
        Some(Cut::Warning) => 2,
    }
}

/// Several envs of one task stepped together, in parallel, with their outputs in the caller's buffers.
pub struct VectorEnv {
    envs: Vec<EpisodeEnv>,
    /// Every sub-env, for a step with no `active` mask (kept, so a step allocates nothing).
    all_active: Vec<bool>,
    /// Sub-env i ended on the last step: its next step resets it.
    autoreset: Vec<bool>,
    obs_dim: usize,
    act_dim: usize,
    threads: usize,
    /// `threads - 1` workers; the calling thread runs the last chunk itself.
    pool: Option<rayon::ThreadPool>,
}

/// Why a vector env could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum VectorError {
    /// `num_envs` of zero.
    #[error("num_envs must be at least 1, got {0}")]
    NoEnvs(usize),
    /// A thread count out of range.
    #[error("num_threads={got}: {source}")]
    Threads {
        /// What was given.
        got: usize,
        /// The underlying error.
        source: crate::sweep::WorkersError,
    },
    /// The worker pool could not start.
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool {
        /// The thread count asked for.
        threads: usize,
        /// What went wrong.
        message: String,
    },
    /// A buffer of the wrong length.
    #[error("{what} has {got} values, expected {expected}")]
    Length {
        /// What was checked.
        what: &'static str,
        /// What was expected.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A sub-env refused a step.
    #[error("sub-env {index}: {source}")]
    Step {
        /// The index concerned.
        index: usize,
        /// The underlying error.
        source: StepError,
    },
    /// A sub-env could not restore its state.
    #[error("sub-env {index}: {source}")]
    State {
        /// The index concerned.
        index: usize,
        /// The underlying error.
        source: super::state::StateError,
    },
    /// A sub-env index out of range.
    #[error("sub-env {index}: the vector has {num_envs}")]
    Index {
        /// The index concerned.
        index: usize,
        /// Envs in the vector.
        num_envs: usize,
    },
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Env(#[from] EnvError),
}

impl VectorError {
    /// The sub-env a step error is about (errors of the whole vector sort first).
    fn index(&self) -> usize {
        match self {
            VectorError::Step { index, .. } => *index,
            _ => 0,
        }
    }
}

impl VectorEnv {
    /// `num_envs` envs of `config` on `threads` worker threads.
    pub fn new(config: &EnvConfig, num_envs: usize, threads: usize) -> Result<Self, VectorError> {
        if num_envs == 0 {
            return Err(VectorError::NoEnvs(num_envs));
        }
        crate::sweep::check_workers(threads)
            .map_err(|source| VectorError::Threads { got: threads, source })?;
        let envs = (0..num_envs).map(|_| EpisodeEnv::new(config)).collect::<Result<Vec<_>, _>>()?;
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .thread_name(|i| format!("mctspo-vector-{i}"))
                    .build()
                    .map_err(|e| VectorError::ThreadPool { threads, message: e.to_string() })?,
            )
        } else {
            None
        };
        Ok(VectorEnv {
            obs_dim: envs[0].obs_dim(),
            act_dim: envs[0].act_dim(),
            autoreset: vec![false; num_envs],
            all_active: vec![true; num_envs],
            envs,
            threads,
            pool,
        })
    }

    /// Sub-envs.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }
    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }
    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
    fn check_index(&self, index: usize) -> Result<(), VectorError> {
        if index < self.envs.len() {
            Ok(())
        } else {
            Err(VectorError::Index { index, num_envs: self.envs.len() })
        }
    }

    /// Sub-env `index`'s whole state (`EpisodeEnv::save_state`).
    pub fn save_sub_env(&self, index: usize) -> Result<Vec<u8>, VectorError> {
        self.check_index(index)?;
        Ok(self.envs[index].save_state())
    }

    /// Puts back a state of sub-env `index` (one saved from any env of this task): a
    /// sub-env restored to an ended episode is reset by its next step, as one that ended
    /// there.
    pub fn restore_sub_env(&mut self, index: usize, bytes: &[u8]) -> Result<(), VectorError> {
        self.check_index(index)?;
        self.envs[index]
            .restore_state(bytes)
            .map_err(|source| VectorError::State { index, source })?;
        self.autoreset[index] = self.envs[index].ended();
        Ok(())
    }

    /// Sub-env `index` (panics past `num_envs`, as indexing does).
    pub fn sub_env(&self, index: usize) -> &EpisodeEnv {
        &self.envs[index]
    }

    /// Resets every sub-env into `obs` (N rows).
    pub fn reset(&mut self, obs: &mut [f64]) -> Result<(), VectorError> {
        self.check("observations", obs.len(), self.obs_dim)?;
        for (env, row) in self.envs.iter_mut().zip(obs.chunks_exact_mut(self.obs_dim)) {
            env.reset(row);
        }
        self.autoreset.fill(false);
        Ok(())
    }

    /// One step of every sub-env: `actions` has N rows of the action dimension.
    pub fn step(&mut self, actions: &[f64], out: VectorOutputs<'_>) -> Result<(), VectorError> {
        self.step_where(actions, None, out)
    }

    /// One step of the sub-envs `active` marks (all when `None`): a sub-env left out is
    /// not stepped (nor reset, if its reset is due): its observation row stays, its reward
    /// is 0 and its flags false. A population method uses it to wait for its slowest
    /// episode without starting new ones.
    pub fn step_where(
        &mut self,
        actions: &[f64],
        active: Option<&[bool]>,
        out: VectorOutputs<'_>,
    ) -> Result<(), VectorError> {
        let n = self.num_envs();
        if let Some(a) = active
            && a.len() != n
        {
            return Err(VectorError::Length { what: "active", expected: n, got: a.len() });
        }
        self.check("actions", actions.len(), self.act_dim)?;
        self.check("observations", out.obs.len(), self.obs_dim)?;
        for (what, len) in [
            ("rewards", out.rewards.len()),
            ("terminated", out.terminated.len()),
            ("truncated", out.truncated.len()),
            ("goal", out.goal.len()),
            ("cut", out.cut.len()),
        ] {
            if len != n {
                return Err(VectorError::Length { what, expected: n, got: len });
            }
        }
        let chunk = n.div_ceil(self.threads);
        let (od, ad) = (self.obs_dim, self.act_dim);
        self.all_active.resize(n, true);
        let active = active.unwrap_or(&self.all_active);
        let mut part = Part {
            envs: &mut self.envs,
            autoreset: &mut self.autoreset,
            active,
            actions,
            out,
            first: 0,
        };
        let first_error = match &self.pool {
            None => part.run(od, ad),
            Some(pool) => {
                // The lowest-index error of any chunk (each chunk reports its first).
                let first = std::sync::Mutex::new(None::<VectorError>);
                let keep = |e: Option<VectorError>| {
                    let Some(e) = e else { return };
                    let mut slot = first.lock().unwrap_or_else(|p| p.into_inner());
                    if slot.as_ref().is_none_or(|s| s.index() > e.index()) {
                        *slot = Some(e);
                    }
                };
                pool.in_place_scope(|s| {
                    let mut rest = part;
                    // Every chunk but the last goes to a worker; the caller runs the last.
                    while rest.envs.len() > chunk {
                        let (mut head, tail) = rest.split(chunk, od, ad);
                        let keep = &keep;
                        s.spawn(move |_| keep(head.run(od, ad)));
                        rest = tail;
                    }
                    keep(rest.run(od, ad));
                });
                first.into_inner().unwrap_or_else(|p| p.into_inner())
            }
        };
        match first_error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn check(&self, what: &'static str, got: usize, width: usize) -> Result<(), VectorError> {
        let expected = self.num_envs() * width;
        if got != expected {
            return Err(VectorError::Length { what, expected, got });
        }
        Ok(())
    }
}

/// A contiguous range of sub-envs with their rows of every buffer.
struct Part<'a> {
    envs: &'a mut [EpisodeEnv],
    autoreset: &'a mut [bool],
    active: &'a [bool],
    actions: &'a [f64],
    out: VectorOutputs<'a>,
    /// The index of `envs[0]` in the vector, for error messages.
    first: usize,
}

impl<'a> Part<'a> {
    fn split(self, at: usize, od: usize, ad: usize) -> (Part<'a>, Part<'a>) {
        let (e0, e1) = self.envs.split_at_mut(at);
        let (r0, r1) = self.autoreset.split_at_mut(at);
        let (x0, x1) = self.active.split_at(at);
        let (a0, a1) = self.actions.split_at(at * ad);
        let o = self.out;
        let (obs0, obs1) = o.obs.split_at_mut(at * od);
        let (rw0, rw1) = o.rewards.split_at_mut(at);
        let (te0, te1) = o.terminated.split_at_mut(at);
        let (tr0, tr1) = o.truncated.split_at_mut(at);
        let (g0, g1) = o.goal.split_at_mut(at);
        let (c0, c1) = o.cut.split_at_mut(at);
        let head = VectorOutputs {
            obs: obs0,
            rewards: rw0,
            terminated: te0,
            truncated: tr0,
            goal: g0,
            cut: c0,
        };
        let tail = VectorOutputs {
            obs: obs1,
            rewards: rw1,
            terminated: te1,
            truncated: tr1,
            goal: g1,
            cut: c1,
        };
        (
            Part { envs: e0, autoreset: r0, active: x0, actions: a0, out: head, first: self.first },
            Part {
                envs: e1,
                autoreset: r1,
                active: x1,
                actions: a1,
                out: tail,
                first: self.first + at,
            },
        )
    }

    /// Steps every sub-env of the part; the first error by index, if any (the others
    /// still step).
    fn run(&mut self, od: usize, ad: usize) -> Option<VectorError> {
        let mut first_error = None;
        for (i, env) in self.envs.iter_mut().enumerate() {
            if !self.active[i] {
                self.out.rewards[i] = 0.0;
                self.out.terminated[i] = false;
                self.out.truncated[i] = false;
                self.out.goal[i] = false;
                self.out.cut[i] = 0;
                continue;
            }
            let obs = &mut self.out.obs[i * od..(i + 1) * od];
            let transition = if self.autoreset[i] {
                env.reset(obs);
                Ok(Transition {
                    reward: 0.0,
                    terminated: false,
                    truncated: false,
                    goal: false,
                    cut: None,
                })
            } else {
                env.step(&self.actions[i * ad..(i + 1) * ad], obs)
            };
            let t = match transition {
                Ok(t) => t,
                Err(source) => {
                    first_error.get_or_insert(VectorError::Step { index: self.first + i, source });
                    // The sub-env is unusable until reset: the next step resets it.
                    Transition {
                        reward: 0.0,
                        terminated: true,
                        truncated: false,
                        goal: false,
                        cut: None,
                    }
                }
            };
            self.autoreset[i] = t.ended();
            self.out.rewards[i] = t.reward;
            self.out.terminated[i] = t.terminated;
            self.out.truncated[i] = t.truncated;
            self.out.goal[i] = t.goal;
            self.out.cut[i] = cut_code(t.cut);
        }
        first_error
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random-looking but fixed actions.
    fn action(step: usize, env: usize, k: usize) -> f64 {
        (((step * 31 + env * 17 + k * 7) % 23) as f64 / 11.0) - 1.0
    }

    #[test]
    fn each_sub_env_steps_as_a_lone_env_with_next_step_autoreset() {
        let config = EnvConfig::new("acrobot", &[("horizon".into(), 7.0)], None).unwrap();
        for threads in [1, 2, 3] {
            let n = 5;
            let mut v = VectorEnv::new(&config, n, threads).unwrap();
            let (od, ad) = (v.obs_dim(), v.act_dim());
            let mut obs = vec![0.0; n * od];
            v.reset(&mut obs).unwrap();
            let mut lone: Vec<EpisodeEnv> =
                (0..n).map(|_| EpisodeEnv::new(&config).unwrap()).collect();
            let mut lone_obs = vec![vec![0.0; od]; n];
            for (e, o) in lone.iter_mut().zip(&mut lone_obs) {
                e.reset(o);
            }
            let mut ended = vec![false; n];
            let (mut rw, mut te, mut tr, mut g, mut c) =
                (vec![0.0; n], vec![false; n], vec![false; n], vec![false; n], vec![0u8; n]);
            for step in 0..20 {
                let acts: Vec<f64> =
                    (0..n).flat_map(|i| (0..ad).map(move |k| action(step, i, k))).collect();
                let out = VectorOutputs {
                    obs: &mut obs,
                    rewards: &mut rw,
                    terminated: &mut te,
                    truncated: &mut tr,
                    goal: &mut g,
                    cut: &mut c,
                };
                v.step(&acts, out).unwrap();
                for i in 0..n {
                    if ended[i] {
                        lone[i].reset(&mut lone_obs[i]);
                        assert_eq!((rw[i], te[i], tr[i]), (0.0, false, false));
                        ended[i] = false;
                    } else {
                        let t =
                            lone[i].step(&acts[i * ad..(i + 1) * ad], &mut lone_obs[i]).unwrap();
                        assert_eq!((rw[i], te[i], tr[i]), (t.reward, t.terminated, t.truncated));
                        ended[i] = t.ended();
                    }
                    assert_eq!(&obs[i * od..(i + 1) * od], &lone_obs[i][..], "threads {threads}");
                }
            }
        }
    }

    #[test]
    fn wrong_lengths_are_refused() {
        let config = EnvConfig::new("mountain-car", &[], None).unwrap();
        assert!(matches!(VectorEnv::new(&config, 0, 1), Err(VectorError::NoEnvs(0))));
        for threads in [0, crate::sweep::MAX_WORKERS + 1] {
            let err = VectorEnv::new(&config, 2, threads).err().unwrap();
            assert!(matches!(err, VectorError::Threads { got, .. } if got == threads), "{err}");
            assert_eq!(
                err.to_string(),
                format!("num_threads={threads}: {}", crate::sweep::WorkersError)
            );
        }
        let mut v = VectorEnv::new(&config, 2, 1).unwrap();
        let mut obs = vec![0.0; 3];
        assert!(matches!(v.reset(&mut obs), Err(VectorError::Length { expected: 4, got: 3, .. })));
    }
}
