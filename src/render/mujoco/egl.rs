//! An OpenGL context with no display, through EGL: the device platform
//! (`EGL_EXT_platform_device`; Mesa's software device on a CPU machine, a GPU's driver where
//! there is one), then Mesa's surfaceless platform, then the default display. The context
//! has no surface: MuJoCo draws into its own offscreen framebuffer.
//!
//! `libEGL.so.1` is opened at run time (libloading), so the binary runs without it and a
//! missing library is one error line when a frame is asked for, not a loader failure at
//! start. The display is initialised once per process and never terminated: terminating
//! it would destroy every other renderer's context on it.
#![allow(unsafe_code)]

use std::ffi::{CStr, c_char, c_void};
use std::sync::OnceLock;

use super::super::RenderError;

type EglDisplay = *mut c_void;
type EglConfig = *mut c_void;
type EglContext = *mut c_void;
type EglSurface = *mut c_void;
type EglDevice = *mut c_void;
type EglInt = i32;
type EglBoolean = u32;

const EGL_FALSE: EglBoolean = 0;
const EGL_NONE: EglInt = 0x3038;
const EGL_SURFACE_TYPE: EglInt = 0x3033;
const EGL_PBUFFER_BIT: EglInt = 0x0001;
const EGL_RENDERABLE_TYPE: EglInt = 0x3040;
const EGL_OPENGL_BIT: EglInt = 0x0008;
const EGL_RED_SIZE: EglInt = 0x3024;
const EGL_GREEN_SIZE: EglInt = 0x3023;
const EGL_BLUE_SIZE: EglInt = 0x3022;
const EGL_ALPHA_SIZE: EglInt = 0x3021;
const EGL_DEPTH_SIZE: EglInt = 0x3025;
const EGL_STENCIL_SIZE: EglInt = 0x3026;
const EGL_OPENGL_API: u32 = 0x30A2;
const EGL_VENDOR: EglInt = 0x3053;
const EGL_PLATFORM_DEVICE_EXT: u32 = 0x313F;
const EGL_PLATFORM_SURFACELESS_MESA: u32 = 0x31DD;
const MAX_DEVICES: usize = 16;

/// The EGL entry points used here, resolved from `libEGL.so.1`.
struct Api {
    get_proc_address: unsafe extern "C" fn(*const c_char) -> *mut c_void,
    get_display: unsafe extern "C" fn(*mut c_void) -> EglDisplay,
    initialize: unsafe extern "C" fn(EglDisplay, *mut EglInt, *mut EglInt) -> EglBoolean,
    choose_config: unsafe extern "C" fn(
        EglDisplay,
        *const EglInt,
        *mut EglConfig,
        EglInt,
        *mut EglInt,
    ) -> EglBoolean,
    bind_api: unsafe extern "C" fn(u32) -> EglBoolean,
    create_context:
        unsafe extern "C" fn(EglDisplay, EglConfig, EglContext, *const EglInt) -> EglContext,
    destroy_context: unsafe extern "C" fn(EglDisplay, EglContext) -> EglBoolean,
    make_current:
        unsafe extern "C" fn(EglDisplay, EglSurface, EglSurface, EglContext) -> EglBoolean,
    query_string: unsafe extern "C" fn(EglDisplay, EglInt) -> *const c_char,
    get_error: unsafe extern "C" fn() -> EglInt,
    /// Kept open for as long as the pointers above are used (the whole process).
    _library: libloading::Library,
}

/// The process's EGL display, initialised once, with the config every context uses.
struct Display {
    api: Api,
    display: EglDisplay,
    config: EglConfig,
    /// Which platform gave the display, and its vendor (for `bench` and messages).
    description: String,
}

// SAFETY: EGL display and config handles are process-wide values that the EGL
// specification lets every thread use; the function pointers are plain code addresses.
unsafe impl Send for Display {}
// SAFETY: as above; no method mutates the struct after it is made.
unsafe impl Sync for Display {}

static DISPLAY: OnceLock<Result<Display, String>> = OnceLock::new();

fn display() -> Result<&'static Display, RenderError> {
    DISPLAY.get_or_init(Display::open).as_ref().map_err(|m| RenderError::Gl(m.clone()))
}

/// Which EGL platform and vendor draw the frames, or why there is none.
pub(crate) fn describe() -> Result<String, RenderError> {
    display().map(|d| d.description.clone())
}

