//! The machinery behind every algorithm's hyperparameters: one declaration per setting.
//!
//! `algo_settings!` declares an algorithm's checked settings type. Each setting is
//! written once, as a line of that declaration (its field, type, flag, default per task
//! family, label rule, check and `--help` text), and everything else follows from the
//! line: the command-line flag (`AlgoFlags` in the binary registers the registry's
//! `all_flags`), the parse and range check, the config label, and the key in the record's
//! `config` object (the flag name with `-` as `_`).
//!
//! The command line hands the flags over as text ([`RawSettings`]); only once the
//! algorithm is known are they parsed by the field's type, so a flag of another
//! algorithm is an error that names it.

use std::collections::BTreeMap;

use crate::envs::Family;
use crate::policy::Activation;
pub use crate::run::ConfigError;
use serde_json::{Map, Value};

/// The most iterations a per-step count setting takes (episodes per evaluation, CG
/// iterations): beyond it a single step would outlast any budget.
pub(crate) const MAX_ITERATIONS_SETTING: usize = 1000;

/// A type a hyperparameter can have: parsed from its flag's text, written to and read
/// from the record's JSON, and shown in a config label.
pub(crate) trait SettingValue: Sized + Clone + PartialEq + std::fmt::Debug {
    /// What a parse failure says was expected.
    const EXPECTED: &'static str;
    /// The values a choice-valued setting can take (shown in `--help`), if it is one.
    const CHOICES: Option<&'static [&'static str]> = None;
    fn parse_text(text: &str) -> Option<Self>;
    fn to_json(&self) -> Value;
    fn from_json(v: &Value) -> Option<Self>;
    /// How the value stands in a config label (`label_number` for numbers).
    fn label(&self) -> String;
}

/// A number in a config label: Rust's shortest round-trip form, or the exponent form
/// when that is longer than 12 characters, so any accepted value gives a short, valid
/// file name (`1e300`, never three hundred digits).
pub(crate) fn label_number(v: f64) -> String {
    crate::number_text::shortest(v)
}

impl SettingValue for f64 {
    const EXPECTED: &'static str = "a number";
    fn parse_text(text: &str) -> Option<Self> {
        text.trim().parse().ok()
    }
    fn to_json(&self) -> Value {
        serde_json::json!(self)
    }
    fn from_json(v: &Value) -> Option<Self> {
        v.as_f64()
    }
    fn label(&self) -> String {
        label_number(*self)
    }
}

impl SettingValue for usize {
    const EXPECTED: &'static str = "a whole number";
    fn parse_text(text: &str) -> Option<Self> {
        text.trim().parse().ok()
    }
    fn to_json(&self) -> Value {
        serde_json::json!(self)
    }
    fn from_json(v: &Value) -> Option<Self> {
        v.as_u64().and_then(|n| usize::try_from(n).ok())
    }
    fn label(&self) -> String {
        let s = self.to_string();
        if s.len() > 12 { label_number(*self as f64) } else { s }
    }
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
    pub(crate) fn name(self) -> &'static str {
        match self {
            Q0::Zero => "zero",
            Q0::NegInf => "neg-inf",
        }
    }
    pub(crate) fn value(self) -> f64 {
        match self {
            Q0::Zero => 0.0,
            Q0::NegInf => f64::NEG_INFINITY,
        }
    }
}

/// A setting that takes one of a few named values: its text, JSON and label are the
/// value's `name()`, and every value passes its check. Any algorithm's folder declares
/// its own with it (`novelty_search::Variant`).
macro_rules! choice_setting {
    ($ty:ty, $expected:literal, [$($name:literal => $variant:expr),+ $(,)?]) => {
        impl $crate::algos::settings::SettingValue for $ty {
            const EXPECTED: &'static str = $expected;
            const CHOICES: Option<&'static [&'static str]> = Some(&[$($name),+]);
            fn parse_text(text: &str) -> Option<Self> {
                match text.trim() {
                    $($name => Some($variant),)+
                    _ => None,
                }
            }
            fn to_json(&self) -> serde_json::Value {
                serde_json::Value::String(self.name().to_string())
            }
            fn from_json(v: &serde_json::Value) -> Option<Self> {
                v.as_str().and_then(Self::parse_text)
            }
            fn label(&self) -> String {
                self.name().to_string()
            }
        }

        impl $crate::algos::settings::Checkable for $ty {
            fn check(
                &self,
                _: &'static str,
                _: $crate::algos::settings::Check,
            ) -> Result<(), $crate::algos::settings::ConfigError> {
                Ok(())
            }
        }
    };
}
pub(crate) use choice_setting;

