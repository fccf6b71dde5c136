//! Algorithm hyperparameters, validated once into checked types (linfa style).
//!
//! [`AlgoSettings`] is what the command line (or a sweep preset) supplies: every field
//! optional. [`AlgoConfig::new`] fills the defaults of design.md §2/§6 for the task's
//! family, rejects out-of-range values, and gives the run's config label and the JSON
//! `config` object.

use serde_json::{Map, Value, json};
use thiserror::Error;

use crate::envs::Family;
use crate::policy::Activation;

#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("unknown algo `{0}` (known: mctspo, deep-ga, trpo)")]
    UnknownAlgo(String),
    #[error("--{flag} {value} is out of range: expected {expected}")]
    OutOfRange { flag: &'static str, value: String, expected: &'static str },
    #[error("--{flag} does not apply to --algo {algo}")]
    NotForAlgo { flag: &'static str, algo: &'static str },
}

/// The initial value of an edge's Q under MaxUCT backup.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Q0 {
    /// The paper-era code: Q floored at 0.
    Zero,
    /// The 2021 code: Q = the first backed-up value.
    NegInf,
}

impl Q0 {
    pub fn name(self) -> &'static str {
        match self {
            Q0::Zero => "zero",
            Q0::NegInf => "neg-inf",
        }
    }
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "zero" => Ok(Q0::Zero),
            "neg-inf" => Ok(Q0::NegInf),
            _ => Err(ConfigError::OutOfRange {
                flag: "q0",
                value: s.to_string(),
                expected: "zero or neg-inf",
            }),
        }
    }
    pub fn value(self) -> f64 {
        match self {
            Q0::Zero => 0.0,
            Q0::NegInf => f64::NEG_INFINITY,
        }
    }
}

