//! `mctspo._mctspo`: the Python face of the library. It converts arguments and results
//! and calls the Rust core (`mctspo::gym`, `mctspo::algos::replay`, `mctspo::sweep`);
//! every rule (parameter ranges, step accounting, records) stays there. The gymnasium
//! classes around these live in the `mctspo` Python package.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{
    PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1,
    PyReadwriteArray2,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use mctspo::envs::EnvConfig;
use mctspo::gym::trial::TrialError;
use mctspo::gym::vector::VectorError;
use mctspo::gym::{
    EnvRenderer, EpisodeEnv, StepError, Transition, Trial, TrialSpec, VectorEnv, VectorOutputs,
    VectorTrial,
};
use mctspo::render::Frame;
use mctspo::rollout::Cut;
use mctspo::run::recorder::Count;

create_exception!(_mctspo, BudgetExhausted, PyException, "The trial's step budget is spent.");
create_exception!(_mctspo, ResetNeeded, PyRuntimeError, "step() before reset() or after the end.");

/// A vector step's actions and its optional `active` mask as slices (contiguous arrays).
fn step_inputs<'a>(
    actions: &'a PyReadonlyArray2<'_, f64>,
    active: Option<&'a PyReadonlyArray1<'_, bool>>,
) -> PyResult<(&'a [f64], Option<&'a [bool]>)> {
    let actions = actions.as_slice().map_err(|e| value_error(format!("actions: {e}")))?;
    let active = match active {
        Some(a) => Some(a.as_slice().map_err(|e| value_error(format!("active: {e}")))?),
        None => None,
    };
    Ok((actions, active))
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn step_error(e: StepError) -> PyErr {
    match e {
        StepError::NotReset | StepError::Ended => ResetNeeded::new_err(e.to_string()),
        StepError::ActionLength { .. } => value_error(e),
        StepError::Env(_) => PyRuntimeError::new_err(e.to_string()),
    }
}

fn trial_error(e: TrialError) -> PyErr {
    match e {
        TrialError::BudgetExhausted { .. } => BudgetExhausted::new_err(e.to_string()),
        TrialError::Step(s) => step_error(s),
        TrialError::Name { .. } | TrialError::Budget { .. } | TrialError::Exists { .. } => {
            value_error(e)
        }
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// A lock that a panic elsewhere left poisoned still guards whole data (every method
/// writes its state before it can fail).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn env_config(
    name: &str,
    params: Vec<(String, f64)>,
    model: Option<PathBuf>,
) -> PyResult<EnvConfig> {
    EnvConfig::new(name, &params, model).map_err(value_error)
}

/// `count="nominal"` or `"real"`, as `--count` takes them.
fn parse_count(text: &str) -> PyResult<Count> {
    match text {
        "nominal" => Ok(Count::Nominal),
        "real" => Ok(Count::Real),
        other => Err(value_error(format!("count={other:?}: expected \"nominal\" or \"real\""))),
    }
}

fn cut_name(cut: Option<Cut>) -> Option<&'static str> {
    match cut {
        None => None,
        Some(Cut::Diverged) => Some("diverged"),
        Some(Cut::Warning) => Some("warning"),
    }
}

type StepTuple<'py> = (Bound<'py, PyArray1<f64>>, f64, bool, bool, bool, Option<&'static str>);

fn step_tuple<'py>(py: Python<'py>, obs: &[f64], t: Transition) -> StepTuple<'py> {
    (PyArray1::from_slice(py, obs), t.reward, t.terminated, t.truncated, t.goal, cut_name(t.cut))
}

/// One step of `step` (an env's or a trial's) from a numpy action into the observation
/// buffer `obs`, as the (obs, reward, terminated, truncated, goal, cut) tuple.
fn step_through<'py>(
    py: Python<'py>,
    action: &PyReadonlyArray1<'py, f64>,
    obs: &Mutex<Vec<f64>>,
    step: impl FnOnce(&[f64], &mut [f64]) -> PyResult<Transition>,
) -> PyResult<StepTuple<'py>> {
    let action = slice_of(action, "action")?;
    let mut obs = lock(obs);
    let t = step(action, &mut obs)?;
    Ok(step_tuple(py, &obs, t))
}

/// A contiguous f64 vector of a given length, or a ValueError naming what it is.
fn slice_of<'a>(a: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|e| value_error(format!("{what}: {e}")))
}

