//! A whole MCTSPO run: iterate until the budget is spent, then write the best policy's
//! seed chain into the run record so `mctspo replay` can rebuild and rerun it.

use serde_json::{Map, Value, json};

use super::node_worker::NodeWorker;
use super::parallel_leaves::{WindowScratch, run_window};
use super::policy_evaluator::{DEFAULT_CACHE_BYTES, EvaluationState, PolicyEvaluator};
use super::search::{Iteration, SearchParams, SearchScratch, iterate};
use super::tree::NodeId;
use super::tree::{Tree, TreeAction};
use crate::algos::config::MctspoConfig;
use crate::algos::parallel::Workers;
use crate::algos::{RunError, RunSpec};
use crate::policy::{MlpShape, forward_kernel, noise_identity};
use crate::record::{BestPolicy, Progress, Recorder, RunInfo, RunSummary};
use crate::rollout::EpisodeRunner;

/// The seed chain of a policy as the record stores it: `[[seed, magnitude], ...]`.
pub fn chain_json(chain: &[TreeAction]) -> Value {
    Value::Array(chain.iter().map(|a| json!([a.seed, f64::from(a.magnitude)])).collect())
}

/// The run record's identity fields shared by the seed-chain algorithms.
pub fn run_info(spec: &RunSpec) -> RunInfo {
    spec.run_info(noise_identity(), forward_kernel())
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
    let mut recorder = Recorder::start(&spec.out, run_info(spec), progress)?;
    recorder.mark_search_start();
    let mut tree = Tree::new(cfg.n_ca, cfg.q0.value());
    let params = SearchParams { k: cfg.k, alpha: cfg.alpha, c: cfg.c };
    let mut state = EvaluationState::new(
        shape.clone(),
        &mut recorder,
        spec.seed,
        cfg.dmax,
        DEFAULT_CACHE_BYTES,
    );
    let report = |iterations: u64, state: &EvaluationState<'_, '_>, tree: &Tree| {
        if iterations % 64 == 0 {
            progress.on_message(&format!(
                "best {:.4}  nodes {}",
                state.recorder().best_return(),
                tree.len()
            ));
        }
    };
    let mut iterations: u64 = 0;
    match mode {
        SearchMode::Sequential => {
            let mut scratch = SearchScratch::default();
            let mut ev = PolicyEvaluator::new(state, NodeWorker::from_runner(runner, &shape));
            while let Iteration::Expanded { .. } =
                iterate(&mut tree, &params, &mut ev, &mut scratch)?
            {
                iterations += 1;
                report(iterations, &ev.state, &tree);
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
    Ok(recorder.finish(best_policy, extra)?)
}
