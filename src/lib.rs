//! # mctspo
//!
//! A benchmark harness for policy search on sparse- and deceptive-reward control tasks,
//! reproducing "Monte-Carlo Tree Search for Policy Optimization" (MCTSPO, IJCAI 2019).
//!
//! The big picture:
//! - [`envs`]: the six tasks behind one [`envs::Env`] contract and a name registry;
//! - [`policy`]: the deterministic MLP every search mutates, its seeded init and
//!   mutation directions, and the one fold that builds a policy from its seed chain;
//! - [`algos`]: MCTSPO, Deep GA with safe mutation, TRPO, and the safe mutation itself;
//! - [`rollout`]: one episode of a policy on an env ([`rollout_csv`]: `mctspo rollout`,
//!   a file of actions through a task); [`record`]: the step budget and the
//!   learning-curve files;
//! - [`sweep`] and [`report`]: grids of runs, Table 1, Figure 2 and the threshold check;
//!   [`sweep_estimate`]: a grid's cost from a short slice of each cell.
#![deny(unsafe_code)]

pub mod algos;
pub mod atomic_write;
pub mod bench;
pub mod checkpoint;
pub mod claim;
pub mod envs;
pub mod number_text;
pub mod policy;
pub mod progress;
pub mod record;
pub mod report;
pub mod rollout;
pub mod rollout_csv;
pub mod run_record;
pub mod stderr;
pub mod sweep;
pub mod sweep_estimate;
