//! The tasks stepped from outside, under gymnasium's contract: one episode at a time
//! with `terminated` and `truncated` apart (`episode`), many at once on worker threads
//! with next-step autoreset ([`vector`]), their frames ([`render`]), and a trial that charges and records every
//! episode as a run of the harness does ([`trial`]). The Python package (`python/`)
//! converts and calls these; nothing of a task's physics, reward or step accounting is
//! written again there.

pub(crate) mod episode;
pub mod render;
pub mod state;
pub mod trial;
pub mod vector;
pub(crate) mod vector_trial;

pub use episode::{EpisodeEnv, StepError, Transition};
pub use render::EnvRenderer;
pub use trial::{Trial, TrialError, TrialSpec};
pub use vector::{VectorEnv, VectorOutputs};
pub use vector_trial::VectorTrial;
