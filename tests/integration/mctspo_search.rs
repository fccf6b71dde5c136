//! Pins MCTSPO end to end on the real tasks: a run is a pure function of its seed (same
//! curve bytes, wall time aside), `replay` rebuilds the recorded best policy and gets
//! exactly the recorded return, and the faithful search reaches MountainCar's goal.

use crate::support::run_support;

use std::path::Path;

use mctspo::algos::RawSettings;
use mctspo::run::recorder::NoProgress;
use run_support::{TestRun, curve_without_wall, run, run_spec};

fn spec(env: &str, steps: u64, seed: u32, out: &Path, settings: RawSettings) -> TestRun {
    run_spec(mctspo::algos::Algo::Mctspo, env, steps, seed, 1, out, settings)
}

#[test]
fn same_seed_same_curve_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let sa = run(&spec("acrobot", 20_000, 7, a.path(), RawSettings::new()), &NoProgress).unwrap();
    let sb = run(&spec("acrobot", 20_000, 7, b.path(), RawSettings::new()), &NoProgress).unwrap();
    assert_eq!(sa.env_steps, sb.env_steps);
    assert_eq!(sa.best_return.to_bits(), sb.best_return.to_bits());
    let rel = "acrobot/mctspo-k0.5_a0.5_c1.414/trial-7.csv";
    assert_eq!(curve_without_wall(&a.path().join(rel)), curve_without_wall(&b.path().join(rel)));
    // A different seed searches differently.
    let c = tempfile::tempdir().unwrap();
    run(&spec("acrobot", 20_000, 8, c.path(), RawSettings::new()), &NoProgress).unwrap();
    let rel8 = "acrobot/mctspo-k0.5_a0.5_c1.414/trial-8.csv";
    assert_ne!(
        curve_without_wall(&a.path().join(rel)).replace(",7,", ","),
        curve_without_wall(&c.path().join(rel8)).replace(",8,", ",")
    );
}

#[test]
fn the_budget_is_a_cap_checked_between_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let s =
        run(&spec("mountain-car", 1_050, 0, dir.path(), RawSettings::new()), &NoProgress).unwrap();
    // Episodes are at most 100 steps: the run stops at the first episode boundary at or
    // past the cap, so it overshoots by less than one episode.
    assert!(s.env_steps >= 1_050 && s.env_steps < 1_150, "{}", s.env_steps);
}

#[test]
fn replay_equals_the_record_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let s =
        run(&spec("mountain-car", 30_000, 3, dir.path(), RawSettings::new()), &NoProgress).unwrap();
    let out = crate::support::mctspo().arg("replay").arg(&s.json_path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.lines().next().unwrap(), format!("return={}", s.best_return));
    // A tampered record no longer replays to its best_return: exit 1.
    let text = std::fs::read_to_string(&s.json_path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["best_return"] = serde_json::json!(s.best_return + 0.5);
    let tampered = dir.path().join("tampered.json");
    std::fs::write(&tampered, serde_json::to_string(&v).unwrap()).unwrap();
    let out = crate::support::mctspo().arg("replay").arg(&tampered).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn reaches_the_mountain_car_goal() {
    // Seed 2 first reached the goal at 11,475 env steps when measured, so it runs first
    // at 40,000. Another CPU may take another sgemm path (other floats in safe mutation,
    // so another search): then seeds 3 and 4 get 350,000 steps each (all of seeds 0-9
    // succeeded within 325,000 when measured). The faithful search must succeed in one.
    let tries = [(2, 40_000), (3, 350_000), (4, 350_000)];
    let mut seen = Vec::new();
    for (seed, steps) in tries {
        let dir = tempfile::tempdir().unwrap();
        let s =
            run(&spec("mountain-car", steps, seed, dir.path(), RawSettings::new()), &NoProgress)
                .unwrap();
        if s.best_return >= 0.9 {
            return;
        }
        seen.push((seed, steps, s.best_return));
    }
    panic!("no seed reached the goal: {seen:?}");
}

#[test]
fn records_say_what_ran() {
    let dir = tempfile::tempdir().unwrap();
    let settings = RawSettings::from_pairs(&[("q0", "neg-inf")]);
    let s = run(&spec("acrobot", 5_000, 1, dir.path(), settings), &NoProgress).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&s.json_path).unwrap()).unwrap();
    assert_eq!(v["status"], "complete");
    assert_eq!(v["config_label"], "k0.5_a0.5_c1.414_q0neg-inf");
    assert_eq!(v["config"]["q0"], "neg-inf");
    assert_eq!(v["config"]["candidate_point"], "parent");
    assert_eq!(v["config"]["y_goal"], 1.999);
    assert_eq!(v["env_steps"].as_u64().unwrap(), s.env_steps);
    // One rollout per iteration plus refills: every episode is counted.
    assert!(v["episodes"].as_u64().unwrap() >= v["iterations"].as_u64().unwrap());
    assert!(v["best_policy"]["chain"].is_array());
}

