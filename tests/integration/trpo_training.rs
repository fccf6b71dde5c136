//! TRPO end to end on the dense-reward point task of `trpo_support`: it learns, it counts
//! steps by the batch and budget rules, its results do not depend on the thread count,
//! and `replay` re-samples the recorded best episode exactly.

use crate::support::trpo_support;

use std::fs;
use std::path::Path;

use mctspo::algos::trpo::{self, EnvFactory, RunOutput, TrpoRun, run_with_env};
use mctspo::envs::{Env, EnvError};
use mctspo::run::recorder::NoProgress;
use serde_json::{Map, Value};
use trpo_support::*;

fn run(
    dir: &Path,
    make_env: EnvFactory,
    batch: usize,
    budget: u64,
    seed: u32,
    threads: usize,
) -> TrpoRun {
    let cfg = trpo_config(batch, 0.1);
    pool(threads).install(|| {
        run_with_env(
            make_env,
            HORIZON,
            &cfg,
            run_info(budget, seed, threads),
            RunOutput { dir, checkpoints: no_checkpoints(dir) },
            &NoProgress,
            Map::new(),
        )
        .unwrap()
    })
}

/// Checkpoints off: these runs are never stopped.
fn no_checkpoints(dir: &Path) -> mctspo::run::checkpoint_file::Checkpointer {
    mctspo::run::checkpoint_file::Checkpointer::new(dir.join("unused.ckpt"), [0; 32], None)
}

fn record(run: &TrpoRun) -> Value {
    serde_json::from_str(&fs::read_to_string(&run.summary.json_path).unwrap()).unwrap()
}

#[test]
fn trpo_raises_the_return_on_a_dense_reward_task() {
    let dir = tempfile::tempdir().unwrap();
    let make_env = || point_env(false);
    // 12 iterations of 1000 steps (20 episodes of 50).
    let r = run(dir.path(), &make_env, 1000, 12_000, 0, 2);
    let its = &r.iterations;
    assert_eq!(its.len(), 12);
    let first = its[0].mean_return;
    let last4 = its[its.len() - 4..].iter().map(|it| it.mean_return).sum::<f64>() / 4.0;
    // The initial policy (mean near 0, std 1) does about as well as standing still (-50).
    // The noisy batches of the last 4 iterations must close at least a third of the gap
    // to the best possible return (-4.5).
    let gap = BEST_RETURN - STAND_STILL_RETURN;
    assert!(first < STAND_STILL_RETURN + 0.1 * gap, "first batch {first}");
    assert!(last4 > STAND_STILL_RETURN + gap / 3.0, "returns {first} -> {last4}");
    for it in &its[..its.len() - 1] {
        let s = it.step.as_ref().unwrap();
        if s.accepted {
            assert!(s.kl <= 0.1 && s.kl > 0.0, "iteration {}: KL {}", it.iteration, s.kl);
            assert!(s.loss_after < s.loss_before);
        }
    }
    assert!(r.summary.best_return >= last4);
    assert!(r.summary.best_return <= BEST_RETURN + 1e-9);
}

#[test]
fn batches_and_the_budget_follow_the_counting_rules() {
    let dir = tempfile::tempdir().unwrap();
    let make_env = || point_env(true);
    // Episodes end early at the goal, so batches take varied numbers of episodes.
    let (batch, budget) = (300, 2_000);
    let r = run(dir.path(), &make_env, batch, budget, 5, 2);
    let mut total = 0;
    for (k, it) in r.iterations.iter().enumerate() {
        assert_eq!(it.iteration, k as u64);
        total += it.env_steps;
        let limit = (batch as u64).min(budget - (total - it.env_steps));
        // The batch (or the rest of the budget) is reached, and the last episode started
        // below the limit, so it overshoots by less than one horizon.
        assert!(it.env_steps >= limit && it.env_steps < limit + HORIZON as u64, "{it:?}");
    }
    assert_eq!(total, r.summary.env_steps);
    assert!(total >= budget && total < budget + HORIZON as u64);
    // The last batch is not followed by an update; every other one is.
    assert!(r.iterations.last().unwrap().step.is_none());
    assert!(r.iterations[..r.iterations.len() - 1].iter().all(|it| it.step.is_some()));
    let rec = record(&r);
    assert_eq!(rec["status"], "complete");
    assert_eq!(rec["env_steps"], total);
    assert_eq!(rec["iterations"], r.iterations.len());
}

/// The iteration statistics without wall-clock fields.
fn results(r: &TrpoRun) -> Vec<String> {
    r.iterations
        .iter()
        .map(|it| {
            let s = it
                .step
                .as_ref()
                .map(|s| (s.loss_before, s.loss_after, s.kl, s.accepted, s.tries, s.step_size));
            format!("{} {} {} {:?} {s:?}", it.episodes, it.env_steps, it.mean_return, it.iteration)
        })
        .collect()
}

fn curve_without_wall_time(r: &TrpoRun) -> Vec<String> {
    let csv = fs::read_to_string(r.summary.json_path.with_extension("csv")).unwrap();
    csv.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string()).collect()
}

#[test]
fn the_curve_is_identical_with_one_and_two_threads() {
    let make_env = || point_env(true);
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // Several waves per batch, several chunks per surrogate pass.
    let r1 = run(d1.path(), &make_env, 700, 5_000, 3, 1);
    let r2 = run(d2.path(), &make_env, 700, 5_000, 3, 2);
    assert!(r1.iterations.iter().any(|it| it.episodes > 14), "some batch needs a second wave");
    assert_eq!(results(&r1), results(&r2));
    let (c1, c2) = (curve_without_wall_time(&r1), curve_without_wall_time(&r2));
    assert!(c1.len() > 2);
    assert_eq!(c1, c2);
    assert_eq!(r1.summary.best_return, r2.summary.best_return);
    let side = |r: &TrpoRun| fs::read(r.summary.json_path.with_file_name("trial-3.params.bin"));
    assert_eq!(side(&r1).unwrap(), side(&r2).unwrap());
    let (j1, j2) = (record(&r1), record(&r2));
    assert_eq!(j1["best_policy"], j2["best_policy"]);
    assert_eq!(j1["final_log_std"], j2["final_log_std"]);
}

