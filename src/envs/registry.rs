//! Name -> constructor, dimensions, default horizon, parameters and family.
//!
//! Every task adds one `&EnvSpec` line to `ALL`. `horizon` is a parameter of every
//! task (it belongs to the rollout, the registry only supplies its default).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use super::{Env, EnvError};

/// Picks algorithm defaults such as the UCB constant c (1.414 classic, 10 MuJoCo).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Acrobot, Mountain Car and Bipedal Walker.
    Classic,
    /// The MuJoCo locomotion tasks.
    Mujoco,
}

impl Family {
    /// The family's name.
    pub fn name(self) -> &'static str {
        match self {
            Family::Classic => "classic",
            Family::Mujoco => "mujoco",
        }
    }
}

/// One env parameter with its default and inclusive range.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// The `--param` key.
    pub name: &'static str,
    /// The default value.
    pub default: f64,
    /// The smallest value accepted.
    pub min: f64,
    /// The largest value accepted.
    pub max: f64,
    /// Only whole numbers are accepted.
    pub integer: bool,
    /// The `--help` text.
    pub help: &'static str,
}

/// Every task clips each action to [-ACTION_BOUND, ACTION_BOUND] (values beyond act as
/// the bound; only a NaN has no meaning): the action box a gymnasium space states.
pub const ACTION_BOUND: f64 = 1.0;

/// The box an observation lies in.
#[derive(Clone, Copy, Debug)]
pub enum ObsBounds {
    /// Every coordinate in [-b, b] (`f64::INFINITY`: unbounded).
    Symmetric(f64),
    /// One (low, high) per coordinate.
    Each(&'static [(f64, f64)]),
}

impl ObsBounds {
    /// (low, high) of coordinate i of an `obs_dim` observation.
    pub fn of(self, i: usize) -> (f64, f64) {
        match self {
            ObsBounds::Symmetric(b) => (-b, b),
            ObsBounds::Each(each) => each[i],
        }
    }
}

/// A task of the registry: its name, sizes, horizon, family and parameters.
pub struct EnvSpec {
    /// The `--env` name.
    pub name: &'static str,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Default episode length cap.
    pub horizon: usize,
    /// Classic or MuJoCo.
    pub family: Family,
    /// Task parameters other than `horizon` (which every task has).
    pub params: &'static [ParamSpec],
    /// Whether `--model PATH` is accepted.
    pub accepts_model: bool,
    /// The sparse reward of the goal step (`None` for a task without a goal): a run
    /// reached the goal iff its final best return is at least half of it (the other
    /// rewards are action costs, small beside the bonus).
    pub goal_bonus: Option<f64>,
    /// The box every observation lies in (what a gymnasium observation space states).
    pub obs_bounds: ObsBounds,
    /// The behaviour characteristic (docs/tasks.md §7): the names of the coordinates
    /// [`super::Env::behaviour`] writes for the state an episode ends in.
    pub behaviour: &'static [&'static str],
    pub(crate) build: fn(&EnvConfig) -> Result<Box<dyn Env>, EnvError>,
}

impl std::fmt::Debug for EnvSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvSpec").field("name", &self.name).finish_non_exhaustive()
    }
}

/// Every registered task, in the order `mctspo envs` lists them.
static ALL: &[&EnvSpec] = &[
    // envs:register (one line per task)
    &super::acrobot::SPEC,
    &super::mountain_car::SPEC,
    &super::bipedal_walker::SPEC,
    &super::mujoco::HOPPER_SPEC,
    &super::mujoco::HALF_CHEETAH_SPEC,
    &super::mujoco::ANT_SPEC,
    &super::mujoco::HOPPER_GYM_SPEC,
    &super::mujoco::HALF_CHEETAH_GYM_SPEC,
    &super::mujoco::ANT_GYM_SPEC,
];

/// Every task, in registry order.
pub fn all() -> &'static [&'static EnvSpec] {
    ALL
}

/// The task named `name`.
pub fn find(name: &str) -> Result<&'static EnvSpec, EnvError> {
    ALL.iter().copied().find(|s| s.name == name).ok_or_else(|| EnvError::UnknownEnv {
        name: name.to_string(),
        known: ALL.iter().map(|s| s.name).collect::<Vec<_>>().join(", "),
    })
}

