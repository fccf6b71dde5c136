//! A whole MCTSPO run: iterate until the budget is spent, then write the best policy's
//! seed chain into the run record so `mctspo replay` can rebuild and rerun it.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use super::gradient_rollout::GradientEvaluator;
use super::node_worker::NodeWorker;
use super::parallel_leaves::{
    WindowHooks, WindowPosition, WindowScratch, WindowSearch, run_window,
};
use super::policy_evaluator::{
    DEFAULT_CACHE_BYTES, EvaluationSnapshot, EvaluationState, PolicyEvaluator,
};
use super::search::{Evaluator, Iteration, SearchParams, SearchScratch, iterate};
use super::tree::NodeId;
use super::tree::{Tree, TreeAction};
use std::path::Path;

use super::config::MctspoConfig;
use crate::algos::algorithm::{Algorithm, Identity, Outcome, horizon_when_nominal};
use crate::algos::bench_error::BenchError;
use crate::algos::parallel::Workers;
use crate::algos::run_algorithm::Configured;
use crate::algos::settings::RawSettings;
use crate::algos::{ReplayOutcome, RunError};
use crate::envs::{EnvConfig, Family};
use crate::policy::MlpShape;
use crate::rollout::EpisodeRunner;
use crate::run::driver::{Run, SafePoints, drive};
use crate::run::record::RunRecord;
use crate::run::recorder::{BestPolicy, Count, Progress, RunInfo, RunSummary};
use crate::run::{RunSpec, RunnableAlgorithm};

/// The seed chain of a policy as the record stores it: `[[seed, magnitude], ...]`.
pub fn chain_json(chain: &[TreeAction]) -> Value {
    Value::Array(chain.iter().map(|a| json!([a.seed, f64::from(a.magnitude)])).collect())
}

/// The run record's identity fields shared by the seed-chain algorithms.
pub fn run_info(spec: &RunSpec, algo: &dyn RunnableAlgorithm) -> RunInfo {
    spec.run_info(algo, Identity::shared_noise_table())
}

/// An MCTSPO run's own part of a checkpoint, between two iterations (or two recorded
/// leaves): both arenas of the tree, the seed stream, counters, which nodes the
/// parameter cache holds (not their parameters), and the window's leaves in flight.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MctspoState {
    tree: Tree,
    evaluation: EvaluationSnapshot,
    iterations: u64,
    window: Option<WindowPosition>,
}

impl MctspoState {
    /// Whether the search can go on from this state (see [`Algorithm::check_resume`]):
    /// the tree's arenas and links, the parameter cache's entries, the best node, and the
    /// window's leaves in flight for a window search (a sequential one has none).
    pub(crate) fn check_restored(
        &self,
        spec: &RunSpec,
        cfg: &MctspoConfig,
        mode: SearchMode,
    ) -> Result<(), String> {
        self.tree.check_restored(cfg.n_ca, cfg.q0.value())?;
        let (obs, act) = (spec.env.spec.obs_dim, spec.env.spec.act_dim);
        let shape = MlpShape::paper(obs, act, cfg.hidden_activation).map_err(|e| e.to_string())?;
        self.evaluation.check_restored(&self.tree, shape.num_params(), DEFAULT_CACHE_BYTES)?;
        match (&self.window, mode) {
            (None, SearchMode::Sequential) => Ok(()),
            (Some(w), SearchMode::Window(width)) => w.check_restored(&self.tree, width),
            _ => Err("the saved search is of another loop".into()),
        }
    }

    /// The state of a sequential search (`bench` measures what a checkpoint costs).
    pub(crate) fn sequential(tree: Tree, evaluation: EvaluationSnapshot, iterations: u64) -> Self {
        MctspoState { tree, evaluation, iterations, window: None }
    }
}

/// MCTSPO in the registry (docs/algorithms.md §3).
pub struct MctspoAlgorithm;

impl Algorithm for MctspoAlgorithm {
    const NAME: &'static str = "mctspo";
    const DISPLAY_NAME: &'static str = "MCTSPO";
    const COLOUR: (u8, u8, u8) = (255, 0, 0);
    type Settings = MctspoConfig;
    type State = MctspoState;

    /// The authors' accounting: every rollout is charged a horizon under `nominal`.
    fn charge(count: Count, horizon: u64) -> Option<u64> {
        horizon_when_nominal(count, horizon)
    }

    fn config_json(settings: &MctspoConfig) -> Map<String, Value> {
        let mut j = settings.to_json();
        // All candidates at the parent's parameters (the authors' code moves the point
        // between candidates); stated so a reader knows which reading ran.
        j.insert("candidate_point".into(), "parent".into());
        j
    }

    fn identity() -> Identity {
        Identity::shared_noise_table()
    }

    /// The paper's k = alpha in {0.3, 0.5, 0.8}, c by family.
    fn table1_grid(_: Family) -> Vec<RawSettings> {
        ["0.3", "0.5", "0.8"].map(|k| RawSettings::from_pairs(&[("k", k), ("alpha", k)])).to_vec()
    }