/// A sequential evaluator on acrobot (seed 0, Dmax 1) writing its record into `dir`.
fn acrobot_recorder(dir: &Path) -> mctspo::run::recorder::Recorder<'static> {
    let env = mctspo::envs::EnvConfig::new("acrobot", &[], None).unwrap();
    let algo = mctspo::algos::AlgoConfig::new(
        mctspo::algos::Algo::Mctspo,
        env.spec.family,
        &Default::default(),
    )
    .unwrap();
    let spec = mctspo::run::RunSpec {
        env,
        steps: 1_000_000,
        count: mctspo::run::recorder::Count::Nominal,
        seed: 0,
        trial: 0,
        threads: 1,
        out: dir.to_path_buf(),
        checkpoint_every: None,
    };
    let info = mctspo::algos::mctspo::runner::run_info(&spec, &algo);
    mctspo::run::recorder::Recorder::start(dir, info, &mctspo::run::recorder::NoProgress).unwrap()
}

fn acrobot_evaluator<'r, 'p>(
    recorder: &'r mut mctspo::run::recorder::Recorder<'p>,
) -> mctspo::algos::mctspo::policy_evaluator::PolicyEvaluator<'r, 'p> {
    use mctspo::algos::mctspo::node_worker::NodeWorker;
    use mctspo::algos::mctspo::policy_evaluator::{EvaluationState, PolicyEvaluator};
    let env = mctspo::envs::EnvConfig::new("acrobot", &[], None).unwrap();
    let shape = mctspo::policy::MlpShape::paper(6, 1, mctspo::policy::Activation::Relu).unwrap();
    let state = EvaluationState::new(shape.clone(), recorder, 0, 1.0, 1 << 24);
    PolicyEvaluator::new(state, NodeWorker::new(&env, &shape).unwrap())
}

#[test]
fn an_empty_buffer_is_refilled_with_one_counted_episode() {
    use mctspo::algos::mctspo::search::Evaluator;
    use mctspo::algos::mctspo::tree::{NodeId, Tree, TreeAction};
    let dir = tempfile::tempdir().unwrap();
    let mut recorder = acrobot_recorder(dir.path());
    let mut ev = acrobot_evaluator(&mut recorder);
    let mut tree = Tree::new(4, 0.0);
    let mut seeds = vec![0u32; 4];
    Evaluator::evaluate(&mut ev, &tree, NodeId::ROOT, &mut seeds).unwrap();
    // The root's candidates are initialisations: magnitude Dmax, nothing computed.
    let action = Evaluator::candidate(&mut ev, &tree, NodeId::ROOT, seeds[3]).unwrap();
    assert_eq!(action, TreeAction { seed: seeds[3], magnitude: 1.0 });
    let child = tree.add_child(NodeId::ROOT, action);
    Evaluator::evaluate(&mut ev, &tree, child, &mut seeds).unwrap();
    let (episodes, steps) = (ev.state.recorder().episodes(), ev.state.recorder().env_steps());
    assert_eq!(episodes, 2);
    assert!(Evaluator::refill(&mut ev, &tree, child, &mut seeds).unwrap());
    // One more episode of the node's policy: the same 100 steps (acrobot's horizon).
    assert_eq!(ev.state.recorder().episodes(), episodes + 1);
    assert_eq!(ev.state.recorder().env_steps(), steps + 100);
    // Safe-mutation candidates: negative magnitudes, computed when taken; no episode
    // is counted for them.
    for &seed in &seeds {
        assert!(Evaluator::candidate(&mut ev, &tree, child, seed).unwrap().magnitude < 0.0);
    }
    assert_eq!(ev.state.candidate_stats.mutations, 4);
    // The root refills without sampling.
    assert!(Evaluator::refill(&mut ev, &tree, NodeId::ROOT, &mut seeds).unwrap());
    assert_eq!(ev.state.recorder().episodes(), episodes + 1);
}