/// What a task is: name, label, dimensions, horizon, bounds and parameters.
#[pyclass(frozen, module = "mctspo._mctspo")]
struct TaskInfo {
    #[pyo3(get)]
    name: &'static str,
    #[pyo3(get)]
    label: String,
    #[pyo3(get)]
    obs_dim: usize,
    #[pyo3(get)]
    act_dim: usize,
    #[pyo3(get)]
    horizon: usize,
    #[pyo3(get)]
    obs_low: Vec<f64>,
    #[pyo3(get)]
    obs_high: Vec<f64>,
    #[pyo3(get)]
    act_bound: f64,
    #[pyo3(get)]
    goal_bonus: Option<f64>,
    #[pyo3(get)]
    family: &'static str,
    #[pyo3(get)]
    params: Vec<(String, f64)>,
}

impl TaskInfo {
    fn of(c: &EnvConfig) -> Self {
        let s = c.spec;
        let (obs_low, obs_high) = (0..s.obs_dim).map(|i| s.obs_bounds.of(i)).unzip();
        TaskInfo {
            name: s.name,
            label: c.label(),
            obs_dim: s.obs_dim,
            act_dim: s.act_dim,
            horizon: c.horizon(),
            obs_low,
            obs_high,
            act_bound: mctspo::envs::ACTION_BOUND,
            goal_bonus: s.goal_bonus,
            family: s.family.name(),
            params: c.params().iter().map(|(k, v)| (k.clone(), *v)).collect(),
        }
    }
}

/// A task parameter: name, default, min, max, whole numbers only.
type ParamRow = (&'static str, f64, f64, f64, bool);

/// The tasks' names in `mctspo envs` order, with their parameters' (name, default, min,
/// max, integer).
#[pyfunction]
fn task_names() -> Vec<(&'static str, Vec<ParamRow>)> {
    mctspo::envs::registry::all()
        .iter()
        .map(|s| {
            let params = s
                .all_params()
                .iter()
                .map(|p| (p.name, p.default, p.min, p.max, p.integer))
                .collect();
            (s.name, params)
        })
        .collect()
}

/// Checks a task and its parameters as the CLI does; the task's description.
#[pyfunction]
#[pyo3(signature = (name, params, model=None))]
fn task_info(name: &str, params: Vec<(String, f64)>, model: Option<PathBuf>) -> PyResult<TaskInfo> {
    Ok(TaskInfo::of(&env_config(name, params, model)?))
}

/// A frame as numpy's (H, W, 3) uint8 array.
fn frame_array<'py>(py: Python<'py>, frame: &Frame) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let shape = [frame.height as usize, frame.width as usize, 3];
    PyArray1::from_slice(py, &frame.rgb).reshape(shape)
}

fn renderer(
    name: &str,
    width: Option<u32>,
    height: Option<u32>,
    camera: Option<&str>,
) -> PyResult<EnvRenderer> {
    let spec = mctspo::envs::registry::find(name).map_err(value_error)?;
    EnvRenderer::new(spec, width, height, camera).map_err(render_error)
}