/// Raw, optional algorithm flags as the CLI or a sweep preset gives them.
#[derive(Clone, Debug, Default)]
pub struct AlgoSettings {
    pub k: Option<f64>,
    pub alpha: Option<f64>,
    pub c: Option<f64>,
    pub dmax: Option<f64>,
    pub n_ca: Option<usize>,
    pub q0: Option<String>,
    pub hidden_activation: Option<String>,
    pub parallel_leaves: Option<usize>,
    pub population: Option<usize>,
    pub truncation: Option<usize>,
    pub elites: Option<usize>,
    pub episodes_per_eval: Option<usize>,
    pub max_kl: Option<f64>,
    pub batch: Option<usize>,
    pub cg_iters: Option<usize>,
    pub discount: Option<f64>,
    pub gae_lambda: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MctspoConfig {
    pub k: f64,
    pub alpha: f64,
    pub c: f64,
    pub dmax: f64,
    pub n_ca: usize,
    pub q0: Q0,
    pub hidden_activation: Activation,
    pub parallel_leaves: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct DeepGaConfig {
    pub population: usize,
    pub truncation: usize,
    pub elites: usize,
    pub dmax: f64,
    pub episodes_per_eval: usize,
    pub hidden_activation: Activation,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TrpoConfig {
    pub max_kl: f64,
    pub batch: usize,
    pub cg_iters: usize,
    pub discount: f64,
    pub gae_lambda: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum AlgoConfig {
    Mctspo(MctspoConfig),
    DeepGa(DeepGaConfig),
    Trpo(TrpoConfig),
}

pub const ALGO_NAMES: [&str; 3] = ["mctspo", "deep-ga", "trpo"];

fn positive(flag: &'static str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::OutOfRange { flag, value: v.to_string(), expected: "a finite number > 0" })
    }
}

fn unit_interval(flag: &'static str, v: f64, expected: &'static str) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(ConfigError::OutOfRange { flag, value: v.to_string(), expected })
    }
}

fn at_least(
    flag: &'static str,
    v: usize,
    min: usize,
    expected: &'static str,
) -> Result<usize, ConfigError> {
    if v >= min {
        Ok(v)
    } else {
        Err(ConfigError::OutOfRange { flag, value: v.to_string(), expected })
    }
}

fn activation(s: &Option<String>) -> Result<Activation, ConfigError> {
    match s.as_deref() {
        None | Some("relu") => Ok(Activation::Relu),
        Some("tanh") => Ok(Activation::Tanh),
        Some(other) => Err(ConfigError::OutOfRange {
            flag: "hidden-activation",
            value: other.to_string(),
            expected: "relu or tanh",
        }),
    }
}

/// The default UCB constant: 1.414 for classic control, 10 for MuJoCo (author-impl §2.4).
pub fn default_c(family: Family) -> f64 {
    match family {
        Family::Classic => 1.414,
        Family::Mujoco => 10.0,
    }
}

/// The default TRPO batch: 1000 steps classic, 5000 MuJoCo.
pub fn default_trpo_batch(family: Family) -> usize {
    match family {
        Family::Classic => 1000,
        Family::Mujoco => 5000,
    }
}

impl AlgoConfig {
    /// Fills defaults for `family` and validates every value. Flags of another algorithm
    /// are an error, so a typo'd sweep never silently runs the defaults.
    pub fn new(algo: &str, family: Family, s: &AlgoSettings) -> Result<Self, ConfigError> {
        let reject = |set: bool, flag: &'static str, algo: &'static str| {
            if set { Err(ConfigError::NotForAlgo { flag, algo }) } else { Ok(()) }
        };
        match algo {
            "mctspo" => {
                let a = "mctspo";
                reject(s.population.is_some(), "population", a)?;
                reject(s.truncation.is_some(), "truncation", a)?;
                reject(s.elites.is_some(), "elites", a)?;
                reject(s.episodes_per_eval.is_some(), "episodes-per-eval", a)?;
                Self::reject_trpo(s, a)?;
                Ok(AlgoConfig::Mctspo(MctspoConfig {
                    k: positive("k", s.k.unwrap_or(0.5))?,
                    alpha: unit_interval("alpha", s.alpha.unwrap_or(0.5), "a number in (0, 1]")?,
                    c: {
                        let c = s.c.unwrap_or(default_c(family));
                        if !(c.is_finite() && c >= 0.0) {
                            return Err(ConfigError::OutOfRange {
                                flag: "c",
                                value: c.to_string(),
                                expected: "a finite number >= 0",
                            });
                        }
                        c
                    },
                    dmax: positive("dmax", s.dmax.unwrap_or(1.0))?,
                    n_ca: at_least("n-ca", s.n_ca.unwrap_or(4), 1, "a whole number >= 1")?,
                    q0: match &s.q0 {
                        None => Q0::Zero,
                        Some(q) => Q0::parse(q)?,
                    },
                    hidden_activation: activation(&s.hidden_activation)?,
                    parallel_leaves: at_least(
                        "parallel-leaves",
                        s.parallel_leaves.unwrap_or(1),
                        1,
                        "a whole number >= 1",
                    )?,
                }))
            }
            "deep-ga" => {
                let a = "deep-ga";
                reject(s.k.is_some(), "k", a)?;
                reject(s.alpha.is_some(), "alpha", a)?;
                reject(s.c.is_some(), "c", a)?;
                reject(s.n_ca.is_some(), "n-ca", a)?;
                reject(s.q0.is_some(), "q0", a)?;
                reject(s.parallel_leaves.is_some(), "parallel-leaves", a)?;
                Self::reject_trpo(s, a)?;
                let population =
                    at_least("population", s.population.unwrap_or(100), 2, "a whole number >= 2")?;
                let truncation = s.truncation.unwrap_or(20);
                if truncation < 1 || truncation > population {
                    return Err(ConfigError::OutOfRange {
                        flag: "truncation",
                        value: truncation.to_string(),
                        expected: "a whole number in [1, population]",
                    });
                }
                let elites = s.elites.unwrap_or(3);
                if elites > truncation {
                    return Err(ConfigError::OutOfRange {
                        flag: "elites",
                        value: elites.to_string(),
                        expected: "a whole number in [0, truncation]",
                    });
                }
                Ok(AlgoConfig::DeepGa(DeepGaConfig {
                    population,
                    truncation,
                    elites,
                    dmax: positive("dmax", s.dmax.unwrap_or(1.0))?,
                    episodes_per_eval: at_least(
                        "episodes-per-eval",
                        s.episodes_per_eval.unwrap_or(1),
                        1,
                        "a whole number >= 1",
                    )?,
                    hidden_activation: activation(&s.hidden_activation)?,
                }))
            }
            "trpo" => {
                let a = "trpo";
                reject(s.k.is_some(), "k", a)?;
                reject(s.alpha.is_some(), "alpha", a)?;
                reject(s.c.is_some(), "c", a)?;
                reject(s.n_ca.is_some(), "n-ca", a)?;
                reject(s.q0.is_some(), "q0", a)?;
                reject(s.parallel_leaves.is_some(), "parallel-leaves", a)?;
                reject(s.population.is_some(), "population", a)?;
                reject(s.truncation.is_some(), "truncation", a)?;
                reject(s.elites.is_some(), "elites", a)?;
                reject(s.episodes_per_eval.is_some(), "episodes-per-eval", a)?;
                reject(s.dmax.is_some(), "dmax", a)?;
                reject(s.hidden_activation.is_some(), "hidden-activation", a)?;
                Ok(AlgoConfig::Trpo(TrpoConfig {
                    max_kl: positive("max-kl", s.max_kl.unwrap_or(0.1))?,
                    batch: at_least(
                        "batch",
                        s.batch.unwrap_or(default_trpo_batch(family)),
                        1,
                        "a whole number >= 1",
                    )?,
                    cg_iters: at_least(
                        "cg-iters",
                        s.cg_iters.unwrap_or(10),
                        1,
                        "a whole number >= 1",
                    )?,
                    discount: unit_interval(
                        "discount",
                        s.discount.unwrap_or(0.99),
                        "a number in (0, 1]",
                    )?,
                    gae_lambda: {
                        let l = s.gae_lambda.unwrap_or(1.0);
                        if !(l.is_finite() && (0.0..=1.0).contains(&l)) {
                            return Err(ConfigError::OutOfRange {
                                flag: "gae-lambda",
                                value: l.to_string(),
                                expected: "a number in [0, 1]",
                            });
                        }
                        l
                    },
                }))
            }
            other => Err(ConfigError::UnknownAlgo(other.to_string())),
        }
    }