#[test]
fn a_candidate_computed_when_taken_is_the_one_computed_with_its_siblings() {
    use mctspo::algos::mctspo::descent::store_candidates;
    use mctspo::algos::mctspo::episode_store::EpisodeStore;
    use mctspo::algos::mctspo::search::Evaluator;
    use mctspo::algos::mctspo::tree::{NodeId, Tree};
    use mctspo::algos::safe_mutation::{
        ParentBatch, SafeMutationWorkspace, safe_mutation_magnitudes,
    };
    for store_bytes in [usize::MAX, 1] {
        let dir = tempfile::tempdir().unwrap();
        let mut recorder = acrobot_recorder(dir.path());
        let mut ev = acrobot_evaluator(&mut recorder);
        // 1 byte: every episode but the newest is dropped, so candidates rerun parents.
        ev.state.episodes = EpisodeStore::new(store_bytes);
        let mut tree = Tree::new(4, 0.0);
        let mut seeds = vec![0u32; 4];
        Evaluator::evaluate(&mut ev, &tree, NodeId::ROOT, &mut seeds).unwrap();
        let a = Evaluator::candidate(&mut ev, &tree, NodeId::ROOT, seeds[0]).unwrap();
        let child = tree.add_child(NodeId::ROOT, a);
        Evaluator::evaluate(&mut ev, &tree, child, &mut seeds).unwrap();
        store_candidates(&mut tree, child, &seeds);
        // All four at once, at the child's evaluation, on its episode (the old order).
        let shape = ev.state.shape().clone();
        let mut params = vec![0.0f32; shape.num_params()];
        mctspo::algos::mctspo::policy_evaluator::rebuild_from_root(
            &shape,
            &tree,
            child,
            &mut params,
        )
        .unwrap();
        let batch = ParentBatch::from_episode(ev.worker.episode());
        let eager = safe_mutation_magnitudes(
            &shape,
            &params,
            &batch,
            &seeds,
            1.0,
            &mut SafeMutationWorkspace::new(),
        )
        .unwrap();
        // Another node evaluated in between evicts the child's episode from a 1-byte store.
        let b = Evaluator::candidate(&mut ev, &tree, NodeId::ROOT, seeds[1]).unwrap();
        let other = tree.add_child(NodeId::ROOT, b);
        let mut other_seeds = vec![0u32; 4];
        Evaluator::evaluate(&mut ev, &tree, other, &mut other_seeds).unwrap();
        for expected in eager.iter().rev() {
            let seed = tree_pop(&mut tree, child);
            let got = Evaluator::candidate(&mut ev, &tree, child, seed).unwrap();
            assert_eq!(
                (got.seed, got.magnitude.to_bits()),
                (expected.seed, expected.magnitude.to_bits())
            );
        }
        let reruns = ev.state.episodes.stats.reruns;
        assert_eq!(reruns > 0, store_bytes == 1, "reruns {reruns} with a store of {store_bytes}");
    }
}

/// Pops `node`'s next candidate seed as widening does.
fn tree_pop(
    tree: &mut mctspo::algos::mctspo::tree::Tree,
    node: mctspo::algos::mctspo::tree::NodeId,
) -> u32 {
    mctspo::algos::mctspo::descent::pop_or_refill(tree, node, |_, _| panic!("four were stored"))
        .unwrap()
        .unwrap()
}

#[test]
fn a_search_whose_episodes_are_dropped_and_rerun_gives_the_same_tree() {
    use mctspo::algos::mctspo::episode_store::EpisodeStore;
    use mctspo::algos::mctspo::search::{SearchParams, SearchScratch, iterate};
    use mctspo::algos::mctspo::tree::Tree;
    let params = SearchParams { k: 0.8, alpha: 0.8, c: 1.414 };
    let search = |store_bytes: usize| {
        let dir = tempfile::tempdir().unwrap();
        let mut recorder = acrobot_recorder(dir.path());
        let mut ev = acrobot_evaluator(&mut recorder);
        ev.state.episodes = EpisodeStore::new(store_bytes);
        let mut tree = Tree::new(4, 0.0);
        let mut scratch = SearchScratch::default();
        for _ in 0..400 {
            iterate(&mut tree, &params, &mut ev, &mut scratch).unwrap();
        }
        let best = ev.state.best_node().map(|n| tree.path_actions(n));
        let stats =
            (ev.state.candidate_stats, ev.state.rebuild_steps, ev.state.episodes.stats.reruns);
        (format!("{:?}", tree_summary(&tree)), best, stats, ev.state.recorder().env_steps())
    };
    let (kept, dropped) = (search(usize::MAX), search(20_000));
    assert_eq!(kept.0, dropped.0);
    assert_eq!(kept.1, dropped.1);
    assert_eq!((kept.2.0, kept.2.1, kept.3), (dropped.2.0, dropped.2.1, dropped.3));
    assert_eq!(kept.2.2, 0, "a store of every episode reruns none");
    assert!(dropped.2.2 > 0, "a 20 kB store reruns some");
}

/// Every node's path of actions (bits) and value, in arena order.
fn tree_summary(tree: &mctspo::algos::mctspo::tree::Tree) -> Vec<(Vec<(u32, u32)>, u64)> {
    tree.node_ids()
        .map(|n| {
            let path =
                tree.path_actions(n).iter().map(|a| (a.seed, a.magnitude.to_bits())).collect();
            (path, tree.value(n).to_bits())
        })
        .collect()
}
