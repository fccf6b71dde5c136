//! TRPO's vectorised sampler: a group of episodes stepped in lockstep, so each step's
//! actions come from one batched forward pass over the group's running episodes.
//!
//! Every episode keeps what a one-at-a-time rollout gives it: its own env (reset to the
//! task's fixed initial state), its own action-noise stream, the same end on termination,
//! divergence or the horizon, and the same stored rows. A row's mean does not depend on
//! which other rows share its forward pass ([`MeanRows`]), so the episodes are those of
//! [`crate::rollout::EpisodeRunner`] with a [`crate::policy::gaussian_mlp::GaussianActor`],
//! whatever the grouping.

use std::time::Instant;

use rand_chacha::ChaCha8Rng;

use crate::envs::{Env, EnvError};
use crate::policy::gaussian_mlp::{GaussianMlp, MeanRows, sample_action, sampling_std};
use crate::rollout::Episode;

/// What a lockstep group did besides filling its episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GroupCost {
    /// Seconds in the envs' `step` calls.
    pub(crate) env_step_s: f64,
    /// Rows that went through the policy (one per env step).
    pub policy_rows: u64,
}

/// Runs one episode per env of `envs` into `eps` (the same length), episode j drawing its
/// action noise from `noise[j]`, all stepped together for up to `horizon` steps.
pub fn run_group(
    envs: &mut [Box<dyn Env>],
    horizon: usize,
    net: &GaussianMlp,
    params: &[f32],
    mut noise: Vec<ChaCha8Rng>,
    eps: &mut [Episode],
) -> Result<GroupCost, EnvError> {
    let k = eps.len();
    assert!(envs.len() == k && noise.len() == k, "one env and one noise stream per episode");
    let (od, ad) = (net.obs_dim(), net.act_dim());
    let std = sampling_std(net, params);
    let mut mean = MeanRows::new(net);
    let mut obs64 = vec![vec![0.0f64; od]; k];
    for ((env, ep), o) in envs.iter_mut().zip(eps.iter_mut()).zip(obs64.iter_mut()) {
        ep.clear(od, ad);
        ep.obs.reserve(horizon * od);
        ep.actions.reserve(horizon * ad);
        ep.rewards.reserve(horizon);
        env.reset(o);
    }
    let mut active: Vec<usize> = (0..k).collect();
    let mut obs32 = vec![0.0f32; k * od];
    let mut actions = vec![0.0f32; k * ad];
    let mut act64 = vec![0.0f64; ad];
    let mut cost = GroupCost::default();
    for _ in 0..horizon {
        if active.is_empty() {
            break;
        }
        let rows = active.len();
        for (row, &j) in obs32.chunks_exact_mut(od).zip(&active) {
            for (d, s) in row.iter_mut().zip(&obs64[j]) {
                *d = *s as f32;
            }
        }
        let mu = mean.compute(params, &obs32, rows);
        for ((a, m), &j) in actions.chunks_exact_mut(ad).zip(mu.chunks_exact(ad)).zip(&active) {
            sample_action(m, &std, Some(&mut noise[j]), a);
        }
        cost.policy_rows += rows as u64;
        let t0 = Instant::now();
        let mut kept = 0;
        for r in 0..rows {
            let j = active[r];
            let a = &actions[r * ad..(r + 1) * ad];
            for (d, s) in act64.iter_mut().zip(a) {
                *d = f64::from(*s);
            }
            let ep = &mut eps[j];
            ep.obs.extend_from_slice(&obs32[r * od..(r + 1) * od]);
            ep.actions.extend_from_slice(a);
            match envs[j].step(&act64, &mut obs64[j]) {
                Ok(step) => {
                    ep.rewards.push(step.reward);
                    ep.ret += step.reward;
                    if step.done {
                        ep.terminated = true;
                        ep.reached_goal = step.goal;
                    } else {
                        active[kept] = j;
                        kept += 1;
                    }
                }
                // Cut short by the engine: ended and scored as the one-episode runner does.
                Err(e) => match crate::rollout::Cut::of(&e) {
                    Some(cut) => ep.end_cut(cut, envs[j].fall_penalty()),
                    None => return Err(e),
                },
            }
        }
        active.truncate(kept);
        cost.env_step_s += t0.elapsed().as_secs_f64();
    }
    Ok(cost)
}