    fn quick_grid(_: Family) -> Vec<RawSettings> {
        vec![RawSettings::from_pairs(&[("k", "0.5"), ("alpha", "0.5")])]
    }

    fn search(
        spec: &RunSpec,
        cfg: &MctspoConfig,
        run: &mut Run<'_>,
        resume: Option<MctspoState>,
    ) -> Result<Outcome, RunError> {
        let mode = match cfg.parallel_leaves {
            1 => SearchMode::Sequential,
            b => SearchMode::Window(b),
        };
        search(spec, cfg, run, resume, mode)
    }

    fn check_resume(spec: &RunSpec, cfg: &MctspoConfig, state: &MctspoState) -> Result<(), String> {
        let mode = match cfg.parallel_leaves {
            1 => SearchMode::Sequential,
            b => SearchMode::Window(b),
        };
        state.check_restored(spec, cfg, mode)
    }

    fn replay(
        record: &RunRecord,
        cfg: &MctspoConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<ReplayOutcome, RunError> {
        if matches!(record.best_policy, Some(BestPolicy::RolloutParamsFile { .. })) {
            return super::gradient_rollout::replay(record, env, path, cfg.hidden_activation);
        }
        crate::algos::replay::replay_seed_chain_record(record, env, path, cfg.hidden_activation)
    }

    fn best_actor(
        record: &RunRecord,
        cfg: &MctspoConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
        if matches!(record.best_policy, Some(BestPolicy::RolloutParamsFile { .. })) {
            return super::gradient_rollout::best_actor(record, env, path, cfg.hidden_activation);
        }
        crate::algos::replay::seed_chain_actor(record, env, path, cfg.hidden_activation)
    }

    fn bench(env: &EnvConfig, seconds: f64, emit: &mut dyn FnMut(&str)) -> Result<(), BenchError> {
        emit(&super::bench::bench_mctspo(env, seconds)?);
        Ok(())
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

/// Runs MCTSPO with an explicit search loop, through the driver.
pub fn run_mctspo_mode(
    spec: &RunSpec,
    cfg: &MctspoConfig,
    progress: &dyn Progress,
    mode: SearchMode,
) -> Result<RunSummary, RunError> {
    let algo = Configured::<MctspoAlgorithm>::new(cfg);
    let info = run_info(spec, &algo);
    let ck = spec.checkpointer(&algo, &info.identity.noise, &info.identity.forward_kernel)?;
    let check = |state: &MctspoState| state.check_restored(spec, cfg, mode);
    drive::<MctspoState, _>(info, &spec.out, ck, progress, Map::new(), &check, |run, resume| {
        search(spec, cfg, run, resume, mode)
    })
}

/// Told every 64 iterations (or leaves): the progress message.
type Report<'a> = dyn Fn(u64, &EvaluationState<'_, '_>, &Tree) + Sync + 'a;

/// A sequential loop's evaluator: the paper's, or the one with gradient rollouts.
trait SequentialEvaluator<'r, 'p>: Evaluator {
    fn state(&self) -> &EvaluationState<'r, 'p>;
}

impl<'r, 'p> SequentialEvaluator<'r, 'p> for PolicyEvaluator<'r, 'p> {
    fn state(&self) -> &EvaluationState<'r, 'p> {
        &self.state
    }
}

impl<'r, 'p> SequentialEvaluator<'r, 'p> for GradientEvaluator<'_, 'r, 'p> {
    fn state(&self) -> &EvaluationState<'r, 'p> {
        &self.inner.state
    }
}

/// The paper's loop, one leaf an iteration, with a safe point before each.
fn search_sequential<'r, 'p: 'r>(
    tree: &mut Tree,
    params: &SearchParams,
    ev: &mut dyn SequentialEvaluator<'r, 'p>,
    points: &mut SafePoints,
    iterations: &mut u64,
    report: &Report<'_>,
) -> Result<(), RunError> {
    let mut scratch = SearchScratch::default();
    loop {
        points.reach(ev.state().recorder(), || {
            MctspoState::sequential(tree.clone(), ev.state().snapshot(), *iterations)
        })?;
        match iterate(tree, params, ev, &mut scratch)? {
            Iteration::Expanded { .. } => {
                *iterations += 1;
                report(*iterations, ev.state(), tree);
            }
            Iteration::BudgetExhausted => return Ok(()),
        }
    }
}

/// The window loop of (width, longest leaf, saved position): `--threads` evaluation
/// threads in a pool of their own, this thread among them as the coordinator (which also
/// refills with its own worker). Returns the leaves evaluated.
#[allow(clippy::too_many_arguments)]
fn search_window(
    spec: &RunSpec,
    shape: &MlpShape,
    tree: &mut Tree,
    params: SearchParams,
    state: &mut EvaluationState<'_, '_>,
    mut own: NodeWorker,
    points: &mut SafePoints,
    (width, max_leaf_steps, resume): (usize, u64, Option<WindowPosition>),
    report: &Report<'_>,
) -> Result<u64, RunError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.threads.max(1))
        .build()
        .map_err(|e| RunError::ThreadPool { threads: spec.threads, message: e.to_string() })?;
    let workers =
        pool.install(|| Workers::for_current_pool(|| NodeWorker::new(&spec.env, shape)))?;
    let mut scratch = WindowScratch::default();
    let mut done = 0u64;
    let mut on_leaf = |_: NodeId, _: &[NodeId], st: &EvaluationState<'_, '_>, t: &Tree| {
        done += 1;
        report(done, st, t);
    };
    let mut at_safe_point = |t: &Tree, st: &EvaluationState<'_, '_>, position: WindowPosition| {
        points.reach(st.recorder(), || MctspoState {
            tree: t.clone(),
            evaluation: st.snapshot(),
            iterations: 0,
            window: Some(position),
        })
    };
    let window = WindowSearch { params, pool: &pool, workers: &workers, width, max_leaf_steps };
    let hooks = WindowHooks { on_leaf: &mut on_leaf, safe_point: &mut at_safe_point };
    run_window(tree, &window, state, &mut own, &mut scratch, hooks, resume)
}

