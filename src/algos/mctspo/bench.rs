//! `bench --what mctspo`: where an MCTSPO run's time goes, and what a tree node costs.
//!
//! - `overhead_share`: after a warm-up that grows the tree to at least 1,000 nodes, the
//!   share of wall time outside rollouts (env steps + single-step forwards) and safe
//!   mutation (JVP and line-search passes): tree walks, parameter rebuilds, the cache,
//!   recording. `rollout_share`, `rerun_share` (uncharged reruns of parents whose stored
//!   episode was dropped) and `safe_mutation_share` are the rest, over the same phase.
//! - `candidates_drawn`, `candidates_computed`, `candidates_used`: over the whole run,
//!   the candidate seeds drawn (`n_ca` per evaluation or refill), the safe mutations
//!   computed, and the candidates that became children (every node but the root; the
//!   root's `root_children` are initialisations, computed by nothing).
//!   `episode_store_hits` and `episode_reruns` say where each computed candidate read its
//!   parent's episode; `episode_store_peak_bytes` the most the store held.
//! - `bytes_per_node`: heap bytes held by the tree (both arenas, by capacity) after
//!   50,000 iterations of the real search code driven by a synthetic evaluator, divided
//!   by the node count (the parameter cache excluded).
//! - `steps_per_s`: env steps per second of the measured phase.
//! - `window_*`: the window search (`--parallel-leaves 4`) run from a fresh tree for
//!   about `seconds` of work, on 1 and on 2 worker threads (the same search, so the same
//!   work: `window_speedup_2` is their wall-time ratio). `window_serial_share` is the
//!   coordinator's own time (selection, rebuilds of parents, refills, recording,
//!   backups) over all the work done at 1 thread, coordinator plus leaf tasks;
//!   `window_amdahl_{4,8,16}` what Amdahl's law gives from it at 4, 8 and 16 threads
//!   with a window as wide.
//! - `checkpoint_*`: the checkpoint of a tree of 100,000 synthetic iterations (about
//!   1e5 nodes) with the measured run's recorder and evaluation state: its size, the
//!   time to encode and write it atomically (fsync included), and to read it back.

use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::MctspoConfig;
use super::node_worker::NodeWorker;
use super::parallel_leaves::{
    WindowHooks, WindowScratch, WindowSearch, WindowTimes, run_window, window_order_speedup,
};
use super::policy_evaluator::{
    DEFAULT_CACHE_BYTES, EvaluationSnapshot, EvaluationState, PolicyEvaluator,
};
use super::runner::MctspoState;
use super::search::{Evaluator, Iteration, SearchParams, SearchScratch, iterate};
use super::tree::{NodeId, Tree, TreeAction};
use crate::algos::bench_error::BenchError;
use crate::algos::parallel::Workers;
use crate::algos::run_algorithm::Configured;
use crate::algos::settings::RawSettings;
use crate::envs::EnvConfig;
use crate::policy::MlpShape;
use crate::rollout::EpisodeRunner;
use crate::run::checkpoint_file::{Checkpointer, build_id, decode};
use crate::run::driver::SavedRun;
use crate::run::recorder::{NoProgress, Recorder, RecorderState};
use crate::run::{RunError, RunSpec};

/// Random values and seeds: drives the real tree code without policies or envs.
pub struct SyntheticEvaluator {
    rng: ChaCha8Rng,
}

impl SyntheticEvaluator {
    /// An evaluator whose values are drawn from a ChaCha8 stream seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SyntheticEvaluator { rng: ChaCha8Rng::seed_from_u64(seed) }
    }
    fn fill(&mut self, out: &mut [u32]) {
        for s in out {
            *s = self.rng.random();
        }
    }
}

impl Evaluator for SyntheticEvaluator {
    fn evaluate(&mut self, _: &Tree, _: NodeId, out: &mut [u32]) -> Result<Option<f64>, RunError> {
        self.fill(out);
        Ok(Some(self.rng.random::<f64>() - 0.9))
    }
    fn refill(&mut self, _: &Tree, _: NodeId, out: &mut [u32]) -> Result<bool, RunError> {
        self.fill(out);
        Ok(true)
    }
    fn candidate(&mut self, _: &Tree, _: NodeId, seed: u32) -> Result<TreeAction, RunError> {
        Ok(TreeAction { seed, magnitude: -self.rng.random::<f32>() })
    }
}

/// The tree after `iterations` synthetic iterations at k = alpha = 0.5.
fn synthetic_tree(iterations: usize) -> Tree {
    let mut tree = Tree::new(4, 0.0);
    let mut ev = SyntheticEvaluator::new(1);
    let mut scratch = SearchScratch::default();
    let params = SearchParams { k: 0.5, alpha: 0.5, c: 1.414 };
    for _ in 0..iterations {
        iterate(&mut tree, &params, &mut ev, &mut scratch)
            .expect("synthetic evaluation cannot fail");
    }
    tree
}

