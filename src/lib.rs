//! # mctspo
//!
//! A benchmark harness for policy search on sparse- and deceptive-reward control tasks,
//! reproducing "Monte-Carlo Tree Search for Policy Optimization" (MCTSPO, IJCAI 2019).
//!
//! The big picture:
//! - [`envs`]: the six tasks behind one [`envs::Env`] contract and a name registry;
//! - [`policy`]: the deterministic MLP every search mutates, its seeded init and
//!   mutation directions, and the one fold that builds a policy from its seed chain;
//! - [`algos`]: the algorithms, one folder each behind one trait
//!   ([`algos::algorithm::Algorithm`]) and one registry ([`algos::registry`]);
//! - [`rollout`]: one episode of a policy on an env ([`rollout_csv`]: `mctspo rollout`,
//!   a file of actions through a task);
//! - [`run`]: one run from its spec to its files: the driver, the step budget and the
//!   learning-curve recorder, the record, checkpoints and the stop request;
//! - [`sweep`]: grids of runs (presets, plan, execution, claims, cost estimates);
//!   [`report`]: Table 1, Figure 2, the threshold check and the comparisons.
#![deny(unsafe_code)]
#![warn(unreachable_pub, missing_docs)]

pub mod algos;
pub mod atomic_write;
pub mod bench;
pub mod envs;
pub mod gym;
pub(crate) mod number_text;
pub mod policy;
pub mod progress;
pub mod render;
pub mod report;
pub mod rollout;
pub mod rollout_csv;
pub mod run;
pub mod stderr;
pub mod stop;
pub mod sweep;
pub(crate) mod timing;
pub mod video;