impl EnvSpec {
    /// The parameter specs including the implicit `horizon`.
    pub fn all_params(&self) -> Vec<ParamSpec> {
        let mut v = self.params.to_vec();
        v.push(ParamSpec {
            name: "horizon",
            default: self.horizon as f64,
            min: 1.0,
            max: 1_000_000.0,
            integer: true,
            help: "maximum steps per episode",
        });
        v
    }
}

/// A task with its parameters checked: the value every worker builds its env from.
#[derive(Clone, Debug)]
pub struct EnvConfig {
    /// The task.
    pub spec: &'static EnvSpec,
    /// Every parameter, defaults included.
    params: BTreeMap<String, f64>,
    /// Parameters the user set to something other than the default, for labels.
    overridden: BTreeMap<String, f64>,
    /// The `--model` file that replaces the task's body, if any.
    pub model: Option<PathBuf>,
    /// The first 8 hex digits of the `--model` file's SHA-256, read once here: the env
    /// label carries it, so a run on another body never shares a directory or a table
    /// cell with the embedded one (or with a different file of the same name).
    model_digest: Option<String>,
}

impl EnvConfig {
    /// Validates `overrides` against the task's parameter specs.
    pub fn new(
        name: &str,
        overrides: &[(String, f64)],
        model: Option<PathBuf>,
    ) -> Result<Self, EnvError> {
        let spec = find(name)?;
        let specs = spec.all_params();
        let mut params: BTreeMap<String, f64> =
            specs.iter().map(|p| (p.name.to_string(), p.default)).collect();
        let mut overridden = BTreeMap::new();
        for (key, value) in overrides {
            let Some(p) = specs.iter().find(|p| p.name == key) else {
                return Err(EnvError::UnknownParam {
                    env: name.to_string(),
                    key: key.clone(),
                    known: specs.iter().map(|p| p.name).collect::<Vec<_>>().join(", "),
                });
            };
            let whole = !p.integer || value.fract() == 0.0;
            if !value.is_finite() || *value < p.min || *value > p.max || !whole {
                return Err(EnvError::ParamOutOfRange {
                    env: name.to_string(),
                    key: key.clone(),
                    value: *value,
                    expected: format!(
                        "{}a value in [{}, {}]",
                        if p.integer { "a whole number, " } else { "" },
                        p.min,
                        p.max
                    ),
                });
            }
            params.insert(key.clone(), *value);
            if *value != p.default {
                overridden.insert(key.clone(), *value);
            } else {
                overridden.remove(key);
            }
        }
        if model.is_some() && !spec.accepts_model {
            return Err(EnvError::ModelNotSupported { env: name.to_string() });
        }
        // Resolved once, against the working directory of the run, so the record's path
        // means the same file from anywhere.
        let model = model.map(|m| std::path::absolute(&m).unwrap_or(m));
        let model_digest =
            match &model {
                Some(path) => Some(model_digest(&std::fs::read(path).map_err(|e| {
                    EnvError::Model(format!("cannot read {}: {e}", path.display()))
                })?)),
                None => None,
            };
        Ok(EnvConfig { spec, params, overridden, model, model_digest })
    }

    /// Parses `KEY=VALUE` strings, then validates as [`EnvConfig::new`].
    pub fn from_strings(
        name: &str,
        params: &[String],
        model: Option<PathBuf>,
    ) -> Result<Self, EnvError> {
        let mut parsed: Vec<(String, f64)> = Vec::with_capacity(params.len());
        for kv in params {
            let (key, value) = parse_param(name, kv)?;
            if let Some((_, first)) = parsed.iter().find(|(k, _)| *k == key) {
                return Err(EnvError::ParamRepeated { key, first: *first, second: value });
            }
            parsed.push((key, value));
        }
        Self::new(name, &parsed, model)
    }

