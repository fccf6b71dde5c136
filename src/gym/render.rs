//! A gymnasium env's `render()` in `rgb_array` mode: one renderer per env, made with the
//! env (its size and camera checked there), reusing its frame. The robots' OpenGL is
//! loaded at the first frame (`render::mujoco::MujocoRenderer::new` says why).

use super::episode::EpisodeEnv;
use super::vector::VectorEnv;
use crate::envs::EnvSpec;
use crate::render::{CameraChoice, Frame, RenderError, RenderOptions, TaskRenderer};

/// Frames of one env (or of each sub-env of a vector env, in turn).
pub struct EnvRenderer {
    renderer: TaskRenderer,
    frame: Frame,
}

impl EnvRenderer {
    /// The task's own size where `width` or `height` is not given, the tracking camera
    /// where `camera` is not.
    pub fn new(
        spec: &'static EnvSpec,
        width: Option<u32>,
        height: Option<u32>,
        camera: Option<&str>,
    ) -> Result<Self, RenderError> {
        let mut options = RenderOptions::default_for(spec);
        options.width = width.unwrap_or(options.width);
        options.height = height.unwrap_or(options.height);
        options.camera = camera.map(CameraChoice::parse).unwrap_or_default();
        Ok(EnvRenderer { renderer: TaskRenderer::new(spec, options)?, frame: Frame::default() })
    }

    /// (width, height) of the frames.
    pub fn size(&self) -> (u32, u32) {
        let o = self.renderer.options();
        (o.width, o.height)
    }

    /// The env's current state.
    pub fn render(&mut self, env: &EpisodeEnv) -> Result<&Frame, RenderError> {
        self.renderer.render(env.task(), &mut self.frame)?;
        Ok(&self.frame)
    }

    /// Sub-env `index` of `envs`.
    pub fn render_sub(&mut self, envs: &VectorEnv, index: usize) -> Result<&Frame, RenderError> {
        self.renderer.render(envs.sub_env(index).task(), &mut self.frame)?;
        Ok(&self.frame)
    }
}

/// Frames per second of `env`'s task at its control rate (gymnasium's `render_fps`).
pub fn render_fps(env: &EpisodeEnv) -> f64 {
    crate::render::control_rate(env.task())
}