    fn reject_trpo(s: &AlgoSettings, algo: &'static str) -> Result<(), ConfigError> {
        for (set, flag) in [
            (s.max_kl.is_some(), "max-kl"),
            (s.batch.is_some(), "batch"),
            (s.cg_iters.is_some(), "cg-iters"),
            (s.discount.is_some(), "discount"),
            (s.gae_lambda.is_some(), "gae-lambda"),
        ] {
            if set {
                return Err(ConfigError::NotForAlgo { flag, algo });
            }
        }
        Ok(())
    }

    pub fn algo_name(&self) -> &'static str {
        match self {
            AlgoConfig::Mctspo(_) => "mctspo",
            AlgoConfig::DeepGa(_) => "deep-ga",
            AlgoConfig::Trpo(_) => "trpo",
        }
    }

    /// The run's config label (design.md §3): the family's grid settings, then
    /// `_<key><value>` for every other flag that differs from its default.
    pub fn label(&self, family: Family) -> String {
        let d = AlgoConfig::new(self.algo_name(), family, &AlgoSettings::default())
            .expect("defaults are valid");
        let mut s;
        let extra = |s: &mut String, key: &str, v: String, dv: String| {
            if v != dv {
                s.push('_');
                s.push_str(key);
                s.push_str(&v);
            }
        };
        match (self, &d) {
            (AlgoConfig::Mctspo(m), AlgoConfig::Mctspo(dm)) => {
                s = format!("k{}_a{}_c{}", m.k, m.alpha, m.c);
                extra(&mut s, "dmax", m.dmax.to_string(), dm.dmax.to_string());
                extra(&mut s, "nca", m.n_ca.to_string(), dm.n_ca.to_string());
                extra(&mut s, "q0", m.q0.name().into(), dm.q0.name().into());
                extra(
                    &mut s,
                    "act",
                    m.hidden_activation.name().into(),
                    dm.hidden_activation.name().into(),
                );
                extra(&mut s, "pl", m.parallel_leaves.to_string(), dm.parallel_leaves.to_string());
            }
            (AlgoConfig::DeepGa(g), AlgoConfig::DeepGa(dg)) => {
                s = format!("p{}", g.population);
                extra(&mut s, "trunc", g.truncation.to_string(), dg.truncation.to_string());
                extra(&mut s, "elites", g.elites.to_string(), dg.elites.to_string());
                extra(&mut s, "dmax", g.dmax.to_string(), dg.dmax.to_string());
                extra(
                    &mut s,
                    "epe",
                    g.episodes_per_eval.to_string(),
                    dg.episodes_per_eval.to_string(),
                );
                extra(
                    &mut s,
                    "act",
                    g.hidden_activation.name().into(),
                    dg.hidden_activation.name().into(),
                );
            }
            (AlgoConfig::Trpo(t), AlgoConfig::Trpo(dt)) => {
                s = format!("kl{}", t.max_kl);
                extra(&mut s, "batch", t.batch.to_string(), dt.batch.to_string());
                extra(&mut s, "cg", t.cg_iters.to_string(), dt.cg_iters.to_string());
                extra(&mut s, "gamma", t.discount.to_string(), dt.discount.to_string());
                extra(&mut s, "lambda", t.gae_lambda.to_string(), dt.gae_lambda.to_string());
            }
            _ => unreachable!("defaults of the same algo"),
        }
        s
    }