/// Heap bytes per node after `iterations` synthetic iterations at k = alpha = 0.5.
pub(crate) fn bytes_per_node(iterations: usize) -> (f64, usize) {
    let tree = synthetic_tree(iterations);
    (tree.heap_bytes() as f64 / tree.len() as f64, tree.len())
}

/// Size, write and read seconds of a checkpoint with a tree of `iterations` synthetic
/// iterations.
fn checkpoint_cost(
    recorder: RecorderState,
    evaluation: EvaluationSnapshot,
    iterations: usize,
    dir: &std::path::Path,
) -> Result<(usize, usize, f64, f64), BenchError> {
    let tree = synthetic_tree(iterations);
    let nodes = tree.len();
    let state = SavedRun {
        recorder,
        algorithm: MctspoState::sequential(tree, evaluation, iterations as u64),
    };
    let hash = [0u8; 32];
    let mut ck = Checkpointer::new(dir.join("bench.ckpt"), hash, Some(Duration::from_secs(1)));
    ck.save(&state).map_err(|e| BenchError::Run(e.to_string()))?;
    let t0 = Instant::now();
    let bytes = std::fs::read(ck.path()).map_err(|e| BenchError::Run(e.to_string()))?;
    let back: SavedRun<MctspoState> =
        decode(&bytes, &build_id(), &hash).map_err(|e| BenchError::Run(e.to_string()))?;
    let read_s = t0.elapsed().as_secs_f64();
    drop(back);
    Ok((nodes, ck.last_bytes, ck.last_write_s, read_s))
}