/// The search proper, in either loop.
fn search(
    spec: &RunSpec,
    cfg: &MctspoConfig,
    run: &mut Run<'_>,
    saved: Option<MctspoState>,
    mode: SearchMode,
) -> Result<Outcome, RunError> {
    let runner = EpisodeRunner::new(&spec.env)?;
    let shape = MlpShape::paper(runner.obs_dim(), runner.act_dim(), cfg.hidden_activation)?;
    let horizon = runner.horizon() as u64;
    // Build the shared noise table before the search clock starts.
    crate::policy::warm_up();
    let Run { recorder, points } = run;
    let progress = recorder.progress();
    recorder.mark_search_start();
    let (mut tree, mut iterations, saved) = match saved {
        Some(s) => (s.tree, s.iterations, Some((s.evaluation, s.window))),
        None => (Tree::new(cfg.n_ca, cfg.q0.value()), 0, None),
    };
    let params = SearchParams { k: cfg.k, alpha: cfg.alpha, c: cfg.c };
    let mut state =
        EvaluationState::new(shape.clone(), recorder, spec.seed, cfg.dmax, DEFAULT_CACHE_BYTES);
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
    let worker = NodeWorker::from_runner(runner, &shape);
    let mut rollout_best = None;
    match mode {
        SearchMode::Sequential if cfg.gradient_rollout() => {
            let make_env = || spec.env.build();
            let ev = PolicyEvaluator::new(state, worker);
            let mut ev = GradientEvaluator::new(ev, &make_env, horizon as usize, cfg, spec.seed)?;
            search_sequential(&mut tree, &params, &mut ev, points, &mut iterations, &report)?;
            let mut ev = ev.inner;
            rollout_best = Some(super::gradient_rollout::best_policy(&mut ev, &tree)?);
            state = ev.state;
        }
        SearchMode::Sequential => {
            let mut ev = PolicyEvaluator::new(state, worker);
            search_sequential(&mut tree, &params, &mut ev, points, &mut iterations, &report)?;
            state = ev.state;
        }
        SearchMode::Window(width) => {
            let window = (width, horizon, window_resume);
            iterations = search_window(
                spec, &shape, &mut tree, params, &mut state, worker, points, window, &report,
            )?;
        }
    }
    let best = state.best_node().map(|n| (n, tree.path_actions(n)));
    let stats = state.candidate_stats;
    let cache_entries = state.cache().len();
    let rebuild_steps = state.rebuild_steps;
    let (rollout_counts, pinned_nodes) = (state.rollout_counts, state.pinned_nodes());
    drop(state);
    let best_policy = match rollout_best {
        Some(b) => b,
        None => best.as_ref().map(|(node, chain)| {
            BestPolicy::seed_chain(chain.iter().map(|a| (a.seed, a.magnitude)), Some(node.index()))
        }),
    };
    let mut extra = Map::new();
    if cfg.gradient_rollout() {
        // Only with the variant, so every other record keeps its bytes.
        let c = rollout_counts;
        extra.insert("gradient_rollouts".into(), json!(c.leaves));
        extra.insert("gradient_episodes".into(), json!(c.episodes));
        extra.insert("gradient_env_steps".into(), json!(c.env_steps));
        extra.insert("gradient_updates".into(), json!(c.updates));
        extra.insert("gradient_rejected_updates".into(), json!(c.rejected_updates));
        extra.insert("pinned_nodes".into(), json!(pinned_nodes));
    }
    extra.insert("iterations".into(), json!(iterations));
    extra.insert("tree_nodes".into(), json!(tree.len()));
    extra.insert("safe_mutations".into(), json!(stats.mutations));
    extra.insert("safe_mutation_failures".into(), json!(stats.failures));
    extra.insert("safe_mutation_tries".into(), json!(stats.tries));
    extra.insert("param_cache_entries".into(), json!(cache_entries));
    extra.insert("rebuild_fold_steps".into(), json!(rebuild_steps));
    Ok(Outcome { best_policy, extra })
}
