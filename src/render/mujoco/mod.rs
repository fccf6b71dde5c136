//! The robots' frames through MuJoCo 2.2.2's own renderer on an EGL context with no
//! display: [`egl`] (the context), [`scene`] (MuJoCo's scene and GL resources, owned),
//! [`camera`] (where the camera stands).
//!
//! The goal sphere is the model's `target` site, drawn where the task puts the goal
//! (`target_x`), not where the MJCF file has it.

pub mod camera;
pub mod egl;
pub mod scene;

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
    /// Checks that an OpenGL context can be had, so a missing one is an error now, not
    /// at the first frame.
    pub fn new(env: &'static str, options: RenderOptions) -> Result<Self, RenderError> {
        egl::describe()?;
        Ok(MujocoRenderer { env, options, scene: None })
    }

    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    pub fn env_name(&self) -> &'static str {
        self.env
    }

    /// The camera for `task`'s current state.
    pub fn camera_for(&self, task: &Locomotion) -> Result<SceneCamera, RenderError> {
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

    pub fn draw(&mut self, task: &Locomotion, frame: &mut Frame) -> Result<(), RenderError> {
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
