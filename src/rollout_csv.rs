//! `mctspo rollout`: a file of actions through a task, every step written as CSV
//! (docs/design.md §6).
//!
//! Input: the header `a0,...,a{n-1}` (n = the task's action dimension), then one row of n
//! finite numbers per step; blank lines are skipped. The whole file is checked before the
//! task runs, so a malformed row is an error (naming its line) even if the episode would
//! have ended before it.
//!
//! Output: the header `t,a0,...,obs0,...,reward,done,truncated`, the reset row (t = 0,
//! empty action and reward cells), then one row per step with the action as given, the
//! observation after the step and the reward. The rollout stops at the task's
//! termination, at the horizon or at the end of the actions, whichever comes first;
//! `done` = 1 on a step that ends the episode by termination or horizon, `truncated` = 1
//! only when the horizon ended it and the task did not terminate on that step. Floats use
//! Rust's `{}`, which round-trips f64 exactly.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::envs::{EnvConfig, EnvError};

/// Why an actions file could not be run.
#[derive(Debug, Error)]
pub enum RolloutError {
    /// The file could not be read.
    #[error("cannot read actions file {path}: {cause}")]
    Read {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        cause: io::Error,
    },
    /// The file is empty.
    #[error("actions file is empty: expected the header `{expected}`")]
    Empty {
        /// What was expected.
        expected: String,
    },
    #[error(
        "actions file line 1: header `{found}` does not fit env `{env}`: expected `{expected}`"
    )]
    /// The header does not fit the task.
    Header {
        /// The task's name.
        env: String,
        /// What was found.
        found: String,
        /// What was expected.
        expected: String,
    },
    /// A line with the wrong number of values.
    #[error("actions file line {line}: {found} values, expected {expected} (one per action)")]
    Width {
        /// The line number.
        line: usize,
        /// What was found.
        found: usize,
        /// What was expected.
        expected: usize,
    },
    /// A value that is not a finite number.
    #[error("actions file line {line}, column a{column}: `{value}` is not a finite number")]
    NotANumber {
        /// The line number.
        line: usize,
        /// The column number.
        column: usize,
        /// The value given.
        value: String,
    },
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Build(EnvError),
    /// The task failed at a step.
    #[error("env `{env}` at step {step}: {cause}")]
    Env {
        /// The task's name.
        env: String,
        /// The step number.
        step: usize,
        /// The underlying error.
        cause: EnvError,
    },
    /// The rollout could not be written.
    #[error("writing the rollout: {0}")]
    Write(io::Error),
}

// Not `#[from]`: the cause is in the message already, so an error chain shows it once.
impl From<io::Error> for RolloutError {
    fn from(e: io::Error) -> Self {
        RolloutError::Write(e)
    }
}

/// A parsed actions file: `len()` rows of `act_dim` values, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Actions {
    pub(crate) act_dim: usize,
    pub(crate) values: Vec<f64>,
}

impl Actions {
    /// Steps (rows).
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.act_dim).unwrap_or(0)
    }
    /// Whether there is no step.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// The actions of step `t`.
    pub fn row(&self, t: usize) -> &[f64] {
        &self.values[t * self.act_dim..(t + 1) * self.act_dim]
    }
}

/// `a0,a1,...,a{n-1}`.
pub(crate) fn action_header(act_dim: usize) -> String {
    (0..act_dim).map(|i| format!("a{i}")).collect::<Vec<_>>().join(",")
}

/// Parses an actions file's text for a task named `env` with `act_dim` actions.
pub(crate) fn parse_actions(
    text: &str,
    env: &str,
    act_dim: usize,
) -> Result<Actions, RolloutError> {
    let expected = action_header(act_dim);
    let mut lines = text.lines().enumerate();
    let Some((_, header)) = lines.next() else {
        return Err(RolloutError::Empty { expected });
    };
    let header = header.trim_start_matches('\u{feff}');
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let fits =
        names.len() == act_dim && names.iter().enumerate().all(|(i, n)| *n == format!("a{i}"));
    if !fits {
        return Err(RolloutError::Header {
            env: env.to_string(),
            found: header.trim().to_string(),
            expected,
        });
    }
    let mut values = Vec::new();
    for (index, line) in lines {
        let line_no = index + 1;
        if line.trim().is_empty() {
            continue;
        }
        let found = line.split(',').count();
        if found != act_dim {
            return Err(RolloutError::Width { line: line_no, found, expected: act_dim });
        }
        for (column, cell) in line.split(',').enumerate() {
            let cell = cell.trim();
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    return Err(RolloutError::NotANumber {
                        line: line_no,
                        column,
                        value: cell.to_string(),
                    });
                }
            }
        }
    }
    Ok(Actions { act_dim, values })
}