/// One window search of `width` leaves on `threads` workers from a fresh tree, to a
/// budget of `steps`: where its time went, and its wall seconds.
fn window_phase(
    config: &EnvConfig,
    cfg: &MctspoConfig,
    shape: &MlpShape,
    steps: u64,
    width: usize,
    threads: usize,
) -> Result<(WindowTimes, Vec<Duration>, f64), BenchError> {
    let run = |e: RunError| BenchError::Run(e.to_string());
    let algo = Configured::<super::runner::MctspoAlgorithm>::new(cfg);
    let out =
        std::env::temp_dir().join(format!("mctspo-bench-window-{}-{threads}", std::process::id()));
    let spec = RunSpec::for_bench(config, steps, &out);
    let runner = EpisodeRunner::new(config)?;
    let horizon = runner.horizon() as u64;
    let mut recorder = Recorder::start(&out, super::runner::run_info(&spec, &algo), &NoProgress)
        .map_err(|e| run(e.into()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BenchError::Run(e.to_string()))?;
    let workers = pool
        .install(|| Workers::for_current_pool(|| NodeWorker::new(config, shape)))
        .map_err(run)?;
    let mut own = NodeWorker::from_runner(runner, shape);
    let mut state =
        EvaluationState::new(shape.clone(), &mut recorder, 0, cfg.dmax, DEFAULT_CACHE_BYTES);
    let mut tree = Tree::new(cfg.n_ca, cfg.q0.value());
    let mut scratch = WindowScratch::default();
    scratch.task_log = Some(Vec::new());
    let search = WindowSearch {
        params: SearchParams { k: cfg.k, alpha: cfg.alpha, c: cfg.c },
        pool: &pool,
        workers: &workers,
        width,
        max_leaf_steps: horizon,
    };
    let hooks = WindowHooks { on_leaf: &mut |_, _, _, _| {}, safe_point: &mut |_, _, _| Ok(()) };
    let t0 = Instant::now();
    let searched = run_window(&mut tree, &search, &mut state, &mut own, &mut scratch, hooks, None);
    let wall = t0.elapsed().as_secs_f64();
    drop(state);
    drop(recorder);
    let _ = std::fs::remove_dir_all(&out);
    searched.map_err(run)?;
    Ok((scratch.times, scratch.task_log.unwrap_or_default(), wall))
}

pub(crate) fn bench_mctspo(config: &EnvConfig, seconds: f64) -> Result<String, BenchError> {
    let run = |e: RunError| BenchError::Run(e.to_string());
    let cfg = &MctspoConfig::from_settings(config.spec.family, &RawSettings::new())
        .map_err(|e| run(e.into()))?;
    let algo = Configured::<super::runner::MctspoAlgorithm>::new(cfg);
    let out = std::env::temp_dir().join(format!("mctspo-bench-{}", std::process::id()));
    let spec = RunSpec::for_bench(config, u64::MAX / 4, &out);
    let runner = EpisodeRunner::new(config)?;
    let shape = MlpShape::paper(runner.obs_dim(), runner.act_dim(), cfg.hidden_activation)
        .map_err(|e| BenchError::Run(e.to_string()))?;
    crate::policy::warm_up();
    let mut recorder = Recorder::start(&out, super::runner::run_info(&spec, &algo), &NoProgress)
        .map_err(|e| run(e.into()))?;
    let mut tree = Tree::new(cfg.n_ca, cfg.q0.value());
    let params = SearchParams { k: cfg.k, alpha: cfg.alpha, c: cfg.c };
    let mut scratch = SearchScratch::default();
    let worker = NodeWorker::from_runner(runner, &shape);
    let state = EvaluationState::new(shape, &mut recorder, 0, cfg.dmax, DEFAULT_CACHE_BYTES);
    let mut ev = PolicyEvaluator::new(state, worker);
    let warm = Instant::now();
    while tree.len() < 1_000 && warm.elapsed().as_secs_f64() < 60.0 * seconds.max(1.0) {
        iterate(&mut tree, &params, &mut ev, &mut scratch).map_err(run)?;
    }
    let times0 = ev.worker.times;
    let steps0 = ev.state.recorder().env_steps();
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < seconds {
        for _ in 0..16 {
            if let Iteration::BudgetExhausted =
                iterate(&mut tree, &params, &mut ev, &mut scratch).map_err(run)?
            {
                break;
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let times = ev.worker.times;
    let rollouts = (times.rollouts - times0.rollouts).as_secs_f64();
    let reruns = (times.reruns - times0.reruns).as_secs_f64();
    let safe = (times.safe_mutation - times0.safe_mutation).as_secs_f64();
    let inside = rollouts + reruns + safe;
    let steps = ev.state.recorder().env_steps() - steps0;
    let nodes = tree.len();
    let drawn = ev.state.recorder().episodes() * cfg.n_ca as u64;
    let computed = ev.state.candidate_stats.mutations;
    let store = ev.state.episodes.stats;
    let root_children = tree.num_children(NodeId::ROOT);
    let (rec_state, evaluation) = (ev.state.recorder().state(), ev.state.snapshot());
    drop(ev);
    drop(recorder);
    let cost = checkpoint_cost(rec_state, evaluation, 100_000, &out);
    let _ = std::fs::remove_dir_all(&out);
    let (ck_nodes, ck_bytes, ck_write_s, ck_read_s) = cost?;
    let (bpn, synthetic_nodes) = bytes_per_node(50_000);
    // The window's phases: about `seconds` of work at the sequential rate, on 1 and on 2
    // workers (the same search: the same leaves, the same work).
    let window_steps = ((steps as f64 / wall) * seconds).max(1e4) as u64;
    let shape = MlpShape::paper(config.spec.obs_dim, config.spec.act_dim, cfg.hidden_activation)
        .map_err(|e| BenchError::Run(e.to_string()))?;
    let (one, tasks, wall_1) = window_phase(config, cfg, &shape, window_steps, 4, 1)?;
    let (_, _, wall_2) = window_phase(config, cfg, &shape, window_steps, 4, 2)?;
    let share = one.serial_share();
    let order_2 = window_order_speedup(&tasks, 4, 2);
    let amdahl = |n| WindowTimes::amdahl_speedup(share, n);
    Ok(format!(
        "bench=mctspo env={} window_width=4 window_leaves={} window_serial_share={:.4} window_amdahl_4={:.2} window_amdahl_8={:.2} window_amdahl_16={:.2} window_steps_per_s_1={:.0} window_steps_per_s_2={:.0} window_speedup_2={:.2} window_order_bound_2={:.2} overhead_share={:.4} rollout_share={:.4} rerun_share={:.4} safe_mutation_share={:.4} candidates_drawn={} candidates_computed={} candidates_used={} root_children={} episode_store_hits={} episode_reruns={} episode_store_peak_bytes={} bytes_per_node={:.1} steps_per_s={:.0} nodes={} synthetic_nodes={} checkpoint_nodes={} checkpoint_bytes={} checkpoint_write_s={:.4} checkpoint_read_s={:.4}",
        config.label(),
        one.leaves,
        share,
        amdahl(4),
        amdahl(8),
        amdahl(16),
        window_steps as f64 / wall_1,
        window_steps as f64 / wall_2,
        wall_1 / wall_2,
        order_2,
        (1.0 - inside / wall).max(0.0),
        rollouts / wall,
        reruns / wall,
        safe / wall,
        drawn,
        computed,
        nodes - 1,
        root_children,
        store.hits,
        store.reruns,
        store.peak_bytes,
        bpn,
        steps as f64 / wall,
        nodes,
        synthetic_nodes,
        ck_nodes,
        ck_bytes,
        ck_write_s,
        ck_read_s
    ))
}
