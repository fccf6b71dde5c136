//! A whole MCTSPO run: iterate until the budget is spent, then write the best policy's
//! seed chain into the run record so `mctspo replay` can rebuild and rerun it.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use super::node_worker::NodeWorker;
use super::parallel_leaves::{WindowPosition, WindowScratch, run_window};
use super::policy_evaluator::{
    DEFAULT_CACHE_BYTES, EvaluationSnapshot, EvaluationState, PolicyEvaluator,
};
use super::search::{Iteration, SearchParams, SearchScratch, iterate};
use super::tree::NodeId;
use super::tree::{Tree, TreeAction};
use crate::algos::checkpointing::{Resumable, safe_point, start_recorder};
use crate::algos::config::MctspoConfig;
use crate::algos::parallel::Workers;
use crate::algos::{RunError, RunSpec};
use crate::policy::{MlpShape, forward_kernel, noise_identity};
use crate::record::{BestPolicy, Progress, RecorderState, RunInfo, RunSummary};
use crate::rollout::EpisodeRunner;

/// The seed chain of a policy as the record stores it: `[[seed, magnitude], ...]`.
pub fn chain_json(chain: &[TreeAction]) -> Value {
    Value::Array(chain.iter().map(|a| json!([a.seed, f64::from(a.magnitude)])).collect())
}

/// The run record's identity fields shared by the seed-chain algorithms.
pub fn run_info(spec: &RunSpec) -> RunInfo {
    spec.run_info(noise_identity(), forward_kernel())
}

/// An MCTSPO run between two iterations (or two recorded leaves): both arenas of the
/// tree, the seed stream, counters, which nodes the parameter cache holds (not their
/// parameters), and the window's leaves in flight.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MctspoCheckpoint {
    recorder: RecorderState,
    tree: Tree,
    evaluation: EvaluationSnapshot,
    iterations: u64,
    window: Option<WindowPosition>,
}

impl MctspoCheckpoint {
    /// A checkpoint of a sequential search (`bench` measures what one costs).
    pub fn sequential(
        recorder: RecorderState,
        tree: Tree,
        evaluation: EvaluationSnapshot,
        iterations: u64,
    ) -> Self {
        MctspoCheckpoint { recorder, tree, evaluation, iterations, window: None }
    }
}

impl Resumable for MctspoCheckpoint {
    fn recorder(&self) -> &RecorderState {
        &self.recorder
    }
}

/// Which search loop a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SearchMode {
    /// The paper's search: one leaf per iteration.
    Sequential,
    /// Up to B leaves evaluated in parallel, in a sliding window (B = 1 equals
    /// `Sequential`).
    Window(usize),
}

/// Runs MCTSPO: sequentially for `--parallel-leaves 1`, with B leaves in flight otherwise.
pub fn run_mctspo(
    spec: &RunSpec,
    cfg: &MctspoConfig,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    let mode = match cfg.parallel_leaves {
        1 => SearchMode::Sequential,
        b => SearchMode::Window(b),
    };
    run_mctspo_mode(spec, cfg, progress, mode)
}

