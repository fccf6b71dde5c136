//! From a preset and the command line's filters to the list of runs with stable indices
//! ([`planner`]), each with its resume state ([`planned_run`], over the checks of the
//! record at its place in [`record_checks`]), the flags with a grammar of their own
//! ([`flags`]) and the plan files under `<out>/.sweep/` ([`plan_file`]).

pub(crate) mod flags;
pub(crate) mod plan_file;
pub(crate) mod planned_run;
pub(crate) mod planner;
pub(crate) mod record_checks;

pub(crate) use flags::parse_shard;
pub use plan_file::write_plan;
pub use planned_run::{PlannedRun, ResumeState, total_line};
pub use planner::{SweepOptions, plan};
pub(crate) use record_checks::{plan_mismatch, record_damage, set_aside_damaged};
