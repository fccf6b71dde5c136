//! MuJoCo 2.2.2 behind a safe layer, and the locomotion tasks on it.
//!
//! - [`model`] / `data`: `Model` (owned mjModel, `Send + Sync`, shared as
//!   `Arc<Model>`) and `Data` (owned mjData, `Send`, holds its `Arc<Model>`). All
//!   stepping goes through the C guard of `mujoco-sys`: a MuJoCo fatal error comes back as
//!   [`MjError::Fatal`] (never "Press Enter", exit or MUJOCO_LOG.TXT), and each call
//!   reports the warning counters that moved, including MuJoCo's silent NaN reset.
//! - [`locomotion`]: the one task (Roboschool observation, MCTSPO sparse reward);
//!   [`robots`]: Hopper, HalfCheetah and Ant as registry entries, each with two bodies
//!   (`models/*.xml`, Roboschool's robots as Bullet built them; `models/gym/*.xml`, gym's,
//!   registered as `<robot>-gym`). The MJCF files are embedded in the binary and loaded
//!   through an in-memory mjVFS.
//! - [`probe`]: the measurements compared with pybullet's robots (`tests/data/bullet/`).

pub(crate) mod data;
pub(crate) mod error;
pub mod locomotion;
pub mod model;
pub mod probe;
pub mod robots;

pub use data::{Contact, Data, StepReport, Warning};
pub use error::MjError;
pub use locomotion::{Locomotion, Robot};
pub use model::{JointType, Model, ObjType};
pub(crate) use robots::{
    ANT_GYM_SPEC, ANT_SPEC, HALF_CHEETAH_GYM_SPEC, HALF_CHEETAH_SPEC, HOPPER_GYM_SPEC, HOPPER_SPEC,
};