    /// The task's name.
    pub fn name(&self) -> &'static str {
        self.spec.name
    }

    /// A parameter's value (default if not set). Panics on a name the task does not have,
    /// which is a programming error in the task, not bad input.
    pub fn param(&self, key: &str) -> f64 {
        match self.params.get(key) {
            Some(v) => *v,
            None => panic!("env {} has no parameter {key}", self.spec.name),
        }
    }

    /// Every parameter, defaults included.
    pub fn params(&self) -> &BTreeMap<String, f64> {
        &self.params
    }

    /// The episode length cap.
    pub fn horizon(&self) -> usize {
        self.param("horizon") as usize
    }

    /// `<env>` or `<env>@KEY=V[@KEY=V]` for a parameterised task, then `@model=<8 hex>`
    /// for a run on a `--model` file (docs/outputs.md); never a comma, so labels stay
    /// single CSV cells.
    pub fn label(&self) -> String {
        let mut s = self.spec.name.to_string();
        for (k, v) in &self.overridden {
            s.push('@');
            let _ = write!(s, "{k}={}", crate::number_text::shortest(*v));
        }
        if let Some(digest) = &self.model_digest {
            let _ = write!(s, "@model={digest}");
        }
        s
    }

    /// The `--model` file's digest as the label shows it (`None`: the embedded body).
    pub(crate) fn model_digest(&self) -> Option<&str> {
        self.model_digest.as_deref()
    }

    /// The env this config describes.
    pub fn build(&self) -> Result<Box<dyn Env>, EnvError> {
        (self.spec.build)(self)
    }

    /// The MJCF the task runs: the `--model` file's bytes, or the embedded robot's;
    /// `None` for a task whose dynamics are code.
    pub(crate) fn model_bytes(&self) -> Result<Option<Vec<u8>>, EnvError> {
        if let Some(path) = &self.model {
            let bytes = std::fs::read(path)
                .map_err(|e| EnvError::Model(format!("cannot read {}: {e}", path.display())))?;
            let now = model_digest(&bytes);
            if self.model_digest.as_deref() != Some(now.as_str()) {
                return Err(EnvError::Model(format!(
                    "{} changed while the run was set up (SHA-256 {} at first, {now} now)",
                    path.display(),
                    self.model_digest.as_deref().unwrap_or("-")
                )));
            }
            return Ok(Some(bytes));
        }
        Ok(crate::envs::mujoco::robots::robot(self.spec.name).map(|r| r.xml.as_bytes().to_vec()))
    }
}

/// The first 8 hex digits of the SHA-256 of a model file's bytes: the `@model=` part of
/// an env label.
pub fn model_digest(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)[..4].iter().map(|b| format!("{b:02x}")).collect()
}

/// The `@model=` digest an env label names, if any.
pub(crate) fn label_model_digest(label: &str) -> Option<&str> {
    label.split('@').skip(1).find_map(|part| part.strip_prefix("model="))
}

/// Parses one `KEY=VALUE` env parameter.
pub(crate) fn parse_param(_env: &str, kv: &str) -> Result<(String, f64), EnvError> {
    let Some((k, v)) = kv.split_once('=').filter(|(k, _)| !k.trim().is_empty()) else {
        return Err(EnvError::ParamSyntax { arg: kv.to_string() });
    };
    let key = k.trim().to_string();
    let value: f64 = v
        .trim()
        .parse()
        .map_err(|_| EnvError::ParamNotANumber { key: key.clone(), text: v.to_string() })?;
    Ok((key, value))
}

/// The `mctspo envs` listing: one line per task.
pub fn describe_all() -> String {
    let mut s = String::from("name\tobs_dim\tact_dim\thorizon\tfamily\tparams\tgoal_bonus\n");
    for spec in all() {
        let params: Vec<String> = spec
            .all_params()
            .iter()
            .map(|p| format!("{}={} [{}, {}]", p.name, p.default, p.min, p.max))
            .collect();
        let _ = writeln!(
            s,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}",
            spec.name,
            spec.obs_dim,
            spec.act_dim,
            spec.horizon,
            spec.family.name(),
            params.join("; "),
            spec.goal_bonus.map_or("-".to_string(), |b| b.to_string())
        );
    }
    s
}