fn render_error(e: mctspo::render::RenderError) -> PyErr {
    use mctspo::render::RenderError as R;
    match e {
        R::Size { .. } | R::Camera { .. } => value_error(e),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

fn no_renderer() -> PyErr {
    PyRuntimeError::new_err("this env was made with render_mode=None: it draws no frames")
}

fn closed() -> PyErr {
    PyRuntimeError::new_err("the env is closed: close() freed it; make a new one")
}

/// The value of an env that `close()` has not freed.
fn open<T>(slot: &mut Option<T>) -> PyResult<&mut T> {
    slot.as_mut().ok_or_else(closed)
}

fn state_error(e: mctspo::gym::state::StateError) -> PyErr {
    use mctspo::gym::state::StateError as S;
    match e {
        S::Replay { .. } | S::Task(_) => PyRuntimeError::new_err(e.to_string()),
        e => value_error(e),
    }
}

/// One task stepped an action at a time (`mctspo::gym::EpisodeEnv`); `close()` frees it.
#[pyclass(module = "mctspo._mctspo")]
struct Env {
    env: Mutex<Option<EpisodeEnv>>,
    obs: Mutex<Vec<f64>>,
    renderer: Mutex<Option<EnvRenderer>>,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (name, params, model=None))]
    fn new(name: &str, params: Vec<(String, f64)>, model: Option<PathBuf>) -> PyResult<Self> {
        let config = env_config(name, params, model)?;
        let env = EpisodeEnv::new(&config).map_err(value_error)?;
        let obs = vec![0.0; env.obs_dim()];
        Ok(Env { env: Mutex::new(Some(env)), obs: Mutex::new(obs), renderer: Mutex::new(None) })
    }

    /// Makes the env's renderer (`render_mode="rgb_array"`); its frame (width, height).
    #[pyo3(signature = (width=None, height=None, camera=None))]
    fn enable_render(
        &self,
        width: Option<u32>,
        height: Option<u32>,
        camera: Option<&str>,
    ) -> PyResult<(u32, u32)> {
        let name = open(&mut lock(&self.env))?.task_name();
        let r = renderer(name, width, height, camera)?;
        let size = r.size();
        *lock(&self.renderer) = Some(r);
        Ok(size)
    }

    /// The current state as an (H, W, 3) uint8 frame.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let mut env = lock(&self.env);
        // &mut, not &: a task is Send, not Sync.
        let env = open(&mut env)?;
        let mut renderer = lock(&self.renderer);
        let r = renderer.as_mut().ok_or_else(no_renderer)?;
        let frame = py.detach(move || r.render(env).cloned()).map_err(render_error)?;
        frame_array(py, &frame)
    }

    /// Frames per second at the task's control rate.
    fn render_fps(&self) -> PyResult<f64> {
        Ok(mctspo::gym::render::render_fps(open(&mut lock(&self.env))?))
    }

    fn reset<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut obs = lock(&self.obs);
        open(&mut lock(&self.env))?.reset(&mut obs);
        Ok(PyArray1::from_slice(py, &obs))
    }

    /// (obs, reward, terminated, truncated, goal, cut).
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<StepTuple<'py>> {
        step_through(py, &action, &self.obs, |a, o| {
            open(&mut lock(&self.env))?.step(a, o).map_err(step_error)
        })
    }

    /// The env's whole state (`mctspo::gym::state`).
    fn get_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = open(&mut lock(&self.env))?.save_state();
        Ok(PyBytes::new(py, &bytes))
    }

    fn set_state(&self, state: &[u8]) -> PyResult<()> {
        open(&mut lock(&self.env))?.restore_state(state).map_err(state_error)
    }

    /// Frees the task (its MuJoCo or Box2D state) and the renderer; later calls raise.
    fn close(&self) {
        *lock(&self.env) = None;
        *lock(&self.renderer) = None;
    }
}

/// N tasks on T threads with next-step autoreset (`mctspo::gym::VectorEnv`), stepped
/// into the caller's preallocated arrays with the GIL released; `close()` frees them and
/// the threads.
#[pyclass(module = "mctspo._mctspo")]
struct Vector {
    envs: Mutex<Option<VectorEnv>>,
    renderer: Mutex<Option<EnvRenderer>>,
}

/// The caller's arrays as the buffers a vector step writes (each contiguous).
fn vector_outputs<'a>(
    obs: &'a mut PyReadwriteArray2<'_, f64>,
    rewards: &'a mut PyReadwriteArray1<'_, f64>,
    terminated: &'a mut PyReadwriteArray1<'_, bool>,
    truncated: &'a mut PyReadwriteArray1<'_, bool>,
    goal: &'a mut PyReadwriteArray1<'_, bool>,
    cut: &'a mut PyReadwriteArray1<'_, u8>,
) -> PyResult<VectorOutputs<'a>> {
    Ok(VectorOutputs {
        obs: obs.as_slice_mut().map_err(value_error)?,
        rewards: rewards.as_slice_mut().map_err(value_error)?,
        terminated: terminated.as_slice_mut().map_err(value_error)?,
        truncated: truncated.as_slice_mut().map_err(value_error)?,
        goal: goal.as_slice_mut().map_err(value_error)?,
        cut: cut.as_slice_mut().map_err(value_error)?,
    })
}

fn vector_error(e: VectorError) -> PyErr {
    match e {
        VectorError::Step { source: StepError::Env(_), .. } => {
            PyRuntimeError::new_err(e.to_string())
        }
        VectorError::State { source, index } => {
            let inner = state_error(source);
            Python::attach(|py| {
                let message = format!("sub-env {index}: {}", inner.value(py));
                if inner.is_instance_of::<PyValueError>(py) {
                    value_error(message)
                } else {
                    PyRuntimeError::new_err(message)
                }
            })
        }
        e => value_error(e),
    }
}

