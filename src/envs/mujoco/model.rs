//! `Model`: an owned, immutable `mjModel`, shared read-only between threads.
#![allow(unsafe_code)]

use std::ffi::{CStr, CString, c_char, c_int};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::OnceLock;

use mujoco_sys as sys;

use super::error::MjError;

/// Installs the C guard's error and warning handlers (once per process) and checks that
/// the loaded libmujoco is the version the bindings were generated from.
/// Every constructor in this module calls it first.
pub fn init() -> Result<(), MjError> {
    static INIT: OnceLock<Result<(), MjError>> = OnceLock::new();
    INIT.get_or_init(|| {
        // SAFETY: mjg_install only assigns MuJoCo's two global handler pointers to the
        // shim's functions and calls mj_version(); it runs once, before any other MuJoCo
        // call of this crate (all of them go through init()).
        let library = unsafe { sys::mjg_install() };
        if library as u32 != sys::mjVERSION_HEADER {
            return Err(MjError::Version { library, header: sys::mjVERSION_HEADER });
        }
        Ok(())
    })
    .clone()
}

/// MuJoCo object kinds used by name lookups.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjType {
    /// `mjOBJ_BODY`.
    Body,
    /// `mjOBJ_JOINT`.
    Joint,
    /// `mjOBJ_GEOM`.
    Geom,
    /// `mjOBJ_SITE`.
    Site,
    /// `mjOBJ_ACTUATOR`.
    Actuator,
    /// `mjOBJ_CAMERA`.
    Camera,
}

impl ObjType {
    fn raw(self) -> c_int {
        (match self {
            ObjType::Body => sys::mjOBJ_BODY,
            ObjType::Joint => sys::mjOBJ_JOINT,
            ObjType::Geom => sys::mjOBJ_GEOM,
            ObjType::Site => sys::mjOBJ_SITE,
            ObjType::Actuator => sys::mjOBJ_ACTUATOR,
            ObjType::Camera => sys::mjOBJ_CAMERA,
        }) as c_int
    }
}

/// The joint kinds of `jnt_type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// `mjJNT_FREE`.
    Free,
    /// `mjJNT_BALL`.
    Ball,
    /// `mjJNT_SLIDE`.
    Slide,
    /// `mjJNT_HINGE`.
    Hinge,
}

/// An owned `mjModel`. MuJoCo never writes to a model it steps, so it is shared
/// read-only (`Arc<Model>`) by every worker's [`super::Data`].
pub struct Model {
    raw: NonNull<sys::mjModel>,
    source: String,
    load_warning: Option<String>,
}

// SAFETY: the mjModel is owned by this value alone and, after loading, only read: every
// MuJoCo function this crate passes it to takes `const mjModel*`, and no method of Model
// mutates it. MuJoCo documents a model as shareable between threads that each own an
// mjData (docs/engines.md §1.8).
unsafe impl Send for Model {}
// SAFETY: as above, shared access is read-only.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: raw came from mj_loadXML, is non-null and is freed exactly once here.
        unsafe { sys::mj_deleteModel(self.raw.as_ptr()) }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("source", &self.source)
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .finish_non_exhaustive()
    }
}

const ERR_LEN: usize = 1000;

fn c_text(buf: &[c_char]) -> String {
    // SAFETY: the buffer is zero-initialised and MuJoCo writes a NUL-terminated string of
    // at most its length, so a NUL lies inside it.
    let text = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy().into_owned();
    one_line(&text)
}

/// MuJoCo's multi-line messages as one line (errors are printed as one line).
pub(crate) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn guard_warning() -> (u64, String) {
    // SAFETY: both read the calling thread's counters of the C guard; the string is a
    // NUL-terminated thread-local buffer.
    unsafe {
        let n = sys::mjg_warning_count();
        let s = CStr::from_ptr(sys::mjg_last_warning()).to_string_lossy().into_owned();
        (n, s)
    }
}

/// The last warning MuJoCo raised on this thread (through the guard's handler), if any.
pub fn last_warning() -> Option<String> {
    let (n, s) = guard_warning();
    (n > 0).then_some(s)
}