impl Api {
    fn load() -> Result<Api, String> {
        // SAFETY: loading libEGL runs its initialisers, which have no preconditions.
        let library = unsafe { libloading::Library::new("libEGL.so.1") }.map_err(|e| {
            format!(
                "cannot load libEGL.so.1 ({e}); install Debian's libegl1 libegl-mesa0 \
                 libgl1-mesa-dri (scripts/setup.sh does)"
            )
        })?;
        // SAFETY: each symbol is looked up by its EGL 1.4 name and given the C signature
        // the EGL specification states for it.
        unsafe {
            macro_rules! sym {
                ($name:literal) => {
                    *library
                        .get(concat!($name, "\0").as_bytes())
                        .map_err(|e| format!("libEGL.so.1 has no {} ({e})", $name))?
                };
            }
            Ok(Api {
                get_proc_address: sym!("eglGetProcAddress"),
                get_display: sym!("eglGetDisplay"),
                initialize: sym!("eglInitialize"),
                choose_config: sym!("eglChooseConfig"),
                bind_api: sym!("eglBindAPI"),
                create_context: sym!("eglCreateContext"),
                destroy_context: sym!("eglDestroyContext"),
                make_current: sym!("eglMakeCurrent"),
                query_string: sym!("eglQueryString"),
                get_error: sym!("eglGetError"),
                _library: library,
            })
        }
    }

    /// An extension function by name, or None where the implementation lacks it.
    fn extension(&self, name: &CStr) -> Option<*mut c_void> {
        // SAFETY: name is NUL-terminated; eglGetProcAddress may be called at any time.
        let p = unsafe { (self.get_proc_address)(name.as_ptr()) };
        (!p.is_null()).then_some(p)
    }

    fn error(&self, call: &str) -> String {
        // SAFETY: eglGetError has no preconditions.
        let code = unsafe { (self.get_error)() };
        format!("{call} failed (EGL error 0x{code:04x})")
    }

    /// The display of each EGL device, in the order the implementation lists them.
    fn device_displays(&self) -> Vec<EglDisplay> {
        type QueryDevices = unsafe extern "C" fn(EglInt, *mut EglDevice, *mut EglInt) -> EglBoolean;
        type PlatformDisplay = unsafe extern "C" fn(u32, *mut c_void, *const EglInt) -> EglDisplay;
        let (Some(query), Some(platform)) =
            (self.extension(c"eglQueryDevicesEXT"), self.extension(c"eglGetPlatformDisplayEXT"))
        else {
            return Vec::new();
        };
        // SAFETY: the two pointers are the named EGL_EXT_device_enumeration and
        // EGL_EXT_platform_base functions, whose C signatures these types state.
        let (query, platform) = unsafe {
            (
                std::mem::transmute::<*mut c_void, QueryDevices>(query),
                std::mem::transmute::<*mut c_void, PlatformDisplay>(platform),
            )
        };
        let mut devices = [std::ptr::null_mut(); MAX_DEVICES];
        let mut n: EglInt = 0;
        // SAFETY: the buffer holds MAX_DEVICES handles and n is a valid out-pointer.
        if unsafe { query(MAX_DEVICES as EglInt, devices.as_mut_ptr(), &mut n) } == EGL_FALSE {
            return Vec::new();
        }
        let mut displays = Vec::new();
        for &device in &devices[..(n.max(0) as usize).min(MAX_DEVICES)] {
            // SAFETY: a device handle the implementation just listed; no attributes.
            let d = unsafe { platform(EGL_PLATFORM_DEVICE_EXT, device, std::ptr::null()) };
            if !d.is_null() {
                displays.push(d);
            }
        }
        // Mesa's surfaceless platform: no device needed.
        // SAFETY: as above, with no native display.
        let d = unsafe {
            platform(EGL_PLATFORM_SURFACELESS_MESA, std::ptr::null_mut(), std::ptr::null())
        };
        if !d.is_null() {
            displays.push(d);
        }
        displays
    }
}

impl Display {
    fn open() -> Result<Display, String> {
        let api = Api::load()?;
        let mut candidates = api.device_displays();
        // SAFETY: EGL_DEFAULT_DISPLAY (null) asks for the implementation's default.
        let default = unsafe { (api.get_display)(std::ptr::null_mut()) };
        if !default.is_null() {
            candidates.push(default);
        }
        let mut last = "no EGL display could be opened".to_string();
        for display in candidates {
            match Self::prepare(&api, display) {
                Ok((config, description)) => {
                    return Ok(Display { api, display, config, description });
                }
                Err(e) => last = e,
            }
        }
        Err(format!("no OpenGL context without a display: {last}"))
    }