choice_setting!(Q0, "zero or neg-inf", ["zero" => Q0::Zero, "neg-inf" => Q0::NegInf]);
choice_setting!(Activation, "relu or tanh", ["relu" => Activation::Relu, "tanh" => Activation::Tanh]);

/// A setting's range, checked once when the settings are built.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Check {
    /// Any value of the type.
    Any,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// A number in (0, 1].
    UnitOpenClosed,
    /// A number in [0, 1].
    UnitClosed,
    /// A whole number in [min, max].
    Count { min: usize, max: usize },
}

/// Implemented by the types [`Check`] applies to.
pub(crate) trait Checkable {
    fn check(&self, flag: &'static str, check: Check) -> Result<(), ConfigError>;
}

impl Checkable for f64 {
    fn check(&self, flag: &'static str, check: Check) -> Result<(), ConfigError> {
        let v = *self;
        let (ok, expected) = match check {
            Check::Any => (true, String::new()),
            Check::Positive => (v.is_finite() && v > 0.0, "a finite number > 0".into()),
            Check::NonNegative => (v.is_finite() && v >= 0.0, "a finite number >= 0".into()),
            Check::UnitOpenClosed => (v > 0.0 && v <= 1.0, "a number in (0, 1]".into()),
            Check::UnitClosed => ((0.0..=1.0).contains(&v), "a number in [0, 1]".into()),
            Check::Count { .. } => (false, "a whole number".into()),
        };
        if ok {
            Ok(())
        } else {
            Err(ConfigError::OutOfRange { flag, value: label_number(v), expected })
        }
    }
}

impl Checkable for usize {
    fn check(&self, flag: &'static str, check: Check) -> Result<(), ConfigError> {
        match check {
            Check::Any => Ok(()),
            Check::Count { min, max } if (min..=max).contains(self) => Ok(()),
            Check::Count { min, max } => Err(ConfigError::OutOfRange {
                flag,
                value: self.to_string(),
                expected: format!("a whole number in [{min}, {max}]"),
            }),
            _ => unreachable!("whole-number settings use Check::Count or Check::Any"),
        }
    }
}

/// Where a setting stands in the config label.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Label {
    /// Always, as `<prefix><value>` (the family's grid settings: `k0.5_a0.5_c1.414`).
    Grid(&'static str),
    /// As `_<prefix><value>` when the value differs from the family's default.
    IfChanged(&'static str),
    /// As `IfChanged`, and the record's `config` holds the key only when the value
    /// differs from the default, so the records of runs that leave it alone keep the bytes
    /// they had before the setting existed (MCTSPO's gradient rollout). Its default must
    /// not depend on the family (`to_json` compares against the classic default; a unit
    /// test checks each such setting).
    Optional(&'static str),
}

impl Label {
    /// Whether a default value stays out of the record's `config`.
    pub(crate) fn omits_default(self) -> bool {
        matches!(self, Label::Optional(_))
    }
}

/// One command-line flag of one algorithm.
#[derive(Clone, Copy, Debug)]
pub struct FlagDef {
    /// The flag without `--` (`n-ca`).
    pub flag: &'static str,
    /// The `--help` text.
    pub help: &'static str,
    /// The default, as `--help` states it.
    pub default: &'static str,
    /// The accepted values, for a choice setting.
    pub choices: Option<&'static [&'static str]>,
}

/// Algorithm flags as given (flag name without `--` -> text), before the algorithm is
/// known. Sweep presets build theirs the same way.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawSettings {
    values: BTreeMap<String, String>,
}

impl RawSettings {
    /// No settings given.
    pub fn new() -> Self {
        Self::default()
    }

