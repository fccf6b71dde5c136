//! Saved env states (src/gym/state.rs): restored mid-episode, into the same env or a new
//! one, every task's episode goes on bit for bit; a state of another task, or a cut one,
//! is refused by name; the vector env saves and restores one sub-env.

use mctspo::envs::{EnvConfig, registry};
use mctspo::gym::state::StateError;
use mctspo::gym::{EpisodeEnv, VectorEnv, VectorOutputs};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn env(name: &str) -> EpisodeEnv {
    EpisodeEnv::new(&EnvConfig::new(name, &[], None).unwrap()).unwrap()
}

fn actions(act_dim: usize, steps: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..steps).map(|_| (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect()).collect()
}

/// (observation bits, reward bits, terminated, truncated) of each step until the end.
fn go_on(e: &mut EpisodeEnv, actions: &[Vec<f64>]) -> Vec<(Vec<u64>, u64, bool, bool)> {
    let mut obs = vec![0.0; e.obs_dim()];
    let mut out = Vec::new();
    for a in actions {
        let t = e.step(a, &mut obs).unwrap();
        out.push((
            obs.iter().map(|v| v.to_bits()).collect(),
            t.reward.to_bits(),
            t.terminated,
            t.truncated,
        ));
        if t.ended() {
            break;
        }
    }
    out
}

#[test]
fn a_restored_state_goes_on_bit_for_bit_on_every_task_mid_episode() {
    for spec in registry::all() {
        // A prefix the tasks survive (the robots fall within a few dozen random steps).
        let before: Vec<Vec<f64>> = actions(spec.act_dim, 6, 11)
            .into_iter()
            .map(|a| a.into_iter().map(|v| 0.1 * v).collect())
            .collect();
        let after = actions(spec.act_dim, 40, 12);
        let mut original = env(spec.name);
        let mut obs = vec![0.0; spec.obs_dim];
        original.reset(&mut obs);
        let _ = go_on(&mut original, &before);
        assert!(original.in_episode(), "{}: the prefix ended the episode", spec.name);
        let saved = original.save_state();
        let expected = go_on(&mut original, &after);
        assert!(expected.len() > 3, "{}", spec.name);

        // Into a new env.
        let mut copy = env(spec.name);
        copy.restore_state(&saved).unwrap();
        assert_eq!(copy.steps(), 6);
        assert_eq!(go_on(&mut copy, &after), expected, "{}: a new env", spec.name);
        // Into the original, after it went on (and ended or not).
        original.restore_state(&saved).unwrap();
        assert_eq!(go_on(&mut original, &after), expected, "{}: the same env", spec.name);
        // A state saved at the reset, and a restore after a reset elsewhere.
        let mut fresh = env(spec.name);
        fresh.reset(&mut obs);
        let at_reset = fresh.save_state();
        let mut other = env(spec.name);
        other.reset(&mut obs);
        let _ = go_on(&mut other, &after[..3]);
        other.restore_state(&at_reset).unwrap();
        let mut reference = env(spec.name);
        reference.reset(&mut obs);
        assert_eq!(go_on(&mut other, &after), go_on(&mut reference, &after), "{}", spec.name);
    }
}

#[test]
fn a_state_of_another_task_or_parameter_or_a_cut_one_is_refused_and_changes_nothing() {
    let mut hopper = env("hopper");
    let mut obs = vec![0.0; hopper.obs_dim()];
    hopper.reset(&mut obs);
    let saved = hopper.save_state();
    let mut ant = env("ant");
    assert!(matches!(ant.restore_state(&saved), Err(StateError::OtherTask { .. })));
    let far = EnvConfig::new("hopper", &[("target_x".into(), 2.5)], None).unwrap();
    let mut far = EpisodeEnv::new(&far).unwrap();
    let e = far.restore_state(&saved).unwrap_err();
    assert!(e.to_string().contains("not of this env's `hopper@target_x=2.5`"), "{e}");
    for cut in [0, 5, saved.len() / 2, saved.len() - 1] {
        assert!(hopper.restore_state(&saved[..cut]).is_err(), "cut at {cut}");
    }
    // The refusals left the env where it was.
    let a = actions(3, 5, 1);
    let mut reference = env("hopper");
    reference.reset(&mut obs);
    assert_eq!(go_on(&mut hopper, &a), go_on(&mut reference, &a));
}

