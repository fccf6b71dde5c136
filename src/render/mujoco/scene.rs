//! The owning types of MuJoCo's renderer for one model: its abstract scene (`mjvScene`,
//! with the option, perturbation and camera structs `mjv_updateScene` reads) and its
//! OpenGL resources (`mjrContext`) on one [`GlContext`]. Every MuJoCo call that can raise
//! a fatal error goes through the C guard of `mujoco-sys`.
//!
//! A frame is drawn from a private copy of the task's `mjData` (`mj_copyData`):
//! `mjv_updateScene` takes the state mutable, and the task's own state is never handed
//! to it, so rendering cannot change an episode.
#![allow(unsafe_code)]

use std::ffi::{CStr, c_int};
use std::sync::Arc;

use mujoco_sys as sys;

use super::super::{Frame, RenderError};
use super::egl::GlContext;
use crate::envs::mujoco::{Data, Model};

/// Room for the scene's geoms (MuJoCo's own viewers' size).
const MAX_GEOM: c_int = 1000;

fn guard_message() -> String {
    // SAFETY: the guard's thread-local error buffer is always NUL-terminated.
    let text = unsafe { CStr::from_ptr(sys::mjg_last_error()) };
    text.to_string_lossy().split_whitespace().collect::<Vec<_>>().join(" ")
}

/// How the scene is looked at for the next frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SceneCamera {
    Free {
        lookat: [f64; 3],
        distance: f64,
        azimuth: f64,
        elevation: f64,
    },
    /// The model's camera with this index.
    Fixed(usize),
}

/// One model's scene and OpenGL resources, drawing `width` x `height` frames offscreen.
pub(crate) struct Scene {
    gl: GlContext,
    model: Arc<Model>,
    scratch: Data,
    scene: Box<sys::mjvScene>,
    context: Box<sys::mjrContext>,
    option: Box<sys::mjvOption>,
    perturb: Box<sys::mjvPerturb>,
    camera: sys::mjvCamera,
    width: u32,
    height: u32,
    /// The frame as OpenGL reads it, bottom row first.
    bottom_up: Vec<u8>,
}

// SAFETY: every pointer inside the scene and context structs refers to memory they own
// (MuJoCo's allocations, and GL names of `gl`), reached only through &mut self; the GL
// context is Send and is made current for each use.
unsafe impl Send for Scene {}

impl Scene {
    pub(crate) fn new(model: Arc<Model>, width: u32, height: u32) -> Result<Scene, RenderError> {
        let mut gl = GlContext::new()?;
        let sized = model
            .with_offscreen_size(width, height)
            .map_err(|e| RenderError::Mujoco(e.to_string()))?;
        let scratch = Data::new(model.clone()).map_err(|e| RenderError::Mujoco(e.to_string()))?;
        gl.make_current()?;
        let made = Self::make(&sized, &model);
        gl.release();
        let (scene, context) = made?;
        if context.offWidth < width as c_int || context.offHeight < height as c_int {
            let got = (context.offWidth, context.offHeight);
            // Dropped: its Drop frees what was made.
            drop(Scene::assemble(gl, model, scratch, scene, context, width, height));
            return Err(RenderError::Gl(format!(
                "the offscreen buffer is {}x{}, smaller than the {width}x{height} asked for",
                got.0, got.1
            )));
        }
        Ok(Scene::assemble(gl, model, scratch, scene, context, width, height))
    }

    /// The scene and the GL resources, with the context current on this thread.
    #[allow(clippy::type_complexity)]
    fn make(
        sized: &Model,
        model: &Model,
    ) -> Result<(Box<sys::mjvScene>, Box<sys::mjrContext>), RenderError> {
        let mut context = Box::<sys::mjrContext>::new_uninit();
        // SAFETY: a valid model and a current GL context; the guard runs
        // mjr_defaultContext on the memory first, so it is initialised whatever follows,
        // and on failure frees what mjr_makeContext made.
        let rc = unsafe { sys::mjg_make_render_context(sized.as_ptr(), context.as_mut_ptr(), 100) };
        // SAFETY: initialised by mjr_defaultContext inside the guard (see above).
        let mut context = unsafe { context.assume_init() };
        if rc != 0 {
            return Err(RenderError::Gl(format!("mjr_makeContext: {}", guard_message())));
        }
        let mut scene = Box::<sys::mjvScene>::new_uninit();
        // SAFETY: as above, with mjv_defaultScene run first inside the guard.
        let rc = unsafe { sys::mjg_make_scene(model.as_ptr(), scene.as_mut_ptr(), MAX_GEOM) };
        // SAFETY: initialised by mjv_defaultScene inside the guard.
        let scene = unsafe { scene.assume_init() };
        if rc != 0 {
            // SAFETY: the context was made above on the current GL context.
            unsafe { sys::mjr_freeContext(&mut *context) };
            return Err(RenderError::Mujoco(format!("mjv_makeScene: {}", guard_message())));
        }
        Ok((scene, context))
    }