    /// `[("k", "0.3"), ("alpha", "0.3")]`.
    pub fn from_pairs(pairs: &[(&str, &str)]) -> Self {
        let mut s = Self::new();
        for (k, v) in pairs {
            s.set(k, v);
        }
        s
    }

    /// Sets (or replaces) a flag's text.
    pub(crate) fn set(&mut self, flag: &str, text: &str) {
        self.values.insert(flag.to_string(), text.to_string());
    }

    /// Adds a flag's text; giving one flag twice is an error.
    pub fn insert_once(&mut self, flag: &str, text: &str) -> Result<(), ConfigError> {
        if let Some(first) = self.values.get(flag) {
            return Err(ConfigError::Repeated {
                flag: flag.to_string(),
                first: first.clone(),
                second: text.to_string(),
            });
        }
        self.set(flag, text);
        Ok(())
    }

    /// Whether no setting was given.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Whether `--flag` was given.
    pub fn contains(&self, flag: &str) -> bool {
        self.values.contains_key(flag)
    }

    /// The flag's value parsed as `T`, if given.
    pub(crate) fn get<T: SettingValue>(
        &self,
        flag: &'static str,
    ) -> Result<Option<T>, ConfigError> {
        match self.values.get(flag) {
            None => Ok(None),
            Some(text) => T::parse_text(text).map(Some).ok_or_else(|| ConfigError::Unparsable {
                flag,
                value: text.clone(),
                expected: T::EXPECTED,
            }),
        }
    }

