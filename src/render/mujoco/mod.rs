//! The robots' frames through MuJoCo 2.2.2's own renderer on an EGL context with no
//! display: `egl` (the context), `scene` (MuJoCo's scene and GL resources, owned),
//! [`camera`] (where the camera stands).
//!
//! The goal sphere is the model's `target` site, drawn where the task puts the goal
//! (`target_x`), not where the MJCF file has it.

pub mod camera;
pub(crate) mod egl;
pub(crate) mod scene;

use std::sync::Arc;

use self::camera::FreeCamera;
use self::scene::{Scene, SceneCamera};
use super::{CameraChoice, Frame, RenderError, RenderOptions};
use crate::envs::mujoco::{Locomotion, ObjType};

/// A robot's renderer: the GL context comes with it, the scene is made for the env's
/// model on the first frame (and again if a frame of another model is asked for).
pub struct MujocoRenderer {
    env: &'static str,
    options: RenderOptions,
    scene: Option<Scene>,
}

impl MujocoRenderer {
    /// Touches no OpenGL yet: EGL and Mesa are loaded at the first frame. Mesa loads its
    /// LLVM into the process's global scope, and a library with its own LLVM loaded after
    /// it (triton, which torch imports when an optimizer is made) crashes the process;
    /// so an env made with `render_mode="rgb_array"` that never draws (stable-baselines3's
    /// `make_vec_env` default) loads none of it. A missing GL is an error at that frame.
    pub(crate) fn new(env: &'static str, options: RenderOptions) -> Result<Self, RenderError> {
        Ok(MujocoRenderer { env, options, scene: None })
    }

    pub(crate) fn options(&self) -> &RenderOptions {
        &self.options
    }

    pub(crate) fn env_name(&self) -> &'static str {
        self.env
    }

    /// The camera for `task`'s current state.
    pub(crate) fn camera_for(&self, task: &Locomotion) -> Result<SceneCamera, RenderError> {
        let model = task.model();
        let (goal, radius) = task.target();
        let aspect = f64::from(self.options.width) / f64::from(self.options.height);
        let fovy = model.visual_fovy();
        let elevation = camera::elevation_for(task.robot().name);
        let free = |c: FreeCamera| SceneCamera::Free {
            lookat: c.lookat,
            distance: c.distance,
            azimuth: c.azimuth,
            elevation: c.elevation,
        };
        Ok(match &self.options.camera {
            CameraChoice::Track => {
                let b = task.torso_body();
                let xpos = task.data().xpos();
                let torso = [xpos[3 * b], xpos[3 * b + 1], xpos[3 * b + 2]];
                free(camera::tracking(torso, goal, radius, aspect, fovy, elevation))
            }
            CameraChoice::Overview => free(camera::overview(goal, radius, aspect, fovy, elevation)),
            CameraChoice::Named(name) => match model.name2id(ObjType::Camera, name) {
                Some(id) => SceneCamera::Fixed(id),
                None => {
                    return Err(RenderError::Camera {
                        env: self.env,
                        name: name.clone(),
                        why: "expected `track`, `overview` or a camera the model names".into(),
                    });
                }
            },
        })
    }

    pub(crate) fn draw(&mut self, task: &Locomotion, frame: &mut Frame) -> Result<(), RenderError> {
        let camera = self.camera_for(task)?;
        let model = task.model();
        if !self.scene.as_ref().is_some_and(|s| Arc::ptr_eq(s.model(), model)) {
            self.scene = None;
            self.scene = Some(Scene::new(model.clone(), self.options.width, self.options.height)?);
        }
        let scene = self.scene.as_mut().expect("made above");
        let (goal, _) = task.target();
        let site = model.name2id(ObjType::Site, "target");
        scene.draw(task.data(), camera, site.map(|s| (s, [goal[0], goal[1], 0.0])), frame)
    }

    /// Hides or shows the model's sites (the goal marker among them); tests use it to
    /// find the marker's pixels.
    pub fn show_sites(&mut self, on: bool) {
        if let Some(s) = self.scene.as_mut() {
            s.show_sites(on);
        }
    }
}