#[pymethods]
impl Vector {
    #[new]
    #[pyo3(signature = (name, params, num_envs, num_threads, model=None))]
    fn new(
        name: &str,
        params: Vec<(String, f64)>,
        num_envs: usize,
        num_threads: usize,
        model: Option<PathBuf>,
    ) -> PyResult<Self> {
        let config = env_config(name, params, model)?;
        let envs = VectorEnv::new(&config, num_envs, num_threads).map_err(value_error)?;
        Ok(Vector { envs: Mutex::new(Some(envs)), renderer: Mutex::new(None) })
    }

    /// Makes the renderer the sub-envs' frames are drawn with; the frame (width, height).
    #[pyo3(signature = (width=None, height=None, camera=None))]
    fn enable_render(
        &self,
        width: Option<u32>,
        height: Option<u32>,
        camera: Option<&str>,
    ) -> PyResult<(u32, u32)> {
        let name = open(&mut lock(&self.envs))?.sub_env(0).task_name();
        let r = renderer(name, width, height, camera)?;
        let size = r.size();
        *lock(&self.renderer) = Some(r);
        Ok(size)
    }

    /// Sub-env `index`'s current state as an (H, W, 3) uint8 frame.
    fn render<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let mut envs = lock(&self.envs);
        let envs = open(&mut envs)?;
        if index >= envs.num_envs() {
            return Err(value_error(format!(
                "sub-env {index}: the vector has {} sub-envs",
                envs.num_envs()
            )));
        }
        let mut renderer = lock(&self.renderer);
        let r = renderer.as_mut().ok_or_else(no_renderer)?;
        let frame = py.detach(move || r.render_sub(envs, index).cloned()).map_err(render_error)?;
        frame_array(py, &frame)
    }

    fn reset_into(&self, py: Python<'_>, mut obs: PyReadwriteArray2<'_, f64>) -> PyResult<()> {
        let obs = obs.as_slice_mut().map_err(value_error)?;
        let mut envs = lock(&self.envs);
        let envs = open(&mut envs)?;
        py.detach(move || envs.reset(obs)).map_err(value_error)
    }

    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, goal, cut, active=None))]
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        mut obs: PyReadwriteArray2<'_, f64>,
        mut rewards: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut goal: PyReadwriteArray1<'_, bool>,
        mut cut: PyReadwriteArray1<'_, u8>,
        active: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let (actions, active) = step_inputs(&actions, active.as_ref())?;
        let out = vector_outputs(
            &mut obs,
            &mut rewards,
            &mut terminated,
            &mut truncated,
            &mut goal,
            &mut cut,
        )?;
        let mut envs = lock(&self.envs);
        let envs = open(&mut envs)?;
        py.detach(move || envs.step_where(actions, active, out)).map_err(vector_error)
    }

    /// Sub-env `index`'s whole state.
    fn get_state<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = open(&mut lock(&self.envs))?.save_sub_env(index).map_err(vector_error)?;
        Ok(PyBytes::new(py, &bytes))
    }

    fn set_state(&self, index: usize, state: &[u8]) -> PyResult<()> {
        open(&mut lock(&self.envs))?.restore_sub_env(index, state).map_err(vector_error)
    }

    /// Frees the sub-envs, their worker threads and the renderer; later calls raise.
    fn close(&self) {
        *lock(&self.envs) = None;
        *lock(&self.renderer) = None;
    }
}

/// A trial's spec from the arguments `mctspo.Trial` passes (one env or a vector).
#[allow(clippy::too_many_arguments)]
fn trial_spec(
    name: &str,
    params: Vec<(String, f64)>,
    model: Option<PathBuf>,
    budget: &str,
    count: &str,
    trial: u32,
    seed: u32,
    algo: String,
    config: String,
    settings_json: &str,
    out: PathBuf,
    overwrite: bool,
) -> PyResult<TrialSpec> {
    let env = env_config(name, params, model)?;
    let budget = mctspo::sweep::parse_budget(budget)
        .map_err(|e| value_error(format!("budget={budget}: {e}")))?;
    let count = parse_count(count)?;
    let settings = match serde_json::from_str(settings_json) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => return Err(value_error("settings: expected a JSON object")),
    };
    let spec = TrialSpec {
        env,
        budget,
        count,
        trial,
        seed,
        algo,
        config_label: config,
        settings,
        out,
        overwrite,
    };
    Ok(spec)
}

