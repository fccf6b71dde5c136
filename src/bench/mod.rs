//! `mctspo bench`: throughput measurements printed as `key=value` lines.
pub mod trpo;
