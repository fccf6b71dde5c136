//! Frames of a task's current state, as gymnasium's `rgb_array` gives them: `(H, W, 3)`
//! bytes, rows top down.
//!
//! - The robots through MuJoCo 2.2.2's own renderer (`mjv_`/`mjr_`) on an EGL context that
//!   needs no display ([`mujoco`]): Mesa's software rasterizer on a CPU machine, a GPU's
//!   driver where there is one. The camera tracks the torso and keeps the goal in view.
//! - Acrobot, MountainCar and BipedalWalker drawn with tiny-skia (`classic`), laid out
//!   as gymnasium draws them.
//!
//! A renderer only reads the task ([`crate::envs::Env::view`]): an episode steps the same
//! bits with rendering on or off.

pub(crate) mod classic;
pub(crate) mod frame;
pub mod mujoco;

use thiserror::Error;

use crate::envs::{Env, EnvSpec, Family, View};
pub use frame::Frame;

/// Largest frame side accepted (MuJoCo's offscreen buffer is allocated at this size).
pub(crate) const MAX_SIDE: u32 = 4096;

/// Why a frame could not be drawn.
#[derive(Debug, Error)]
pub enum RenderError {
    /// No OpenGL context could be had (no libEGL, no usable display).
    #[error("cannot render the robots: {0}")]
    Gl(String),
    /// MuJoCo's renderer failed.
    #[error("MuJoCo could not render: {0}")]
    Mujoco(String),
    /// A frame size out of range.
    #[error("frame size {width}x{height}: expected each side from 1 to {MAX_SIDE} pixels")]
    Size {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A camera the task does not have.
    #[error("camera `{name}` of task `{env}`: {why}")]
    Camera {
        /// The task's name.
        env: &'static str,
        /// The name given.
        name: String,
        /// Why it was refused.
        why: String,
    },
    /// A task with nothing to draw.
    #[error("task `{env}` has nothing to draw")]
    Nothing {
        /// The task's name.
        env: &'static str,
    },
}

/// Which way a robot is looked at.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum CameraChoice {
    /// Follows the torso and keeps the goal marker in view (the default).
    #[default]
    Track,
    /// Fixed, wide enough to hold the start and the goal.
    Overview,
    /// A camera the MJCF file names.
    Named(String),
}

impl CameraChoice {
    /// `track`, `overview`, or the name of one of the model's cameras.
    pub fn parse(text: &str) -> CameraChoice {
        match text {
            "track" => CameraChoice::Track,
            "overview" => CameraChoice::Overview,
            other => CameraChoice::Named(other.to_string()),
        }
    }
}

/// Size and camera of the frames a renderer draws.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Which camera the robots are seen from.
    pub camera: CameraChoice,
}

impl RenderOptions {
    /// The task's own frame size (gymnasium's for the classic tasks, 480 x 480 for the
    /// robots, as gymnasium's MuJoCo envs), tracking camera.
    pub(crate) fn default_for(spec: &EnvSpec) -> RenderOptions {
        let (width, height) = default_size(spec);
        RenderOptions { width, height, camera: CameraChoice::Track }
    }

    fn check(&self) -> Result<(), RenderError> {
        let ok = |side: u32| (1..=MAX_SIDE).contains(&side);
        if ok(self.width) && ok(self.height) {
            Ok(())
        } else {
            Err(RenderError::Size { width: self.width, height: self.height })
        }
    }
}

/// (width, height) a task's frames have unless asked otherwise.
pub(crate) fn default_size(spec: &EnvSpec) -> (u32, u32) {
    match spec.family {
        Family::Mujoco => (480, 480),
        Family::Classic => classic::native_size(spec.name),
    }
}

/// Frames per second at a task's control rate (one frame per env step): the robots' is
/// 1 / (frame skip x the model's timestep), the classic tasks' that of their dynamics
/// (MountainCar has no time step: gymnasium's 30).
pub(crate) fn control_rate(env: &dyn Env) -> f64 {
    match env.view() {
        View::Locomotion(task) => {
            1.0 / (crate::envs::mujoco::locomotion::FRAME_SKIP as f64 * task.model().timestep())
        }
        view => classic::control_rate(&view),
    }
}

/// Draws one task's frames. The robots' renderer holds an OpenGL context, made when the
/// renderer is; it is bound to the env's model on the first frame.
pub enum TaskRenderer {
    /// The classic tasks' painter.
    Classic(classic::Painter),
    /// MuJoCo's renderer.
    Mujoco(Box<mujoco::MujocoRenderer>),
}

impl TaskRenderer {
    /// The renderer for task `spec`.
    pub fn new(spec: &'static EnvSpec, options: RenderOptions) -> Result<Self, RenderError> {
        options.check()?;
        match spec.family {
            Family::Classic => {
                if options.camera != CameraChoice::Track {
                    return Err(RenderError::Camera {
                        env: spec.name,
                        name: camera_name(&options.camera),
                        why: "the classic tasks have one view; the camera is for the robots".into(),
                    });
                }
                Ok(TaskRenderer::Classic(classic::Painter::new(options.width, options.height)))
            }
            Family::Mujoco => {
                Ok(TaskRenderer::Mujoco(Box::new(mujoco::MujocoRenderer::new(spec.name, options)?)))
            }
        }
    }

    pub(crate) fn options(&self) -> RenderOptions {
        match self {
            TaskRenderer::Classic(p) => p.options(),
            TaskRenderer::Mujoco(m) => m.options().clone(),
        }
    }

    /// Draws `env`'s current state into `frame` (resized to the renderer's size).
    pub fn render(&mut self, env: &dyn Env, frame: &mut Frame) -> Result<(), RenderError> {
        match (self, env.view()) {
            (TaskRenderer::Classic(p), view) => p.draw(&view, frame),
            (TaskRenderer::Mujoco(m), View::Locomotion(task)) => m.draw(task, frame),
            (TaskRenderer::Mujoco(m), _) => Err(RenderError::Nothing { env: m.env_name() }),
        }
    }
}

fn camera_name(c: &CameraChoice) -> String {
    match c {
        CameraChoice::Track => "track".into(),
        CameraChoice::Overview => "overview".into(),
        CameraChoice::Named(n) => n.clone(),
    }
}