/// A trial of a Python method under the paper's protocol (`mctspo::gym::Trial`).
#[pyclass(module = "mctspo._mctspo")]
struct TrialCore {
    trial: Mutex<Trial>,
    obs: Mutex<Vec<f64>>,
}

#[pymethods]
impl TrialCore {
    #[new]
    #[pyo3(signature = (name, params, model, budget, count, trial, seed, algo, config, settings_json, out, overwrite))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &str,
        params: Vec<(String, f64)>,
        model: Option<PathBuf>,
        budget: &str,
        count: &str,
        trial: u32,
        seed: u32,
        algo: String,
        config: String,
        settings_json: &str,
        out: PathBuf,
        overwrite: bool,
    ) -> PyResult<Self> {
        let spec = trial_spec(
            name,
            params,
            model,
            budget,
            count,
            trial,
            seed,
            algo,
            config,
            settings_json,
            out,
            overwrite,
        )?;
        let trial = Trial::start(spec).map_err(trial_error)?;
        let obs = vec![0.0; trial.obs_dim()];
        Ok(TrialCore { trial: Mutex::new(trial), obs: Mutex::new(obs) })
    }

    fn reset<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut obs = lock(&self.obs);
        lock(&self.trial).reset(&mut obs).map_err(trial_error)?;
        Ok(PyArray1::from_slice(py, &obs))
    }

    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<StepTuple<'py>> {
        step_through(py, &action, &self.obs, |a, o| {
            lock(&self.trial).step(a, o).map_err(trial_error)
        })
    }

    /// Ends the trial; the record's path.
    fn finish(&self) -> PyResult<String> {
        let summary = lock(&self.trial).finish().map_err(trial_error)?;
        Ok(summary.json_path.display().to_string())
    }

    fn fail(&self, message: &str) -> PyResult<()> {
        lock(&self.trial).fail(message).map_err(trial_error)
    }

    #[getter]
    fn env_steps(&self) -> u64 {
        lock(&self.trial).env_steps()
    }
    #[getter]
    fn budget(&self) -> u64 {
        lock(&self.trial).budget()
    }
    #[getter]
    fn best_return(&self) -> f64 {
        lock(&self.trial).best_return()
    }
    #[getter]
    fn exhausted(&self) -> bool {
        lock(&self.trial).exhausted()
    }
    #[getter]
    fn json_path(&self) -> Option<String> {
        lock(&self.trial).json_path().map(|p| p.display().to_string())
    }
}

/// A trial of a vectorised Python method (`mctspo::gym::VectorTrial`), stepped into the
/// caller's arrays with the GIL released.
#[pyclass(module = "mctspo._mctspo")]
struct VectorTrialCore {
    trial: Mutex<VectorTrial>,
}

#[pymethods]
impl VectorTrialCore {
    #[new]
    #[pyo3(signature = (name, params, model, budget, count, trial, seed, algo, config, settings_json, out, overwrite, num_envs, num_threads))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &str,
        params: Vec<(String, f64)>,
        model: Option<PathBuf>,
        budget: &str,
        count: &str,
        trial: u32,
        seed: u32,
        algo: String,
        config: String,
        settings_json: &str,
        out: PathBuf,
        overwrite: bool,
        num_envs: usize,
        num_threads: usize,
    ) -> PyResult<Self> {
        let spec = trial_spec(
            name,
            params,
            model,
            budget,
            count,
            trial,
            seed,
            algo,
            config,
            settings_json,
            out,
            overwrite,
        )?;
        let trial = VectorTrial::start(spec, num_envs, num_threads).map_err(trial_error)?;
        Ok(VectorTrialCore { trial: Mutex::new(trial) })
    }

    fn reset_into(&self, py: Python<'_>, mut obs: PyReadwriteArray2<'_, f64>) -> PyResult<()> {
        let obs = obs.as_slice_mut().map_err(value_error)?;
        let mut trial = lock(&self.trial);
        let trial = &mut *trial;
        py.detach(move || trial.reset(obs)).map_err(trial_error)
    }

    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, goal, cut, active=None))]
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        mut obs: PyReadwriteArray2<'_, f64>,
        mut rewards: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut goal: PyReadwriteArray1<'_, bool>,
        mut cut: PyReadwriteArray1<'_, u8>,
        active: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let (actions, active) = step_inputs(&actions, active.as_ref())?;
        let out = vector_outputs(
            &mut obs,
            &mut rewards,
            &mut terminated,
            &mut truncated,
            &mut goal,
            &mut cut,
        )?;
        let mut trial = lock(&self.trial);
        let trial = &mut *trial;
        py.detach(move || trial.step_where(actions, active, out)).map_err(trial_error)
    }

    /// Ends the trial; the record's path.
    fn finish(&self) -> PyResult<String> {
        let summary = lock(&self.trial).finish().map_err(trial_error)?;
        Ok(summary.json_path.display().to_string())
    }

    fn fail(&self, message: &str) -> PyResult<()> {
        lock(&self.trial).fail(message).map_err(trial_error)
    }

    #[getter]
    fn env_steps(&self) -> u64 {
        lock(&self.trial).env_steps()
    }
    #[getter]
    fn budget(&self) -> u64 {
        lock(&self.trial).budget()
    }
    #[getter]
    fn best_return(&self) -> f64 {
        lock(&self.trial).best_return()
    }
    #[getter]
    fn exhausted(&self) -> bool {
        lock(&self.trial).exhausted()
    }
    #[getter]
    fn json_path(&self) -> Option<String> {
        lock(&self.trial).json_path().map(|p| p.display().to_string())
    }
}