/// Reads and parses an actions file for `config`'s task.
pub fn read_actions(path: &Path, config: &EnvConfig) -> Result<Actions, RolloutError> {
    let text = std::fs::read_to_string(path)
        .map_err(|cause| RolloutError::Read { path: path.to_path_buf(), cause })?;
    parse_actions(&text, config.name(), config.spec.act_dim)
}

/// How a rollout ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RolloutSummary {
    /// Env steps taken.
    pub(crate) steps: usize,
    /// Sum of the rewards.
    pub(crate) ret: f64,
    /// The task terminated (goal or failure) on the last step.
    pub(crate) terminated: bool,
    /// The horizon ended the episode and the task did not terminate on that step.
    pub(crate) truncated: bool,
}

/// Runs `actions` through a fresh env of `config` and writes the rollout CSV to `out`.
pub fn run_rollout(
    config: &EnvConfig,
    actions: &Actions,
    out: &mut dyn Write,
) -> Result<RolloutSummary, RolloutError> {
    let mut env = config.build().map_err(RolloutError::Build)?;
    let (obs_dim, act_dim) = (env.obs_dim(), env.act_dim());
    if actions.act_dim != act_dim {
        return Err(RolloutError::Header {
            env: config.name().to_string(),
            found: action_header(actions.act_dim),
            expected: action_header(act_dim),
        });
    }
    let horizon = config.horizon();
    let mut obs = vec![0.0; obs_dim];

    write!(out, "t,{}", action_header(act_dim))?;
    for i in 0..obs_dim {
        write!(out, ",obs{i}")?;
    }
    writeln!(out, ",reward,done,truncated")?;

    env.reset(&mut obs);
    write!(out, "0")?;
    for _ in 0..act_dim {
        write!(out, ",")?;
    }
    write_floats(out, &obs)?;
    writeln!(out, ",,0,0")?;

    let mut summary = RolloutSummary { steps: 0, ret: 0.0, terminated: false, truncated: false };
    for t in 1..=horizon.min(actions.len()) {
        let action = actions.row(t - 1);
        let step = env.step(action, &mut obs).map_err(|cause| RolloutError::Env {
            env: config.name().to_string(),
            step: t,
            cause,
        })?;
        summary.steps = t;
        summary.ret += step.reward;
        summary.terminated = step.done;
        summary.truncated = t == horizon && !step.done;
        let done = step.done || t == horizon;
        write!(out, "{t}")?;
        write_floats(out, action)?;
        write_floats(out, &obs)?;
        writeln!(out, ",{},{},{}", step.reward, u8::from(done), u8::from(summary.truncated))?;
        if step.done {
            break;
        }
    }
    out.flush()?;
    Ok(summary)
}

/// `,x0,x1,...` with Rust's round-tripping `{}`.
fn write_floats(out: &mut dyn Write, xs: &[f64]) -> io::Result<()> {
    for x in xs {
        write!(out, ",{x}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_rows_and_skips_blank_lines() {
        let a = parse_actions("a0,a1\n1,2\n\n-0.5, 3e-1 \r\n", "x", 2).unwrap();
        assert_eq!(a.len(), 2);
        assert_eq!(a.row(0), &[1.0, 2.0]);
        assert_eq!(a.row(1), &[-0.5, 0.3]);
    }

    #[test]
    fn bad_rows_name_their_line() {
        let e = parse_actions("a0\n1\n2,3\n", "x", 1).unwrap_err();
        assert!(matches!(e, RolloutError::Width { line: 3, found: 2, expected: 1 }), "{e}");
        let e = parse_actions("a0\n1\n\nabc\n", "x", 1).unwrap_err();
        assert!(matches!(e, RolloutError::NotANumber { line: 4, column: 0, .. }), "{e}");
        assert!(e.to_string().contains("line 4"), "{e}");
        let e = parse_actions("a0\nnan\n", "x", 1).unwrap_err();
        assert!(matches!(e, RolloutError::NotANumber { line: 2, .. }), "{e}");
        let e = parse_actions("a0,a1\n1\n", "x", 1).unwrap_err();
        assert!(matches!(e, RolloutError::Header { .. }), "{e}");
        let e = parse_actions("", "x", 1).unwrap_err();
        assert!(matches!(e, RolloutError::Empty { .. }), "{e}");
    }
}