#[test]
fn the_walker_is_replayed_and_an_ended_episode_stays_ended() {
    let mut w = env("bipedal-walker");
    let mut obs = vec![0.0; w.obs_dim()];
    w.reset(&mut obs);
    let a = actions(4, 200, 3);
    let steps = go_on(&mut w, &a).len();
    assert!(w.ended());
    let saved = w.save_state();
    let decoded = mctspo::gym::state::SavedEnv::decode(&saved).unwrap();
    assert_eq!(decoded.kind, mctspo::gym::state::Kind::Replay);
    assert_eq!(decoded.actions.len(), 4 * steps);
    let mut copy = env("bipedal-walker");
    copy.restore_state(&saved).unwrap();
    assert!(copy.ended() && copy.steps() == steps);
    assert!(copy.step(&a[0], &mut obs).is_err(), "a step after the end needs a reset");
}

#[test]
fn the_vector_env_saves_and_restores_one_sub_env() {
    let config = EnvConfig::new("hopper", &[], None).unwrap();
    let mut v = VectorEnv::new(&config, 3, 1).unwrap();
    let (n, od, ad) = (3, v.obs_dim(), v.act_dim());
    let mut obs = vec![0.0; n * od];
    v.reset(&mut obs).unwrap();
    let mut buffers = (vec![0.0; n], vec![false; n], vec![false; n], vec![false; n], vec![0u8; n]);
    let mut step = |v: &mut VectorEnv, a: &[f64], obs: &mut Vec<f64>| {
        let (r, te, tr, g, c) = &mut buffers;
        let out = VectorOutputs { obs, rewards: r, terminated: te, truncated: tr, goal: g, cut: c };
        v.step(a, out).unwrap();
        obs.clone()
    };
    let a = actions(n * ad, 8, 9);
    for row in &a[..3] {
        step(&mut v, row, &mut obs);
    }
    let saved = v.save_sub_env(1).unwrap();
    let expected: Vec<Vec<f64>> = a[3..].iter().map(|row| step(&mut v, row, &mut obs)).collect();
    v.restore_sub_env(1, &saved).unwrap();
    // Only sub-env 1 went back; the others go on from where they are, so compare row 1.
    let mut single = env("hopper");
    single.restore_state(&saved).unwrap();
    for (row, exp) in a[3..].iter().zip(&expected) {
        let got = step(&mut v, row, &mut obs);
        assert_eq!(&got[od..2 * od], &exp[od..2 * od]);
    }
    assert!(matches!(v.save_sub_env(3), Err(mctspo::gym::vector::VectorError::Index { .. })));
    let _ = single;
}

#[test]
fn the_robots_restore_exactly_wherever_the_state_is_saved() {
    // Saved after 1 to 30 random steps (contacts, joint limits and the solver's warm
    // start in play): a restore that recomputed the derived quantities from qpos would
    // miss by an ulp in some of these (mj_step1 renormalises the free joint in place).
    for name in ["hopper", "half-cheetah", "ant", "ant-gym"] {
        for seed in 0..30u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut original = env(name);
            let ad = original.act_dim();
            let mut obs = vec![0.0; original.obs_dim()];
            original.reset(&mut obs);
            let prefix = actions(ad, rng.random_range(1..30), seed);
            if go_on(&mut original, &prefix).last().is_some_and(|s| s.2 || s.3) {
                continue;
            }
            let saved = original.save_state();
            let after = actions(ad, 20, seed + 1000);
            let expected = go_on(&mut original, &after);
            let mut copy = env(name);
            copy.restore_state(&saved).unwrap();
            assert_eq!(go_on(&mut copy, &after), expected, "{name} seed {seed}");
        }
    }
}