/// A record's best policy: observation to action through the harness's forward pass
/// (f64 observations narrowed to f32 and f32 actions widened, as a rollout does).
#[pyclass(module = "mctspo._mctspo")]
struct Policy {
    actor: Mutex<Box<dyn mctspo::rollout::Actor + Send>>,
    #[pyo3(get)]
    env: String,
    #[pyo3(get)]
    params: Vec<(String, f64)>,
    #[pyo3(get)]
    model: Option<String>,
    obs32: Mutex<Vec<f32>>,
    act32: Mutex<Vec<f32>>,
}

#[pymethods]
impl Policy {
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let obs = slice_of(&obs, "observation")?;
        let mut obs32 = lock(&self.obs32);
        if obs.len() != obs32.len() {
            return Err(value_error(format!(
                "the observation has {} values, expected {}",
                obs.len(),
                obs32.len()
            )));
        }
        for (d, s) in obs32.iter_mut().zip(obs) {
            *d = *s as f32;
        }
        let mut act32 = lock(&self.act32);
        lock(&self.actor).act(&obs32, &mut act32);
        let action: Vec<f64> = act32.iter().map(|a| f64::from(*a)).collect();
        Ok(PyArray1::from_vec(py, action))
    }
}

#[pyfunction]
fn load_policy(path: PathBuf) -> PyResult<Policy> {
    let (actor, env) = mctspo::algos::best_policy::load_best_policy(&path).map_err(value_error)?;
    Ok(Policy {
        actor: Mutex::new(actor),
        env: env.spec.name.to_string(),
        params: env.params().iter().map(|(k, v)| (k.clone(), *v)).collect(),
        model: env.model.as_ref().map(|m| m.display().to_string()),
        obs32: Mutex::new(vec![0.0; env.spec.obs_dim]),
        act32: Mutex::new(vec![0.0; env.spec.act_dim]),
    })
}

/// `mctspo video RECORD --out OUT` from Python: (frames, steps, return).
#[pyfunction]
#[pyo3(signature = (record, out, width=None, height=None, fps=None, frame_skip=1, camera="track"))]
#[allow(clippy::too_many_arguments)]
fn video(
    py: Python<'_>,
    record: PathBuf,
    out: PathBuf,
    width: Option<u32>,
    height: Option<u32>,
    fps: Option<f64>,
    frame_skip: usize,
    camera: &str,
) -> PyResult<(usize, usize, f64)> {
    let options = mctspo::video::VideoOptions {
        width,
        height,
        fps,
        frame_skip,
        camera: mctspo::render::CameraChoice::parse(camera),
    };
    let summary = py
        .detach(|| mctspo::video::record_video(&record, &out, &options, &mut |_, _| true))
        .map_err(|e| match e {
            mctspo::video::VideoError::Render(_)
            | mctspo::video::VideoError::NoFfmpeg
            | mctspo::video::VideoError::Ffmpeg { .. }
            | mctspo::video::VideoError::Write { .. } => PyRuntimeError::new_err(e.to_string()),
            e => value_error(e),
        })?;
    Ok((summary.frames, summary.steps, summary.ret))
}