    /// An error naming the first given flag that `flags` does not hold.
    pub(crate) fn reject_others(
        &self,
        algo: &'static str,
        flags: &[FlagDef],
    ) -> Result<(), ConfigError> {
        match self.values.keys().find(|k| !flags.iter().any(|f| f.flag == k.as_str())) {
            Some(flag) => Err(ConfigError::NotForAlgo { flag: flag.clone(), algo }),
            None => Ok(()),
        }
    }
}

/// Reads a setting from a record's `config` object (the flag name with `-` as `_`);
/// a key a record does not have takes the default.
pub(crate) fn from_record<T: SettingValue>(
    config: &Map<String, Value>,
    key: &str,
    default: T,
) -> Result<T, ConfigError> {
    match config.get(key) {
        None => Ok(default),
        Some(v) => T::from_json(v).ok_or_else(|| ConfigError::BadRecordValue {
            key: key.to_string(),
            value: v.to_string(),
        }),
    }
}

/// The JSON key of a flag: `n-ca` -> `n_ca`.
pub(crate) fn json_key(flag: &str) -> String {
    flag.replace('-', "_")
}

/// What the registry and the driver use of an algorithm's settings type; implemented by
/// `algo_settings!`.
pub trait AlgoSettings: Clone + PartialEq + std::fmt::Debug + Sized + Send + Sync {
    /// The command-line flags, one per setting.
    fn flags() -> &'static [FlagDef];
    /// Fills the family's defaults and checks every value.
    fn from_settings(family: Family, s: &RawSettings) -> Result<Self, ConfigError>;
    /// The settings a record's `config` states.
    fn from_record(family: Family, config: &Map<String, Value>) -> Result<Self, ConfigError>;
    /// Every setting, keyed by flag name with `-` as `_`.
    fn to_json(&self) -> Map<String, Value>;
    /// The config label's parts.
    fn label_parts(&self, family: Family) -> Vec<String>;
}

/// Declares an algorithm's checked settings type. Each line:
/// `field: Type = |family| default, flag "name", label Label::..., check Check::..., help "...";`
/// or `shared NAME;`, where `NAME` is a macro in scope holding lines several algorithms
/// declare alike ([`hidden_activation_setting`], the ES family's `es_step_settings`): they
/// take that place, so the order of flags, labels and keys is as written.
macro_rules! algo_settings {
    (
        $(#[$meta:meta])*
        pub struct $name:ident for $algo:literal { $($body:tt)* }
    ) => {
        $crate::algos::settings::algo_settings! {
            @munch [$(#[$meta])* pub struct $name for $algo] [] $($body)*
        }
    };
    // One `shared` entry: the named macro appends its lines and goes on munching.
    (@munch $head:tt [$($done:tt)*] shared $group:ident; $($rest:tt)*) => {
        $group! { @append $head [$($done)*] $($rest)* }
    };
    (@munch $head:tt [$($done:tt)*]
        $field:ident : $ty:ty = $default:expr,
        flag $flag:literal, label $label:expr, check $check:expr,
        default_help $dhelp:literal, help $help:literal;
        $($rest:tt)*
    ) => {
        $crate::algos::settings::algo_settings! {
            @munch $head [$($done)*
                $field : $ty = $default, flag $flag, label $label, check $check,
                default_help $dhelp, help $help;
            ] $($rest)*
        }
    };
    (@munch [$($head:tt)*] [$($done:tt)*]) => {
        $crate::algos::settings::algo_settings! { @declare $($head)* { $($done)* } }
    };
    (@declare
        $(#[$meta:meta])*
        pub struct $name:ident for $algo:literal {
            $(
                $field:ident : $ty:ty = $default:expr,
                flag $flag:literal, label $label:expr, check $check:expr,
                default_help $dhelp:literal, help $help:literal;
            )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq)]
        pub struct $name {
            $( #[doc = $help] pub $field: $ty, )+
        }

        impl $name {
            /// The algorithm's command-line flags.
            pub const FLAGS: &'static [$crate::algos::settings::FlagDef] = &[$(
                $crate::algos::settings::FlagDef {
                    flag: $flag,
                    help: $help,
                    default: $dhelp,
                    choices: <$ty as $crate::algos::settings::SettingValue>::CHOICES,
                },
            )+];

            /// Every setting at the family's default.
            pub fn defaults(family: $crate::envs::Family) -> Self {
                let _ = family;
                Self { $( $field: ($default)(family), )+ }
            }

            /// Fills the family's defaults and checks every value. A flag of another
            /// algorithm is an error naming it.
            pub fn from_settings(
                family: $crate::envs::Family,
                s: &$crate::algos::settings::RawSettings,
            ) -> Result<Self, $crate::algos::settings::ConfigError> {
                use $crate::algos::settings::Checkable;
                s.reject_others($algo, Self::FLAGS)?;
                let d = Self::defaults(family);
                let c = Self {
                    $( $field: {
                        let v: $ty = s.get::<$ty>($flag)?.unwrap_or(d.$field);
                        v.check($flag, $check)?;
                        v
                    }, )+
                };
                c.check_together()?;
                Ok(c)
            }

            /// The settings a record's `config` object states (missing keys take the
            /// family's default), checked as on the command line.
            pub fn from_record(
                family: $crate::envs::Family,
                config: &serde_json::Map<String, serde_json::Value>,
            ) -> Result<Self, $crate::algos::settings::ConfigError> {
                use $crate::algos::settings::Checkable;
                let d = Self::defaults(family);
                let c = Self {
                    $( $field: {
                        let key = $crate::algos::settings::json_key($flag);
                        let v: $ty = $crate::algos::settings::from_record(config, &key, d.$field)?;
                        v.check($flag, $check)?;
                        v
                    }, )+
                };
                c.check_together()?;
                Ok(c)
            }

            /// Every setting, keyed by flag name with `-` as `_` (a `Label::Optional` one
            /// only when it is not its default).
            pub fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
                use $crate::algos::settings::{Label, SettingValue};
                let d = Self::defaults($crate::envs::Family::Classic);
                let _ = &d;
                let mut m = serde_json::Map::new();
                $(
                    let label: Label = $label;
                    if !label.omits_default() || self.$field != d.$field {
                        m.insert($crate::algos::settings::json_key($flag), self.$field.to_json());
                    }
                )+
                m
            }

            /// The config label's parts, in declaration order.
            pub fn label_parts(&self, family: $crate::envs::Family) -> Vec<String> {
                use $crate::algos::settings::{Label, SettingValue};
                let d = Self::defaults(family);
                let mut parts = Vec::new();
                $(
                    match $label {
                        Label::Grid(prefix) => parts.push(format!("{prefix}{}", self.$field.label())),
                        Label::IfChanged(prefix) | Label::Optional(prefix) => {
                            if self.$field != d.$field {
                                parts.push(format!("{prefix}{}", self.$field.label()));
                            }
                        }
                    }
                )+
                parts
            }
        }

        impl $crate::algos::settings::AlgoSettings for $name {
            fn flags() -> &'static [$crate::algos::settings::FlagDef] {
                Self::FLAGS
            }
            fn from_settings(
                family: $crate::envs::Family,
                s: &$crate::algos::settings::RawSettings,
            ) -> Result<Self, $crate::algos::settings::ConfigError> {
                $name::from_settings(family, s)
            }
            fn from_record(
                family: $crate::envs::Family,
                config: &serde_json::Map<String, serde_json::Value>,
            ) -> Result<Self, $crate::algos::settings::ConfigError> {
                $name::from_record(family, config)
            }
            fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
                $name::to_json(self)
            }
            fn label_parts(&self, family: $crate::envs::Family) -> Vec<String> {
                $name::label_parts(self, family)
            }
        }
    };
}
pub(crate) use algo_settings;