    fn assemble(
        gl: GlContext,
        model: Arc<Model>,
        scratch: Data,
        scene: Box<sys::mjvScene>,
        context: Box<sys::mjrContext>,
        width: u32,
        height: u32,
    ) -> Scene {
        let mut option = Box::<sys::mjvOption>::new_uninit();
        let mut perturb = Box::<sys::mjvPerturb>::new_uninit();
        let mut camera = std::mem::MaybeUninit::<sys::mjvCamera>::uninit();
        // SAFETY: the three mjv_default* functions write every field of their struct.
        let (option, perturb, camera) = unsafe {
            sys::mjv_defaultOption(option.as_mut_ptr());
            sys::mjv_defaultPerturb(perturb.as_mut_ptr());
            sys::mjv_defaultCamera(camera.as_mut_ptr());
            (option.assume_init(), perturb.assume_init(), camera.assume_init())
        };
        let bottom_up = vec![0; 3 * width as usize * height as usize];
        Scene {
            gl,
            model,
            scratch,
            scene,
            context,
            option,
            perturb,
            camera,
            width,
            height,
            bottom_up,
        }
    }

    pub(crate) fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Whether the model's sites (the goal marker among them) are drawn.
    pub(crate) fn show_sites(&mut self, on: bool) {
        for g in self.option.sitegroup.iter_mut() {
            *g = u8::from(on);
        }
    }

    /// Draws `state` (a state of this scene's model) seen through `camera` into
    /// `frame`; the scene geom of site `moved_site`, if given, is drawn at that position
    /// instead of the model's (the goal, which the task places at run time).
    pub(crate) fn draw(
        &mut self,
        state: &Data,
        camera: SceneCamera,
        moved_site: Option<(usize, [f64; 3])>,
        frame: &mut Frame,
    ) -> Result<(), RenderError> {
        self.scratch.copy_from(state).map_err(|e| RenderError::Mujoco(e.to_string()))?;
        self.set_camera(camera);
        self.gl.make_current()?;
        let drawn = self.update_and_render(moved_site);
        self.gl.release();
        drawn?;
        let (w, h) = (self.width as usize, self.height as usize);
        frame.resize(self.width, self.height);
        for (row, out) in frame.rgb.chunks_exact_mut(3 * w).enumerate() {
            let src = h - 1 - row;
            out.copy_from_slice(&self.bottom_up[3 * w * src..3 * w * (src + 1)]);
        }
        Ok(())
    }

    fn set_camera(&mut self, camera: SceneCamera) {
        match camera {
            SceneCamera::Free { lookat, distance, azimuth, elevation } => {
                self.camera.type_ = sys::mjCAMERA_FREE as c_int;
                self.camera.lookat = lookat;
                self.camera.distance = distance;
                self.camera.azimuth = azimuth;
                self.camera.elevation = elevation;
            }
            SceneCamera::Fixed(id) => {
                self.camera.type_ = sys::mjCAMERA_FIXED as c_int;
                self.camera.fixedcamid = id as c_int;
            }
        }
    }

    /// With the GL context current: the scene from the scratch state, the moved site,
    /// the render and the read-back.
    fn update_and_render(
        &mut self,
        moved_site: Option<(usize, [f64; 3])>,
    ) -> Result<(), RenderError> {
        // SAFETY: model, scratch state (made for this model), option, perturb, camera and
        // scene are valid and owned by self; the guard reports fatal errors by code.
        let rc = unsafe {
            sys::mjg_update_scene(
                self.model.as_ptr(),
                self.scratch.as_mut_ptr(),
                &*self.option,
                &*self.perturb,
                &mut self.camera,
                &mut *self.scene,
            )
        };
        if rc != 0 {
            return Err(RenderError::Mujoco(format!("mjv_updateScene: {}", guard_message())));
        }
        if let Some((site, pos)) = moved_site {
            let n = self.scene.ngeom.max(0) as usize;
            // SAFETY: mjv_updateScene filled the first ngeom of the maxgeom geoms.
            let geoms = unsafe { std::slice::from_raw_parts_mut(self.scene.geoms, n) };
            for g in geoms.iter_mut() {
                if g.objtype == sys::mjOBJ_SITE as c_int && g.objid == site as c_int {
                    g.pos = pos.map(|v| v as f32);
                }
            }
        }
        let viewport = sys::mjrRect {
            left: 0,
            bottom: 0,
            width: self.width as c_int,
            height: self.height as c_int,
        };
        // SAFETY: a scene and context of this model on the current GL context; the
        // viewport fits the offscreen buffer (checked in new); bottom_up holds 3 bytes
        // for each of its pixels.
        let rc = unsafe {
            sys::mjg_render_offscreen(
                &mut *self.scene,
                &mut *self.context,
                viewport,
                self.bottom_up.as_mut_ptr(),
            )
        };
        if rc != 0 {
            return Err(RenderError::Mujoco(format!("mjr_render: {}", guard_message())));
        }
        Ok(())
    }

    /// Frees MuJoCo's scene and GL resources (once; `Drop` calls it).
    fn free(&mut self) {
        let current = self.gl.make_current().is_ok();
        // SAFETY: the context's GL objects belong to `gl`, current now; without a current
        // context they are left to die with it. The scene is plain memory. Both structs
        // are left in their freed, default state, so a second call frees nothing.
        unsafe {
            if current {
                sys::mjr_freeContext(&mut *self.context);
            }
            sys::mjv_freeScene(&mut *self.scene);
        }
        if current {
            self.gl.release();
        }
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        self.free();
    }
}