    /// Initialises `display` and picks an RGBA8, depth-24, stencil-8 desktop-GL config.
    fn prepare(api: &Api, display: EglDisplay) -> Result<(EglConfig, String), String> {
        let (mut major, mut minor) = (0, 0);
        // SAFETY: a display handle from eglGetPlatformDisplayEXT or eglGetDisplay; the
        // version out-pointers are valid.
        if unsafe { (api.initialize)(display, &mut major, &mut minor) } == EGL_FALSE {
            return Err(api.error("eglInitialize"));
        }
        let attributes = [
            EGL_SURFACE_TYPE,
            EGL_PBUFFER_BIT,
            EGL_RENDERABLE_TYPE,
            EGL_OPENGL_BIT,
            EGL_RED_SIZE,
            8,
            EGL_GREEN_SIZE,
            8,
            EGL_BLUE_SIZE,
            8,
            EGL_ALPHA_SIZE,
            8,
            EGL_DEPTH_SIZE,
            24,
            EGL_STENCIL_SIZE,
            8,
            EGL_NONE,
        ];
        let mut config: EglConfig = std::ptr::null_mut();
        let mut n = 0;
        // SAFETY: an initialised display; the attribute list ends with EGL_NONE; room for
        // one config.
        let ok =
            unsafe { (api.choose_config)(display, attributes.as_ptr(), &mut config, 1, &mut n) };
        if ok == EGL_FALSE || n < 1 {
            return Err(format!(
                "{} (or no RGBA8 desktop-GL config)",
                api.error("eglChooseConfig")
            ));
        }
        // SAFETY: an initialised display; EGL_VENDOR is a valid name; the result is a
        // NUL-terminated string EGL owns, or null.
        let vendor = unsafe {
            let p = (api.query_string)(display, EGL_VENDOR);
            if p.is_null() { "unknown".into() } else { CStr::from_ptr(p).to_string_lossy() }
        };
        Ok((config, format!("EGL {major}.{minor} ({vendor})")))
    }
}

/// One OpenGL context of the process's EGL display, current on no thread between calls
/// of [`GlContext::make_current`] and [`GlContext::release`].
pub(crate) struct GlContext {
    display: &'static Display,
    context: EglContext,
}

// SAFETY: an EGL context may be made current on any thread, as long as it is current on
// one thread at a time: `make_current` takes &mut self, and `release` ends every use.
unsafe impl Send for GlContext {}

impl GlContext {
    pub(crate) fn new() -> Result<GlContext, RenderError> {
        let display = display()?;
        let api = &display.api;
        // SAFETY: EGL_OPENGL_API is a valid API; binding is per thread and only affects
        // the context created next on this thread.
        if unsafe { (api.bind_api)(EGL_OPENGL_API) } == EGL_FALSE {
            return Err(RenderError::Gl(api.error("eglBindAPI(EGL_OPENGL_API)")));
        }
        let attributes = [EGL_NONE];
        // SAFETY: an initialised display and one of its configs; no shared context; the
        // attribute list ends with EGL_NONE.
        let context = unsafe {
            (api.create_context)(
                display.display,
                display.config,
                std::ptr::null_mut(),
                attributes.as_ptr(),
            )
        };
        if context.is_null() {
            return Err(RenderError::Gl(api.error("eglCreateContext")));
        }
        Ok(GlContext { display, context })
    }

    /// Makes the context current on this thread, with no surface (MuJoCo draws into its
    /// own framebuffer object).
    pub(crate) fn make_current(&mut self) -> Result<(), RenderError> {
        let api = &self.display.api;
        let none = std::ptr::null_mut();
        // SAFETY: a live context of this display, current on no other thread (&mut self).
        let ok = unsafe { (api.make_current)(self.display.display, none, none, self.context) };
        if ok == EGL_FALSE {
            return Err(RenderError::Gl(api.error("eglMakeCurrent")));
        }
        Ok(())
    }

    /// Leaves no context current on this thread, so another thread may take this one.
    pub(crate) fn release(&mut self) {
        let api = &self.display.api;
        let none = std::ptr::null_mut();
        // SAFETY: releasing the calling thread's current context is always allowed.
        unsafe { (api.make_current)(self.display.display, none, none, none) };
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // SAFETY: the context was made by eglCreateContext on this display and is
        // destroyed once; EGL defers the destruction if it is still current somewhere.
        unsafe { (self.display.api.destroy_context)(self.display.display, self.context) };
    }
}
