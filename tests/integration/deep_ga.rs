//! Pins Deep GA with safe mutation: elites survive unchanged and keep their fitness, the
//! slot rule holds, every evaluation is counted, and the result does not depend on the
//! thread count.

use crate::support::run_support;

use std::path::Path;

use mctspo::algos::config::DeepGaConfig;
use mctspo::algos::deep_ga::{Evolution, evolve_observed};
use mctspo::algos::{AlgoConfig, RawSettings};
use mctspo::policy::Mutation;
use mctspo::run::recorder::{NoProgress, Recorder};
use run_support::{TestRun, curve_without_wall, run, run_spec};

fn spec(env: &str, steps: u64, threads: usize, out: &Path, s: RawSettings) -> TestRun {
    run_spec(mctspo::algos::Algo::DeepGa, env, steps, 5, threads, out, s)
}

#[test]
fn one_and_two_threads_give_the_same_curve() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = RawSettings::from_pairs(&[("population", "30"), ("truncation", "5")]);
    // 30 x 100 steps a generation; 10,050 steps end inside the 4th generation.
    let ra = run(&spec("acrobot", 10_050, 1, a.path(), s.clone()), &NoProgress).unwrap();
    let rb = run(&spec("acrobot", 10_050, 2, b.path(), s), &NoProgress).unwrap();
    assert_eq!(ra.env_steps, rb.env_steps);
    assert_eq!(ra.best_return.to_bits(), rb.best_return.to_bits());
    let rel = "acrobot/deep-ga-p30_trunc5/trial-5.csv";
    assert_eq!(curve_without_wall(&a.path().join(rel)), curve_without_wall(&b.path().join(rel)));
    // The cap is checked between evaluations: a partial generation, overshoot < 1 episode.
    assert!(ra.env_steps >= 10_050 && ra.env_steps < 10_150);
}

#[test]
fn elites_come_through_unchanged_and_slots_follow_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    let settings = RawSettings::from_pairs(&[("population", "24"), ("truncation", "6")]);
    let rs = spec("mountain-car", 24 * 100 * 6, 1, dir.path(), settings);
    let AlgoConfig::DeepGa(cfg) = rs.algo.clone() else { unreachable!() };
    let cfg: DeepGaConfig = cfg;
    let info = rs.seed_chain_info();
    let mut recorder = Recorder::start(dir.path(), info, &NoProgress).unwrap();
    let mut generations: Vec<(Vec<Vec<Mutation>>, Vec<f64>)> = Vec::new();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| {
        evolve_observed(Evolution {
            env: &rs.spec.env,
            cfg: &cfg,
            seed: 5,
            recorder: &mut recorder,
            observe: &mut |c, f| generations.push((c.to_vec(), f.to_vec())),
            resume: None,
            points: None,
        })
    })
    .unwrap();
    assert_eq!(generations.len(), 6);
    // Every individual is evaluated every generation: 6 x 24 episodes.
    assert_eq!(recorder.episodes(), 6 * 24);
    for g in generations.windows(2) {
        let (prev_chains, prev_fit) = &g[0];
        let (chains, fit) = &g[1];
        let ranked = mctspo::algos::deep_ga::rank(prev_fit);
        // Slots 0..2: the top 3 unchanged, re-evaluated to the same fitness (deterministic).
        for slot in 0..3 {
            assert_eq!(chains[slot], prev_chains[ranked[slot]]);
            assert_eq!(fit[slot], prev_fit[ranked[slot]]);
        }
        // Slots 3..5 (the rest of the top T = 6): the ranked parent plus one mutation.
        for slot in 3..6 {
            let parent = &prev_chains[ranked[slot]];
            assert_eq!(&chains[slot][..parent.len()], &parent[..]);
            assert_eq!(chains[slot].len(), parent.len() + 1);
            assert!(
                chains[slot].last().unwrap().magnitude < 0.0,
                "safe mutation steps are -0.8^j v"
            );
        }
        // Later slots: a mutated child of one of the top 6.
        let top: Vec<&Vec<Mutation>> = ranked[..6].iter().map(|&i| &prev_chains[i]).collect();
        for chain in &chains[6..] {
            let parent = &chain[..chain.len() - 1];
            assert!(top.iter().any(|t| t.as_slice() == parent));
        }
        // With elites the generation's best fitness never decreases.
        let best = |f: &[f64]| f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(best(fit) >= best(prev_fit));
    }
    // First generation: fresh initialisations (chains of length 1).
    assert!(generations[0].0.iter().all(|c| c.len() == 1));
}

#[test]
fn replay_reproduces_the_best_return() {
    let dir = tempfile::tempdir().unwrap();
    let s = RawSettings::from_pairs(&[("population", "20")]);
    let r = run(&spec("mountain-car", 8_000, 2, dir.path(), s), &NoProgress).unwrap();
    let out = mctspo::algos::replay(&r.json_path).unwrap();
    assert_eq!(out.ret.to_bits(), out.recorded.to_bits());
    assert_eq!(out.recorded.to_bits(), r.best_return.to_bits());
}