/// `shared hidden_activation_setting;`: the deterministic MLP's hidden activation, which
/// every algorithm searching that policy declares (MCTSPO, Deep GA, the ES family).
macro_rules! hidden_activation_setting {
    (@append $head:tt [$($done:tt)*] $($rest:tt)*) => {
        $crate::algos::settings::algo_settings! {
            @munch $head [$($done)*
                hidden_activation: $crate::policy::Activation =
                    |_| $crate::policy::Activation::Relu, flag "hidden-activation",
                    label $crate::algos::settings::Label::IfChanged("act"),
                    check $crate::algos::settings::Check::Any, default_help "relu",
                    help "Hidden activation of the deterministic MLP: relu (authors' code) or tanh (paper text).";
            ] $($rest)*
        }
    };
}
pub(crate) use hidden_activation_setting;

/// The family-dependent defaults.
pub(crate) fn by_family<T>(classic: T, mujoco: T) -> impl Fn(Family) -> T
where
    T: Copy,
{
    move |family| match family {
        Family::Classic => classic,
        Family::Mujoco => mujoco,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_take_the_exponent_form_in_labels() {
        assert_eq!(label_number(0.5), "0.5");
        assert_eq!(label_number(1.414), "1.414");
        assert_eq!(label_number(1e300), "1e300");
        assert_eq!(label_number(1e-300), "1e-300");
        assert_eq!(label_number(123456789012.0), "123456789012");
        assert_eq!(100_000_000_000_000usize.label(), "1e14");
    }

    #[test]
    fn raw_settings_parse_by_type_and_refuse_repeats() {
        let mut s = RawSettings::new();
        s.insert_once("k", "0.3").unwrap();
        assert!(matches!(s.insert_once("k", "0.4"), Err(ConfigError::Repeated { .. })));
        assert_eq!(s.get::<f64>("k").unwrap(), Some(0.3));
        s.set("q0", "neg-inf");
        assert_eq!(s.get::<Q0>("q0").unwrap(), Some(Q0::NegInf));
        s.set("q0", "none");
        assert!(matches!(s.get::<Q0>("q0"), Err(ConfigError::Unparsable { .. })));
        s.set("n-ca", "-1");
        assert!(s.get::<usize>("n-ca").is_err());
    }
}