/// A heap-allocated, initialised mjVFS (2 MB: never on the stack, docs/engines.md §1.6).
struct Vfs(Box<sys::mjVFS>);

impl Vfs {
    fn new() -> Self {
        let mut b = Box::<sys::mjVFS>::new_uninit();
        // SAFETY: mj_defaultVFS initialises every field it reads later (nfile = 0 and the
        // table is only read up to nfile); the memory is a valid, aligned mjVFS
        // allocation. After it, the struct is a valid plain C value.
        let b = unsafe {
            sys::mj_defaultVFS(b.as_mut_ptr());
            b.assume_init()
        };
        Vfs(b)
    }

    /// Adds one file holding `bytes` under `name`.
    fn add(&mut self, name: &CStr, bytes: &[u8]) -> Result<(), String> {
        let len = c_int::try_from(bytes.len()).map_err(|_| "model text too large".to_string())?;
        let vfs: &mut sys::mjVFS = &mut self.0;
        // SAFETY: vfs is initialised; name is NUL-terminated. On success MuJoCo has
        // allocated filedata[nfile-1] with `len` bytes, which we fill completely.
        unsafe {
            let rc = sys::mj_makeEmptyFileVFS(vfs, name.as_ptr(), len);
            if rc != 0 {
                return Err(format!("mj_makeEmptyFileVFS failed with code {rc}"));
            }
            let i = (vfs.nfile - 1) as usize;
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), vfs.filedata[i] as *mut u8, bytes.len());
        }
        Ok(())
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the file buffers MuJoCo allocated; the Box frees the struct.
        unsafe { sys::mj_deleteVFS(&mut *self.0) }
    }
}

impl Model {
    /// Loads an MJCF file. A failure carries MuJoCo's own message.
    pub fn from_file(path: &Path) -> Result<Model, MjError> {
        init()?;
        let shown = path.display().to_string();
        let cpath = path_cstring(path)?;
        Self::load(&cpath, None, shown)
    }

    /// Loads MJCF text held in memory (the embedded models) through a private mjVFS, so
    /// nothing touches the file system. `name` is the virtual file name errors show.
    pub fn from_xml_str(name: &str, xml: &str) -> Result<Model, MjError> {
        init()?;
        let cname = CString::new(name).map_err(|_| MjError::Invalid {
            what: "model name",
            value: name.to_string(),
            why: "contains a NUL byte",
        })?;
        let mut vfs = Vfs::new();
        vfs.add(&cname, xml.as_bytes())
            .map_err(|message| MjError::Load { source_name: name.to_string(), message })?;
        Self::load(&cname, Some(&vfs), format!("<embedded {name}>"))
    }

    fn load(file: &CStr, vfs: Option<&Vfs>, source: String) -> Result<Model, MjError> {
        let mut err = [0 as c_char; ERR_LEN];
        let (warnings_before, _) = guard_warning();
        let vfs_ptr: *const sys::mjVFS = match vfs {
            Some(v) => &*v.0,
            None => std::ptr::null(),
        };
        // SAFETY: file is NUL-terminated, vfs_ptr is null or an initialised mjVFS that
        // outlives the call, err is a writable buffer of ERR_LEN bytes. mj_loadXML reports
        // failures through err and a null return (its compiler installs its own
        // thread-local error handler, so the guard's longjmp is never taken here).
        let raw =
            unsafe { sys::mj_loadXML(file.as_ptr(), vfs_ptr, err.as_mut_ptr(), ERR_LEN as c_int) };
        let message = c_text(&err);
        let Some(raw) = NonNull::new(raw) else {
            let message = if message.is_empty() { "unknown error".to_string() } else { message };
            return Err(MjError::Load { source_name: source, message });
        };
        let (warnings_after, last) = guard_warning();
        let load_warning = if !message.is_empty() {
            Some(message)
        } else if warnings_after > warnings_before {
            Some(last)
        } else {
            None
        };
        Ok(Model { raw, source, load_warning })
    }