    /// Every setting, defaults included, keyed by flag name with `-` as `_`.
    pub fn to_json(&self) -> Map<String, Value> {
        let v = match self {
            AlgoConfig::Mctspo(m) => json!({
                "k": m.k, "alpha": m.alpha, "c": m.c, "dmax": m.dmax, "n_ca": m.n_ca,
                "q0": m.q0.name(), "hidden_activation": m.hidden_activation.name(),
                "parallel_leaves": m.parallel_leaves, "candidate_point": "parent",
            }),
            AlgoConfig::DeepGa(g) => json!({
                "population": g.population, "truncation": g.truncation, "elites": g.elites,
                "dmax": g.dmax, "episodes_per_eval": g.episodes_per_eval,
                "hidden_activation": g.hidden_activation.name(),
            }),
            AlgoConfig::Trpo(t) => json!({
                "max_kl": t.max_kl, "batch": t.batch, "cg_iters": t.cg_iters,
                "discount": t.discount, "gae_lambda": t.gae_lambda,
            }),
        };
        match v {
            Value::Object(m) => m,
            _ => unreachable!(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_follow_design_section_3() {
        let m = AlgoConfig::new("mctspo", Family::Classic, &AlgoSettings::default()).unwrap();
        assert_eq!(m.label(Family::Classic), "k0.5_a0.5_c1.414");
        let m = AlgoConfig::new("mctspo", Family::Mujoco, &AlgoSettings::default()).unwrap();
        assert_eq!(m.label(Family::Mujoco), "k0.5_a0.5_c10");
        let s = AlgoSettings {
            q0: Some("neg-inf".into()),
            k: Some(0.3),
            alpha: Some(0.3),
            ..Default::default()
        };
        let m = AlgoConfig::new("mctspo", Family::Classic, &s).unwrap();
        assert_eq!(m.label(Family::Classic), "k0.3_a0.3_c1.414_q0neg-inf");
        let g = AlgoConfig::new(
            "deep-ga",
            Family::Classic,
            &AlgoSettings { population: Some(500), ..Default::default() },
        )
        .unwrap();
        assert_eq!(g.label(Family::Classic), "p500");
        let t = AlgoConfig::new(
            "trpo",
            Family::Mujoco,
            &AlgoSettings { max_kl: Some(1.0), ..Default::default() },
        )
        .unwrap();
        assert_eq!(t.label(Family::Mujoco), "kl1");
    }

    #[test]
    fn out_of_range_values_are_rejected() {
        let bad = |s: AlgoSettings, algo: &str| AlgoConfig::new(algo, Family::Classic, &s).is_err();
        assert!(bad(AlgoSettings { k: Some(0.0), ..Default::default() }, "mctspo"));
        assert!(bad(AlgoSettings { alpha: Some(1.5), ..Default::default() }, "mctspo"));
        assert!(bad(AlgoSettings { dmax: Some(f64::NAN), ..Default::default() }, "mctspo"));
        assert!(bad(AlgoSettings { population: Some(10), ..Default::default() }, "mctspo"));
        assert!(bad(AlgoSettings::default(), "ppo"));
        assert!(bad(AlgoSettings { elites: Some(30), ..Default::default() }, "deep-ga"));
    }
}