/// `mctspo run` from Python: the record's path. SIGINT (Ctrl-C) stops the run as it
/// stops the CLI (a checkpoint, the record left `running`), then raises
/// KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (env, params, model, algo, settings, steps, count, seed, trial, threads, out, checkpoint_every, rerun_mismatched))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    env: &str,
    params: Vec<(String, f64)>,
    model: Option<PathBuf>,
    algo: &str,
    settings: Vec<(String, String)>,
    steps: Option<String>,
    count: &str,
    seed: u32,
    trial: Option<u32>,
    threads: usize,
    out: PathBuf,
    checkpoint_every: f64,
    rerun_mismatched: bool,
) -> PyResult<String> {
    use mctspo::algos::{Algo, RawSettings, RunError};
    use mctspo::sweep::single::{SingleRunArgs, SingleRunArgsError, SingleRunError};
    let env = env_config(env, params, model)?;
    let algo = Algo::parse(algo).ok_or_else(|| {
        value_error(format!(
            "algo={algo:?}: not an algorithm of this build (known: {})",
            mctspo::algos::registry::ALGO_NAMES.join(", ")
        ))
    })?;
    let mut raw = RawSettings::new();
    for (k, v) in &settings {
        raw.insert_once(k, v).map_err(value_error)?;
    }
    let count = parse_count(count)?;
    let threads = mctspo::sweep::check_workers(threads)
        .map_err(|e| value_error(format!("threads={threads}: {e}")))?;
    let every = mctspo::run::checkpoint_file::check_every(checkpoint_every)
        .map_err(|e| value_error(format!("checkpoint_every={checkpoint_every}: {e}")))?;
    let args = SingleRunArgs {
        env,
        algo,
        settings: &raw,
        steps: steps.as_deref(),
        count,
        seed,
        trial,
        threads,
        out,
        checkpoint_every_s: every,
    };
    let (spec, algo) = args.plan().map_err(|e| match e {
        SingleRunArgsError::Steps { ref given, .. } => value_error(format!("steps={given}: {e}")),
        e => value_error(e),
    })?;
    // Python owns SIGINT: a KeyboardInterrupt between waits is the CLI's SIGINT stop.
    let (result, stopped) = py.detach(|| {
        mctspo::sweep::single::run_single_interruptible(spec, algo, rerun_mismatched, &mut || {
            Python::attach(|py| py.check_signals().is_err())
        })
    });
    let interrupted = stopped.then(|| PyKeyboardInterrupt::new_err("the run was stopped (SIGINT)"));
    match (result, interrupted) {
        (Err(SingleRunError::Run(RunError::Stopped { .. })), Some(e)) => Err(e),
        (_, Some(e)) => Err(e),
        (Ok(summary), None) => Ok(summary.json_path.display().to_string()),
        (Err(e @ SingleRunError::Run(RunError::Config(_))), None) => Err(value_error(e)),
        (Err(e), None) => Err(PyRuntimeError::new_err(e.to_string())),
    }
}

/// `mctspo bench --what env --env NAME`: the task layer's own steps per second, as the
/// lines the CLI prints.
/// `mctspo bench --what WHAT --env NAME --seconds S`: its lines.
#[pyfunction]
#[pyo3(signature = (name, seconds, what="env"))]
fn bench_env(py: Python<'_>, name: String, seconds: f64, what: &str) -> PyResult<Vec<String>> {
    let what = what.to_string();
    py.detach(move || {
        let mut lines = Vec::new();
        mctspo::bench::run(Some(&what), Some(&name), seconds, &mut |l| lines.push(l.to_string()))
            .map(|()| lines)
    })
    .map_err(value_error)
}

#[pymodule]
fn _mctspo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<TaskInfo>()?;
    m.add_class::<Env>()?;
    m.add_class::<Vector>()?;
    m.add_class::<TrialCore>()?;
    m.add_class::<VectorTrialCore>()?;
    m.add_class::<Policy>()?;
    m.add_function(wrap_pyfunction!(task_names, m)?)?;
    m.add_function(wrap_pyfunction!(task_info, m)?)?;
    m.add_function(wrap_pyfunction!(load_policy, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(video, m)?)?;
    m.add_function(wrap_pyfunction!(bench_env, m)?)?;
    m.add("BudgetExhausted", m.py().get_type::<BudgetExhausted>())?;
    m.add("ResetNeeded", m.py().get_type::<ResetNeeded>())?;
    m.add("forward_kernel", mctspo::policy::forward_kernel())?;
    Ok(())
}