    /// Where the model came from (a path or `<embedded NAME>`).
    pub(crate) fn source(&self) -> &str {
        &self.source
    }

    /// A warning MuJoCo gave while compiling the model, if any.
    pub fn load_warning(&self) -> Option<&str> {
        self.load_warning.as_deref()
    }

    /// A copy of this model whose offscreen framebuffer (`<visual><global offwidth
    /// offheight>`) is at least `width` x `height`: what an OpenGL context made for
    /// frames of that size needs (`mjr_makeContext` sizes its buffer from the model).
    pub(crate) fn with_offscreen_size(&self, width: u32, height: u32) -> Result<Model, MjError> {
        let mut raw: *mut sys::mjModel = std::ptr::null_mut();
        // SAFETY: a valid model; `raw` is a valid out-pointer that stays null on failure.
        let rc = unsafe { sys::mjg_copy_model(self.as_ptr(), &mut raw) };
        let Some(mut raw) = NonNull::new(raw).filter(|_| rc == 0) else {
            // SAFETY: the guard's thread-local error buffer is always NUL-terminated.
            let message = unsafe { CStr::from_ptr(sys::mjg_last_error()) };
            return Err(MjError::Fatal {
                call: "mj_copyModel",
                message: one_line(&message.to_string_lossy()),
            });
        };
        // SAFETY: the copy is ours alone until it is wrapped below; two plain ints.
        let global = unsafe { &mut raw.as_mut().vis.global };
        global.offwidth = global.offwidth.max(width.min(i32::MAX as u32) as c_int);
        global.offheight = global.offheight.max(height.min(i32::MAX as u32) as c_int);
        Ok(Model { raw, source: self.source.clone(), load_warning: self.load_warning.clone() })
    }

    pub(crate) fn as_ptr(&self) -> *const sys::mjModel {
        self.raw.as_ptr()
    }

    fn m(&self) -> &sys::mjModel {
        // SAFETY: raw is a valid model for the lifetime of self and is never mutated.
        unsafe { self.raw.as_ref() }
    }

    /// Position coordinates, `nq`.
    pub fn nq(&self) -> usize {
        self.m().nq as usize
    }
    /// Degrees of freedom, `nv`.
    pub fn nv(&self) -> usize {
        self.m().nv as usize
    }
    /// Actuators, `nu`.
    pub fn nu(&self) -> usize {
        self.m().nu as usize
    }
    /// Bodies, `nbody` (the world included).
    pub fn nbody(&self) -> usize {
        self.m().nbody as usize
    }
    /// Activation states, `na`.
    pub fn na(&self) -> usize {
        self.m().na as usize
    }
    /// Mocap bodies, `nmocap`.
    pub fn nmocap(&self) -> usize {
        self.m().nmocap as usize
    }
    pub(crate) fn njnt(&self) -> usize {
        self.m().njnt as usize
    }
    pub(crate) fn ngeom(&self) -> usize {
        self.m().ngeom as usize
    }
    pub(crate) fn nsite(&self) -> usize {
        self.m().nsite as usize
    }
    /// The `<size>` limits: (njmax, nconmax).
    pub fn size_limits(&self) -> (usize, usize) {
        (self.m().njmax as usize, self.m().nconmax as usize)
    }
    /// The free camera's vertical field of view, degrees (`<visual><global fovy>`).
    pub fn visual_fovy(&self) -> f64 {
        f64::from(self.m().vis.global.fovy)
    }
    /// The simulation timestep (s).
    pub fn timestep(&self) -> f64 {
        self.m().opt.timestep
    }
    /// Gravity (world axes).
    pub fn gravity(&self) -> [f64; 3] {
        self.m().opt.gravity
    }
    /// `opt.integrator` (0 = Euler, 1 = RK4 in MuJoCo 2.2).
    pub fn integrator(&self) -> i32 {
        self.m().opt.integrator
    }