#[test]
fn replay_reproduces_the_best_return_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let make_env = || point_env(false);
    let r = run(dir.path(), &make_env, 500, 4_000, 7, 2);
    let rec = mctspo::run::recorder::RunRecord::read(&r.summary.json_path).unwrap();
    assert!(matches!(
        &rec.best_policy,
        Some(mctspo::run::recorder::BestPolicy::ParamsFile { params_file, .. }) if params_file == "trial-7.params.bin"
    ));
    let side = r.summary.json_path.with_file_name("trial-7.params.bin");
    // Little-endian f32 of the 1 -> 128 -> 64 -> 32 -> 1 network plus one log-std.
    let n_params = 128 + 128 + 128 * 64 + 64 + 64 * 32 + 32 + 32 + 1 + 1;
    assert_eq!(fs::metadata(&side).unwrap().len(), 4 * n_params);
    let out = trpo::replay_with_env(&r.summary.json_path, &rec, &make_env, HORIZON).unwrap();
    assert_eq!(out.ret, r.summary.best_return);
    assert_eq!(out.recorded, r.summary.best_return);
    let mean = out.mean_policy_return.unwrap();
    assert!(mean.is_finite() && mean <= BEST_RETURN + 1e-9);

    // A side file of the wrong size is an error naming it, not a panic.
    fs::write(&side, [0u8; 12]).unwrap();
    let e = trpo::replay_with_env(&r.summary.json_path, &rec, &make_env, HORIZON).unwrap_err();
    assert!(e.to_string().contains("trial-7.params.bin"), "{e}");
    // So is a record whose noise stream is not this build's.
    let mut other = rec.clone();
    other.identity.noise = Value::String("another generator".into());
    assert!(trpo::replay_with_env(&r.summary.json_path, &other, &make_env, HORIZON).is_err());
}

#[test]
fn a_failing_env_is_an_error_not_a_panic() {
    struct Broken;
    impl Env for Broken {
        fn behaviour(&self, _: &mut Vec<f64>) {}
        fn obs_dim(&self) -> usize {
            1
        }
        fn act_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, obs: &mut [f64]) {
            obs[0] = 0.0;
        }
        fn step(&mut self, _a: &[f64], _o: &mut [f64]) -> Result<mctspo::envs::Step, EnvError> {
            Err(EnvError::Engine("broken on purpose".into()))
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let make_env = || -> Result<Box<dyn Env>, EnvError> { Ok(Box::new(Broken)) };
    let cfg = trpo_config(100, 0.1);
    let e = pool(2)
        .install(|| {
            run_with_env(
                &make_env,
                10,
                &cfg,
                run_info(1000, 0, 2),
                RunOutput { dir: dir.path(), checkpoints: no_checkpoints(dir.path()) },
                &NoProgress,
                Map::new(),
            )
        })
        .unwrap_err();
    assert!(e.to_string().contains("broken on purpose"), "{e}");
}

#[test]
fn the_bench_splits_an_iteration_into_fractions() {
    let make_env = || point_env(false);
    let cfg = trpo_config(500, 0.1);
    let t = mctspo::algos::trpo::bench::measure(&make_env, HORIZON, &cfg, 0.0).unwrap();
    assert_eq!(t.iterations, 1);
    assert_eq!(t.env_steps, 500);
    let shares = [t.sampling_share(), t.baseline_share(), t.cg_share(), t.linesearch_share()];
    assert!(shares.iter().all(|s| (0.0..=1.0).contains(s)), "{shares:?}");
    assert!(shares.iter().sum::<f64>() <= 1.0 + 1e-9);
    // Multiply-adds from the layer sizes: one forward per sampled row; in the update the
    // forward at theta_old, the gradient (one pass), two passes per Fisher-vector product,
    // one forward per line-search candidate, and the sensitivities' backward products
    // (the hidden-to-hidden layers, once per action dim).
    let net = mctspo::policy::gaussian_mlp::GaussianMlp::trpo(1, 1);
    let per_row = net.macs_per_row() as u64;
    let passes = 1 + 1 + 1 + 2 * t.fisher_products + t.tries;
    let back = 128 * 64 + 64 * 32;
    assert_eq!(t.policy_macs, 500 * (per_row * passes + back));
    let line = mctspo::algos::trpo::bench::line("point", &t, 10.0);
    assert!(line.starts_with("bench=trpo env=point sampling_share="), "{line}");
    for key in [
        "baseline_share=",
        "cg_share=",
        "linesearch_share=",
        "steps_per_s=",
        "policy_gflops=",
        "batched_gflops=10.00",
        "gemm_efficiency=",
    ] {
        assert!(line.contains(key), "{line}");
    }
}

#[test]
fn record_floats_parse_back_bit_for_bit() {
    // `replay` compares the rerun's return with the record's `best_return` exactly, so
    // the JSON must give back every f64 it was written with (serde_json's
    // `float_roundtrip`; without it about one random return in eight comes back off by an
    // ulp).
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20_000 {
        let x: f64 = -rng.random_range(0.0..200.0);
        let v: Value = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
        assert_eq!(v.as_f64(), Some(x));
    }
}
