//! Pins parallel MCTSPO (`--parallel-leaves B`): a window of one leaf is the sequential
//! search exactly, the result depends on (seed, B) and never on the thread count, and the
//! leaves in flight at once are distinct nodes.

use crate::support::run_support;

use std::path::Path;

use mctspo::algos::mctspo::runner::{SearchMode, run_mctspo_mode};
use mctspo::algos::{AlgoConfig, RawSettings};
use mctspo::run::recorder::NoProgress;
use run_support::{TestRun, curve_without_wall, read_record, run, run_spec};

fn spec(env: &str, steps: u64, threads: usize, leaves: usize, out: &Path) -> TestRun {
    let s = RawSettings::from_pairs(&[("parallel-leaves", &leaves.to_string())]);
    run_spec(mctspo::algos::Algo::Mctspo, env, steps, 4, threads, out, s)
}

#[test]
fn a_one_leaf_window_is_the_sequential_search() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = spec("mountain-car", 60_000, 1, 1, a.path());
    let AlgoConfig::Mctspo(cfg) = s.algo.clone() else { unreachable!() };
    let seq = run_mctspo_mode(&s.spec, &cfg, &NoProgress, SearchMode::Sequential).unwrap();
    let s2 = s.with_out(b.path()).spec;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let rounds =
        pool.install(|| run_mctspo_mode(&s2, &cfg, &NoProgress, SearchMode::Window(1))).unwrap();
    assert_eq!(seq.env_steps, rounds.env_steps);
    assert_eq!(seq.best_return.to_bits(), rounds.best_return.to_bits());
    let rel = "mountain-car/mctspo-k0.5_a0.5_c1.414/trial-4.csv";
    assert_eq!(curve_without_wall(&a.path().join(rel)), curve_without_wall(&b.path().join(rel)));
    let (ra, rb) = (read_record(&seq.json_path), read_record(&rounds.json_path));
    for key in ["tree_nodes", "iterations", "safe_mutations", "safe_mutation_tries", "best_policy"]
    {
        assert_eq!(ra[key], rb[key], "{key}");
    }
}

#[test]
fn four_leaves_give_the_same_curve_on_one_and_two_threads() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let one = run(&spec("acrobot", 40_000, 1, 4, a.path()), &NoProgress).unwrap();
    let two = run(&spec("acrobot", 40_000, 2, 4, b.path()), &NoProgress).unwrap();
    assert_eq!(one.env_steps, two.env_steps);
    let rel = "acrobot/mctspo-k0.5_a0.5_c1.414_pl4/trial-4.csv";
    assert_eq!(curve_without_wall(&a.path().join(rel)), curve_without_wall(&b.path().join(rel)));
    let (ra, rb) = (read_record(&one.json_path), read_record(&two.json_path));
    assert_eq!(ra["config"]["parallel_leaves"], 4);
    for key in ["tree_nodes", "iterations", "safe_mutations", "best_policy", "best_return"] {
        assert_eq!(ra[key], rb[key], "{key}");
    }
    // The cap holds for the window too: less than one episode past the budget.
    assert!(one.env_steps >= 40_000 && one.env_steps < 40_100);
    // Replay works on a parallel run's record.
    let out = mctspo::algos::replay(&one.json_path).unwrap();
    assert_eq!(out.ret.to_bits(), out.recorded.to_bits());
}

#[test]
fn the_leaves_in_flight_are_distinct_nodes() {
    use mctspo::algos::mctspo::node_worker::NodeWorker;
    use mctspo::algos::mctspo::parallel_leaves::{
        WindowHooks, WindowScratch, WindowSearch, run_window,
    };
    use mctspo::algos::mctspo::policy_evaluator::EvaluationState;
    use mctspo::algos::mctspo::search::SearchParams;
    use mctspo::algos::mctspo::tree::{NodeId, Tree};
    use mctspo::algos::parallel::Workers;
    use mctspo::policy::{Activation, MlpShape};
    use mctspo::run::recorder::Recorder;

    let dir = tempfile::tempdir().unwrap();
    let s = spec("acrobot", 30_000, 2, 4, dir.path());
    let shape = MlpShape::paper(6, 1, Activation::Relu).unwrap();
    let info = s.seed_chain_info();
    let mut recorder = Recorder::start(dir.path(), info, &NoProgress).unwrap();
    let mut state = EvaluationState::new(shape.clone(), &mut recorder, 4, 1.0, 1 << 24);
    let mut tree = Tree::new(4, 0.0);
    let params = SearchParams { k: 0.5, alpha: 0.5, c: 1.414 };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut scratch = WindowScratch::default();
    let mut full_windows = 0;
    let workers = pool
        .install(|| Workers::for_current_pool(|| NodeWorker::new(&s.spec.env, &shape)))
        .unwrap();
    let mut own = NodeWorker::new(&s.spec.env, &shape).unwrap();
    let mut on_leaf = |leaf: NodeId, pending: &[NodeId], _: &EvaluationState<'_, '_>, t: &Tree| {
        assert!(t.is_evaluated(leaf));
        let mut all = pending.to_vec();
        all.push(leaf);
        all.sort();
        all.dedup();
        assert_eq!(all.len(), pending.len() + 1, "a node in flight twice: {leaf:?} {pending:?}");
        assert!(pending.iter().all(|&p| !t.is_evaluated(p)));
        full_windows += usize::from(pending.len() == 3);
    };
    let window =
        WindowSearch { params, pool: &pool, workers: &workers, width: 4, max_leaf_steps: 100 };
    let hooks = WindowHooks { on_leaf: &mut on_leaf, safe_point: &mut |_, _, _| Ok(()) };
    let evaluated =
        run_window(&mut tree, &window, &mut state, &mut own, &mut scratch, hooks, None).unwrap();
    assert_eq!(evaluated as usize, tree.len());
    // Once the tree has grown, the window stays full.
    assert!(full_windows > 100, "{full_windows}");
    // With nothing in flight, every visit count is consistent: N(root) = sum of its
    // edges' counts (each descent through an edge counted once, blocked ones undone).
    let edge_sum: u32 = tree.children(NodeId::ROOT).map(|c| tree.edge_visits(c)).sum();
    assert_eq!(tree.visits(NodeId::ROOT), edge_sum);
}

#[test]
fn the_window_keeps_the_cap_rule_exactly() {
    // Nominal counting charges every episode one horizon (100), so the cap rule fixes the
    // total: episode i runs iff 100 i < budget, whatever B is. Refills count too, and a
    // refill may run only once the leaves in flight before it are certain to fit.
    for budget in [1_050u64, 2_001, 3_399, 4_700, 6_250, 8_899] {
        for leaves in [1usize, 3, 4] {
            let dir = tempfile::tempdir().unwrap();
            let s = spec("mountain-car", budget, 2, leaves, dir.path());
            let summary = run(&s, &NoProgress).unwrap();
            assert_eq!(summary.env_steps, budget.div_ceil(100) * 100, "budget {budget} B {leaves}");
        }
    }
}
