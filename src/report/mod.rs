//! Reports over a sweep directory: Table 1, Figure 2 and the threshold check.
//!
//! [`records`] reads the per-run files of design.md §3; [`summary`] groups them by
//! (env, algo, config) over complete trials; [`table`], [`plot`] and [`check`] render or
//! test those groups; [`order`] is the one ordering they all share.

pub mod check;
pub mod compare;
pub mod goal;
pub mod order;
pub mod plot;
pub mod records;
pub mod statistic;
pub mod stats;
pub mod summary;
pub mod table;
