//! TRPO's lockstep sampler gives exactly the episodes of one-env-at-a-time rollouts:
//! the same observations, actions, rewards, returns and ends, for a fixed policy and the
//! per-episode noise streams, whatever the grouping of the episodes.

use mctspo::algos::trpo::action_noise;
use mctspo::algos::trpo::lockstep::run_group;
use mctspo::envs::{Env, EnvConfig};
use mctspo::policy::gaussian_mlp::{GaussianActor, GaussianMlp};
use mctspo::rollout::{Episode, EpisodeRunner};

/// One env at a time: the reference.
fn one_at_a_time(config: &EnvConfig, net: &GaussianMlp, params: &[f32], n: usize) -> Vec<Episode> {
    (0..n)
        .map(|j| {
            let mut runner = EpisodeRunner::new(config).unwrap();
            let mut ep = Episode::default();
            let mut actor = GaussianActor::new(net, params, Some(action_noise(5, 3, j as u64)));
            runner.run(&mut actor, &mut ep).unwrap();
            ep
        })
        .collect()
}

/// The same episodes in lockstep groups of the given sizes.
fn in_groups(
    config: &EnvConfig,
    net: &GaussianMlp,
    params: &[f32],
    sizes: &[usize],
) -> Vec<Episode> {
    let mut all = Vec::new();
    for &k in sizes {
        let first = all.len();
        let mut envs: Vec<Box<dyn Env>> = (0..k).map(|_| config.build().unwrap()).collect();
        let noise = (0..k).map(|j| action_noise(5, 3, (first + j) as u64)).collect();
        let mut eps = vec![Episode::default(); k];
        let cost = run_group(&mut envs, config.horizon(), net, params, noise, &mut eps).unwrap();
        assert_eq!(cost.policy_rows, eps.iter().map(|e| e.len() as u64).sum::<u64>());
        all.extend(eps);
    }
    all
}

fn same(a: &Episode, b: &Episode) -> bool {
    a.obs == b.obs
        && a.actions == b.actions
        && a.rewards == b.rewards
        && a.ret.to_bits() == b.ret.to_bits()
        && a.terminated == b.terminated
        && a.diverged == b.diverged
}

#[test]
fn lockstep_groups_give_the_one_at_a_time_episodes() {
    // An easy goal and a wide action noise: some episodes end early, at different steps.
    for (name, params) in [
        ("acrobot", vec![("y_goal".to_string(), -1.7)]),
        ("mountain-car", vec![("power".to_string(), 0.01)]),
    ] {
        let config = EnvConfig::new(name, &params, None).unwrap();
        let probe = config.build().unwrap();
        let net = GaussianMlp::trpo(probe.obs_dim(), probe.act_dim());
        let mut theta = net.init(9);
        let off = net.log_std_offset();
        theta[off..].fill(0.7);
        let n = 10;
        let reference = one_at_a_time(&config, &net, &theta, n);
        let lengths: Vec<usize> = reference.iter().map(Episode::len).collect();
        assert!(
            lengths.iter().any(|&l| l < config.horizon())
                && lengths.iter().any(|&l| l != lengths[0]),
            "{name}: episodes of several lengths, some cut short: {lengths:?}"
        );
        for sizes in [vec![10], vec![5, 5], vec![3, 3, 4], vec![1; 10], vec![7, 2, 1]] {
            let got = in_groups(&config, &net, &theta, &sizes);
            for (j, (g, r)) in got.iter().zip(&reference).enumerate() {
                assert!(same(g, r), "{name}: episode {j} in groups {sizes:?} differs");
            }
        }
    }
}