    /// Id of the named object, `None` if the model has no such name.
    pub fn name2id(&self, kind: ObjType, name: &str) -> Option<usize> {
        let c = CString::new(name).ok()?;
        // SAFETY: a valid model and a NUL-terminated name; mj_name2id only reads both.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), kind.raw(), c.as_ptr()) };
        (id >= 0).then_some(id as usize)
    }

    /// Name of object `id`, `None` if it is unnamed or out of range.
    pub fn id2name(&self, kind: ObjType, id: usize) -> Option<&str> {
        let id = c_int::try_from(id).ok()?;
        // SAFETY: mj_id2name range-checks id and returns null or a pointer into the
        // model's name buffer, which lives as long as self.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw(), id) };
        if p.is_null() {
            return None;
        }
        // SAFETY: non-null pointers from mj_id2name are NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }

    /// The reference joint positions, `qpos0`.
    pub fn qpos0(&self) -> &[f64] {
        // SAFETY: qpos0 has nq entries (mjmodel.h) and lives as long as self.
        unsafe { slice(self.m().qpos0, self.nq()) }
    }
    /// Body masses, `body_mass`.
    pub fn body_mass(&self) -> &[f64] {
        // SAFETY: nbody x 1.
        unsafe { slice(self.m().body_mass, self.nbody()) }
    }
    /// Principal moments of inertia of each body about its centre of mass, nbody x 3.
    pub(crate) fn body_inertia(&self) -> &[f64] {
        // SAFETY: nbody x 3.
        unsafe { slice(self.m().body_inertia, 3 * self.nbody()) }
    }
    /// Each body's parent, `body_parentid`.
    pub fn body_parentid(&self) -> &[i32] {
        // SAFETY: nbody x 1.
        unsafe { slice(self.m().body_parentid, self.nbody()) }
    }
    /// The type of joint `j`.
    pub fn jnt_type(&self, j: usize) -> JointType {
        // SAFETY: njnt x 1; the index is checked by the slice.
        let t = unsafe { slice(self.m().jnt_type, self.njnt()) }[j] as u32;
        match t {
            sys::mjJNT_FREE => JointType::Free,
            sys::mjJNT_BALL => JointType::Ball,
            sys::mjJNT_SLIDE => JointType::Slide,
            _ => JointType::Hinge,
        }
    }
    /// Each joint's first address in `qpos`, `jnt_qposadr`.
    pub fn jnt_qposadr(&self) -> &[i32] {
        // SAFETY: njnt x 1.
        unsafe { slice(self.m().jnt_qposadr, self.njnt()) }
    }
    /// Each joint's first address in `qvel`, `jnt_dofadr`.
    pub fn jnt_dofadr(&self) -> &[i32] {
        // SAFETY: njnt x 1.
        unsafe { slice(self.m().jnt_dofadr, self.njnt()) }
    }
    /// Each joint's body, `jnt_bodyid`.
    pub fn jnt_bodyid(&self) -> &[i32] {
        // SAFETY: njnt x 1.
        unsafe { slice(self.m().jnt_bodyid, self.njnt()) }
    }
    /// Whether joint `j` has limits.
    pub fn jnt_limited(&self, j: usize) -> bool {
        // SAFETY: njnt x 1.
        let s = unsafe { slice(self.m().jnt_limited, self.njnt()) };
        s[j] != 0
    }
    /// (lower, upper) of joint `j`, in radians or metres.
    pub fn jnt_range(&self, j: usize) -> (f64, f64) {
        // SAFETY: njnt x 2.
        let r = unsafe { slice(self.m().jnt_range, 2 * self.njnt()) };
        (r[2 * j], r[2 * j + 1])
    }
    /// Position of joint `j`'s anchor in its body's frame.
    pub fn jnt_pos(&self, j: usize) -> [f64; 3] {
        // SAFETY: njnt x 3.
        let p = unsafe { slice(self.m().jnt_pos, 3 * self.njnt()) };
        [p[3 * j], p[3 * j + 1], p[3 * j + 2]]
    }
    /// Spring stiffness of each joint.
    pub fn jnt_stiffness(&self) -> &[f64] {
        // SAFETY: njnt x 1.
        unsafe { slice(self.m().jnt_stiffness, self.njnt()) }
    }
    /// Viscous damping of each degree of freedom.
    pub fn dof_damping(&self) -> &[f64] {
        // SAFETY: nv x 1.
        unsafe { slice(self.m().dof_damping, self.nv()) }
    }
    /// Armature (added rotor inertia) of each degree of freedom.
    pub fn dof_armature(&self) -> &[f64] {
        // SAFETY: nv x 1.
        unsafe { slice(self.m().dof_armature, self.nv()) }
    }
    /// Each geom's body, `geom_bodyid`.
    pub fn geom_bodyid(&self) -> &[i32] {
        // SAFETY: ngeom x 1.
        unsafe { slice(self.m().geom_bodyid, self.ngeom()) }
    }
    /// The joint actuator `a` drives (`None` for a tendon or site transmission).
    pub fn actuator_joint(&self, a: usize) -> Option<usize> {
        // SAFETY: nu x 1 and nu x 2.
        let (ty, id) = unsafe {
            (
                slice(self.m().actuator_trntype, self.nu())[a],
                slice(self.m().actuator_trnid, 2 * self.nu())[2 * a],
            )
        };
        (ty as u32 == sys::mjTRN_JOINT && id >= 0).then_some(id as usize)
    }
    /// The first gear component of actuator `a` (the torque per unit control of a motor).
    pub fn actuator_gear(&self, a: usize) -> f64 {
        // SAFETY: nu x 6.
        let s = unsafe { slice(self.m().actuator_gear, 6 * self.nu()) };
        s[6 * a]
    }
    /// (lower, upper) control range of actuator `a`, and whether it is enforced.
    pub fn actuator_ctrlrange(&self, a: usize) -> (f64, f64, bool) {
        // SAFETY: nu x 2 and nu x 1.
        unsafe {
            let r = slice(self.m().actuator_ctrlrange, 2 * self.nu());
            let lim = slice(self.m().actuator_ctrllimited, self.nu())[a] != 0;
            (r[2 * a], r[2 * a + 1], lim)
        }
    }
    /// Position of site `s` in its body's frame.
    pub fn site_pos(&self, s: usize) -> [f64; 3] {
        // SAFETY: nsite x 3.
        let p = unsafe { slice(self.m().site_pos, 3 * self.nsite()) };
        [p[3 * s], p[3 * s + 1], p[3 * s + 2]]
    }
    /// The size of site `s`.
    pub fn site_size(&self, s: usize) -> [f64; 3] {
        // SAFETY: nsite x 3.
        let p = unsafe { slice(self.m().site_size, 3 * self.nsite()) };
        [p[3 * s], p[3 * s + 1], p[3 * s + 2]]
    }
    pub(crate) fn site_bodyid(&self, s: usize) -> usize {
        // SAFETY: nsite x 1.
        let ids = unsafe { slice(self.m().site_bodyid, self.nsite()) };
        ids[s] as usize
    }
}

/// A slice over a MuJoCo array; empty when the array is (null and) empty.
///
/// # Safety
/// `ptr` must point to `len` initialised values that stay valid and unaliased by writes
/// for the returned lifetime.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 || ptr.is_null() {
        return &[];
    }
    // SAFETY: the caller's contract.
    unsafe { std::slice::from_raw_parts(ptr, len) }
}

/// As [`slice`], mutable.
///
/// # Safety
/// As [`slice`], and no other reference to the values may exist for the lifetime.
pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if len == 0 || ptr.is_null() {
        return &mut [];
    }
    // SAFETY: the caller's contract.
    unsafe { std::slice::from_raw_parts_mut(ptr, len) }
}

fn path_cstring(path: &Path) -> Result<CString, MjError> {
    use std::os::unix::ffi::OsStrExt;
    CString::new(path.as_os_str().as_bytes()).map_err(|_| MjError::Invalid {
        what: "model path",
        value: path.display().to_string(),
        why: "contains a NUL byte",
    })
}
