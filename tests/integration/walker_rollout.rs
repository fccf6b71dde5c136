//! The walker's dynamics against the authors' zero-action rollout, its determinism
//! across resets, its reward formula and its input checks.

use mctspo::envs::bipedal_walker::{BipedalWalker, Part, WalkerOptions};
use mctspo::envs::{Env, EnvConfig, EnvError};
use mctspo::rollout::{ConstantActor, Episode, EpisodeRunner};

/// `bipedal-walker-zero.csv`: t, a0..a3, obs0..obs23, reward, done, hull x, hull y.
fn golden_zero() -> Vec<Vec<f64>> {
    let text = crate::support::golden("bipedal-walker-zero.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[5], "obs0");
    assert_eq!(header[29], "reward");
    assert_eq!(header[30], "done");
    lines.map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect()).collect()
}

const CONTACTS: [usize; 2] = [8, 13];

/// The golden README's envelope: over t < 20, |d obs| <= 0.1 outside the contact flags,
/// the same contact flags on all but at most one row; the same done and rewards within
/// 1e-9 on every row.
#[test]
fn zero_action_rollout_within_golden_envelope() {
    let rows = golden_zero();
    assert_eq!(rows.len(), 101);
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    let mut contact_mismatch = 0;
    for row in &rows {
        let t = row[0];
        if t >= 0.0 {
            assert_eq!(&row[1..5], &[0.0; 4]);
            let step = env.step(&[0.0; 4], &mut obs).unwrap();
            assert!((step.reward - row[29]).abs() <= 1e-9, "t={t} reward {}", step.reward);
            assert_eq!(step.done, row[30] == 1.0, "t={t} done");
        }
        if t < 20.0 {
            for i in (0..24).filter(|i| !CONTACTS.contains(i)) {
                let d = (obs[i] - row[5 + i]).abs();
                assert!(d <= 0.1, "t={t} obs[{i}] = {} vs {} (|d| = {d})", obs[i], row[5 + i]);
            }
            if CONTACTS.iter().any(|&i| obs[i] != row[5 + i]) {
                contact_mismatch += 1;
            }
        }
    }
    assert!(contact_mismatch <= 1, "{contact_mismatch} rows with other contact flags");
}

/// A scripted, varied action sequence (every joint in both directions, saturated and not).
fn script(t: usize) -> [f64; 4] {
    let x = t as f64;
    [
        (0.3 * x).sin() * 1.4,
        (0.17 * x + 1.0).cos(),
        (0.23 * x + 2.0).sin() * 0.8,
        -(0.11 * x).cos() * 1.2,
    ]
}

fn run_bits(env: &mut dyn Env) -> Vec<u64> {
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    let mut bits: Vec<u64> = obs.iter().map(|v| v.to_bits()).collect();
    for t in 0..100 {
        let s = env.step(&script(t), &mut obs).unwrap();
        bits.extend(obs.iter().map(|v| v.to_bits()));
        bits.push(s.reward.to_bits());
        bits.push(u64::from(s.done));
        if s.done {
            break;
        }
    }
    bits
}

#[test]
fn first_and_fifth_reset_give_identical_bytes() {
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let first = run_bits(&mut env);
    for _ in 0..3 {
        run_bits(&mut env);
    }
    let fifth = run_bits(&mut env);
    assert_eq!(env.resets(), 6); // construction + five resets
    assert!(first.len() > 24 * 10, "the script should run for a while");
    assert_eq!(first, fifth);
    // And a walker built elsewhere (another thread) agrees too.
    let other = std::thread::spawn(|| {
        let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
        run_bits(&mut env)
    })
    .join()
    .unwrap();
    assert_eq!(first, other);
}

#[test]
fn reward_is_the_clipped_action_penalty() {
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    for t in 0..40 {
        let a = script(t);
        let s = env.step(&a, &mut obs).unwrap();
        if s.done {
            break;
        }
        let hand: f64 = -a.iter().map(|v| v.abs().min(1.0)).sum::<f64>() / 1000.0;
        assert!((s.reward - hand).abs() <= 1e-15, "t={t}: {} vs {hand}", s.reward);
        assert!(f64::from(env.body_state(Part::Hull).x) <= env.goal_x());
    }
}

/// Out-of-range actions act (and cost) exactly as their clip to [-1, 1].
#[test]
fn actions_are_clipped_before_dynamics_and_penalty() {
    let mut a = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut b = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let (mut oa, mut ob) = ([0.0; 24], [0.0; 24]);
    a.reset(&mut oa);
    b.reset(&mut ob);
    for t in 0..30 {
        let raw = [3.0 * script(t)[0], -2.5, 7.0 * script(t)[2], 0.25];
        let clipped = raw.map(|v| v.clamp(-1.0, 1.0));
        let sa = a.step(&raw, &mut oa).unwrap();
        let sb = b.step(&clipped, &mut ob).unwrap();
        assert_eq!(sa.reward.to_bits(), sb.reward.to_bits(), "t={t}");
        assert_eq!(sa.done, sb.done);
        assert_eq!(oa.map(f64::to_bits), ob.map(f64::to_bits), "t={t}");
    }
}

#[test]
fn bad_actions_are_errors() {
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    match env.step(&[0.0; 3], &mut obs) {
        Err(EnvError::ActionLength { expected: 4, got: 3, .. }) => {}
        other => panic!("{other:?}"),
    }
    match env.step(&[0.0, f64::NAN, 0.0, 0.0], &mut obs) {
        Err(EnvError::NonFiniteAction { index: 1, .. }) => {}
        other => panic!("{other:?}"),
    }
    // An infinite action is clipped to the box, as gym's np.clip did: the same step as
    // the bound itself.
    let mut clipped = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs_clipped = [0.0; 24];
    clipped.reset(&mut obs_clipped);
    let mut fresh = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs_bound = [0.0; 24];
    fresh.reset(&mut obs_bound);
    let a = clipped.step(&[0.0, f64::NEG_INFINITY, f64::INFINITY, 0.5], &mut obs_clipped).unwrap();
    let b = fresh.step(&[0.0, -1.0, 1.0, 0.5], &mut obs_bound).unwrap();
    assert_eq!((a.reward, a.done), (b.reward, b.done));
    assert_eq!(obs_clipped, obs_bound);
    // Still usable afterwards.
    env.step(&[0.1; 4], &mut obs).unwrap();
    let bad = WalkerOptions { push_override: Some(f64::NAN), ..WalkerOptions::default() };
    assert!(BipedalWalker::new(bad).is_err());
    let bad = WalkerOptions { terrain_length: 20, ..WalkerOptions::default() };
    assert!(BipedalWalker::new(bad).is_err());
}

/// Through the registry and the episode runner, as the algorithms use it.
#[test]
fn runs_through_the_registry() {
    let cfg = EnvConfig::new("bipedal-walker", &[], None).unwrap();
    let mut runner = EpisodeRunner::new(&cfg).unwrap();
    let mut ep = Episode::default();
    let n = runner.run(&mut ConstantActor(vec![0.0; 4]), &mut ep).unwrap();
    assert_eq!(n, 100); // the zero action neither falls nor reaches the goal
    assert!(!ep.terminated);
    assert_eq!(ep.ret, 0.0);
    assert_eq!(ep.obs.len(), 100 * 24);
}
