//! Reports over a sweep directory: Table 1, Figure 2, the threshold check and the
//! comparison of two directories.
//!
//! [`records`] reads the per-run files of docs/outputs.md; `summary` groups them by
//! (env, algo, config) over complete trials; [`table`], [`plot`], [`check`] and
//! [`compare`] render or test those groups; [`statistic`] is what a cell reports, from
//! the pure functions of [`aggregates`] and each task's goal bonus (`goal`); `order` is the
//! one ordering they all share.

pub mod aggregates;
pub mod by_param;
pub mod check;
pub mod compare;
pub mod export;
pub(crate) mod goal;
pub(crate) mod order;
pub mod plot;
pub mod records;
pub mod statistic;
pub(crate) mod summary;
pub mod table;