/// Runs MCTSPO with an explicit search loop.
pub fn run_mctspo_mode(
    spec: &RunSpec,
    cfg: &MctspoConfig,
    progress: &dyn Progress,
    mode: SearchMode,
) -> Result<RunSummary, RunError> {
    let runner = EpisodeRunner::new(&spec.env)?;
    let shape = MlpShape::paper(runner.obs_dim(), runner.act_dim(), cfg.hidden_activation)?;
    let horizon = runner.horizon() as u64;
    // Build the shared noise table before the search clock starts.
    crate::policy::warm_up();
    let info = run_info(spec);
    let mut ck = spec.checkpointer(&info.noise, &info.forward_kernel)?;
    let (mut recorder, saved) = start_recorder::<MctspoCheckpoint>(&spec.out, info, progress, &ck)?;
    let json_path = recorder.json_path().to_path_buf();
    recorder.mark_search_start();
    let (mut tree, mut iterations, saved) = match saved {
        Some(s) => (s.tree, s.iterations, Some((s.evaluation, s.window))),
        None => (Tree::new(cfg.n_ca, cfg.q0.value()), 0, None),
    };
    let params = SearchParams { k: cfg.k, alpha: cfg.alpha, c: cfg.c };
    let mut state = EvaluationState::new(
        shape.clone(),
        &mut recorder,
        spec.seed,
        cfg.dmax,
        DEFAULT_CACHE_BYTES,
    );
    let mut window_resume = None;
    if let Some((evaluation, window)) = saved {
        state.restore(&tree, &evaluation, DEFAULT_CACHE_BYTES)?;
        window_resume = window;
    }
    let report = |iterations: u64, state: &EvaluationState<'_, '_>, tree: &Tree| {
        if iterations.is_multiple_of(64) {
            progress.on_message(&format!(
                "best {:.4}  nodes {}",
                state.recorder().best_return(),
                tree.len()
            ));
        }
    };
    match mode {
        SearchMode::Sequential => {
            let mut scratch = SearchScratch::default();
            let mut ev = PolicyEvaluator::new(state, NodeWorker::from_runner(runner, &shape));
            loop {
                safe_point(&mut ck, &json_path, || {
                    MctspoCheckpoint::sequential(
                        ev.state.recorder().state(),
                        tree.clone(),
                        ev.state.snapshot(),
                        iterations,
                    )
                })?;
                match iterate(&mut tree, &params, &mut ev, &mut scratch)? {
                    Iteration::Expanded { .. } => {
                        iterations += 1;
                        report(iterations, &ev.state, &tree);
                    }
                    Iteration::BudgetExhausted => break,
                }
            }
            state = ev.state;
        }
        SearchMode::Window(width) => {
            // `--threads` evaluation workers in a pool of their own; this thread
            // coordinates (and refills with its own worker).
            let pool =
                rayon::ThreadPoolBuilder::new().num_threads(spec.threads.max(1)).build().map_err(
                    |e| RunError::ThreadPool { threads: spec.threads, message: e.to_string() },
                )?;
            let workers =
                pool.install(|| Workers::for_current_pool(|| NodeWorker::new(&spec.env, &shape)))?;
            let mut own = NodeWorker::from_runner(runner, &shape);
            let mut scratch = WindowScratch::default();
            let mut done = 0u64;
            let mut on_leaf = |_: NodeId, _: &[NodeId], st: &EvaluationState<'_, '_>, t: &Tree| {
                done += 1;
                report(done, st, t);
            };
            let ck = &mut ck;
            let json_path = &json_path;
            let mut at_safe_point =
                |t: &Tree, st: &EvaluationState<'_, '_>, position: WindowPosition| {
                    safe_point(ck, json_path, || MctspoCheckpoint {
                        recorder: st.recorder().state(),
                        tree: t.clone(),
                        evaluation: st.snapshot(),
                        iterations: 0,
                        window: Some(position),
                    })
                };
            iterations = run_window(
                &mut tree,
                &params,
                &mut state,
                &pool,
                &workers,
                &mut own,
                width,
                horizon,
                &mut scratch,
                &mut on_leaf,
                window_resume,
                &mut at_safe_point,
            )?;
        }
    }
    let best = state.best_node().map(|n| (n, tree.path_actions(n)));
    let stats = state.candidate_stats;
    let cache_entries = state.cache().len();
    let rebuild_steps = state.rebuild_steps;
    drop(state);
    let best_policy = best.as_ref().map(|(node, chain)| {
        BestPolicy::seed_chain(chain.iter().map(|a| (a.seed, a.magnitude)), Some(node.index()))
    });
    let mut extra = Map::new();
    extra.insert("iterations".into(), json!(iterations));
    extra.insert("tree_nodes".into(), json!(tree.len()));
    extra.insert("safe_mutations".into(), json!(stats.mutations));
    extra.insert("safe_mutation_failures".into(), json!(stats.failures));
    extra.insert("safe_mutation_tries".into(), json!(stats.tries));
    extra.insert("param_cache_entries".into(), json!(cache_entries));
    extra.insert("rebuild_fold_steps".into(), json!(rebuild_steps));
    let finished = recorder.finish(best_policy, extra);
    ck.remove();
    Ok(finished?)
}
