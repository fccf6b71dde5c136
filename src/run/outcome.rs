//! What a search hands the driver when it ends.

use serde_json::{Map, Value};

use super::recorder::BestPolicy;

/// What a search ends with: what `replay` needs, and the algorithm's counters for the
/// record (keys beside the standard ones, so they must not reuse one).
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    pub(crate) best_policy: Option<BestPolicy>,
    pub(crate) extra: Map<String, Value>,
}
