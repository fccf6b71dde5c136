//! `Data`: one simulation state (`mjData`) of a shared [`Model`], stepped through the C
//! guard so MuJoCo's fatal errors come back as [`MjError::Fatal`] and its warnings are
//! counted per call.
#![allow(unsafe_code)]

use std::ffi::{CStr, c_int};
use std::ptr::NonNull;
use std::sync::Arc;

use mujoco_sys as sys;

use super::error::MjError;
use super::model::{Model, last_warning, one_line, slice, slice_mut};

/// Number of MuJoCo warning kinds (`mjNWARNING`).
pub(crate) const NWARNING: usize = sys::mjNWARNING as usize;

/// MuJoCo's warning kinds (`mjtWarning`), in counter order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Warning {
    /// `mjWARN_INERTIA`.
    Inertia,
    /// `mjWARN_CONTACTFULL`.
    ContactFull,
    /// `mjWARN_CNSTRFULL`.
    ConstraintFull,
    /// `mjWARN_VGEOMFULL`.
    VGeomFull,
    /// `mjWARN_BADQPOS`.
    BadQpos,
    /// `mjWARN_BADQVEL`.
    BadQvel,
    /// `mjWARN_BADQACC`.
    BadQacc,
    /// `mjWARN_BADCTRL`.
    BadCtrl,
}

impl Warning {
    pub(crate) const ALL: [Warning; NWARNING] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Warning::Inertia => "near-singular inertia matrix",
            Warning::ContactFull => "contact buffer full (raise <size nconmax>)",
            Warning::ConstraintFull => "constraint buffer full (raise <size njmax>)",
            Warning::VGeomFull => "visual geom buffer full",
            Warning::BadQpos => "bad number in qpos",
            Warning::BadQvel => "bad number in qvel",
            Warning::BadQacc => "bad number in qacc",
            Warning::BadCtrl => "bad number in ctrl",
        }
    }

    /// The warnings MuJoCo raises when it found a NaN/Inf/huge state and silently reset
    /// the simulation (`mj_checkPos`, `mj_checkVel`, `mj_checkAcc`).
    pub(crate) fn is_nan_reset(self) -> bool {
        matches!(self, Warning::BadQpos | Warning::BadQvel | Warning::BadQacc)
    }
}

/// What one guarded stepping call saw: how often each warning fired during it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepReport {
    pub(crate) counts: [u32; NWARNING],
    /// `lastinfo` of each warning that fired (the DOF, or the buffer size, MuJoCo names).
    pub(crate) info: [i32; NWARNING],
}

impl StepReport {
    /// No warning fired.
    pub fn is_clean(&self) -> bool {
        self.counts.iter().all(|&c| c == 0)
    }
    /// MuJoCo found a bad state and reset the simulation during the call.
    pub fn nan_reset(&self) -> bool {
        self.fired().any(|(w, _, _)| w.is_nan_reset())
    }
    /// Each warning that fired: (kind, times, lastinfo).
    pub fn fired(&self) -> impl Iterator<Item = (Warning, u32, i32)> + '_ {
        Warning::ALL
            .iter()
            .enumerate()
            .filter(|(i, _)| self.counts[*i] > 0)
            .map(|(i, w)| (*w, self.counts[i], self.info[i]))
    }
    /// A one-line description, with MuJoCo's own text of the last warning when the guard
    /// caught one on this thread. Allocates: call it on the error path only.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> =
            self.fired().map(|(w, n, info)| format!("{} x{n} (info {info})", w.name())).collect();
        if let Some(msg) = last_warning() {
            parts.push(format!("MuJoCo: {}", one_line(&msg)));
        }
        parts.join("; ")
    }
}

/// One contact MuJoCo found, reduced to what the tasks read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The first geom.
    pub geom1: usize,
    /// The second geom.
    pub geom2: usize,
    /// Signed distance (negative: penetration).
    pub(crate) dist: f64,
    /// Whether the solver acts on it (mjContact.exclude == 0).
    pub active: bool,
}

/// An owned `mjData` tied to its `Arc<Model>`, so it can neither outlive the model nor be
/// stepped with another one.
pub struct Data {
    raw: NonNull<sys::mjData>,
    model: Arc<Model>,
    /// The position- and velocity-dependent quantities (xipos, xquat, cvel, contacts)
    /// describe the current qpos/qvel: set by forward/step1/step_split, cleared by
    /// anything that moves the state without recomputing them.
    fresh: bool,
    totals: [u64; NWARNING],
}

// SAFETY: the mjData is owned by this value alone and reached only through &self / &mut
// self; MuJoCo keeps no thread affinity for an mjData (each thread may own one). The
// shared Model is Sync. Data is deliberately not Sync: stepping mutates it.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: raw came from mj_makeData and is freed exactly once here.
        unsafe { sys::mj_deleteData(self.raw.as_ptr()) }
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data").field("time", &self.time()).finish_non_exhaustive()
    }
}

fn fatal(call: &'static str) -> MjError {
    // SAFETY: the guard's thread-local error buffer is always NUL-terminated.
    let message = one_line(&unsafe { CStr::from_ptr(sys::mjg_last_error()) }.to_string_lossy());
    MjError::Fatal { call, message }
}

impl Data {
    /// A fresh state at the model's reference configuration (`mj_makeData`, guarded).
    pub fn new(model: Arc<Model>) -> Result<Data, MjError> {
        let mut raw: *mut sys::mjData = std::ptr::null_mut();
        // SAFETY: a valid model; `raw` is a valid out-pointer. On failure it stays null.
        let rc = unsafe { sys::mjg_make_data(model.as_ptr(), &mut raw) };
        match NonNull::new(raw) {
            Some(raw) if rc == 0 => Ok(Data { raw, model, fresh: false, totals: [0; NWARNING] }),
            _ => Err(fatal("mj_makeData")),
        }
    }

    pub(crate) fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Makes this state a copy of `src`, every field (`mj_copyData`): what is computed from
    /// it next is what `src` gives. Both must be states of the same model (one `Arc`).
    pub(crate) fn copy_from(&mut self, src: &Data) -> Result<(), MjError> {
        if !Arc::ptr_eq(&self.model, &src.model) {
            return Err(MjError::Invalid {
                what: "mjData copy",
                value: src.model.source().to_string(),
                why: "the source state belongs to another model",
            });
        }
        // SAFETY: both mjData were made for this model (checked above), so their buffers
        // have the sizes mj_copyData reads from it; dest is exclusively borrowed, src is
        // another value (two `&` cannot alias one `&mut`).
        let rc =
            unsafe { sys::mjg_copy_data(self.model.as_ptr(), self.raw.as_ptr(), src.raw.as_ptr()) };
        self.fresh = src.fresh;
        if rc != 0 {
            self.fresh = false;
            return Err(fatal("mj_copyData"));
        }
        self.totals = src.totals;
        Ok(())
    }

    /// Appends the whole state as bytes: the freshness flag, the counts and scalars of
    /// `mjData` (time, energy, contact and constraint counts, warnings, the stack mark,
    /// memory and solver diagnostics; the timers are left out) and its main buffer, which
    /// holds every array (qpos, qvel, the warm start, the derived quantities, contacts).
    /// All of it, not only the integration state: `mj_step1` normalises the free joints'
    /// quaternions in `qpos` in place, so recomputing the derived quantities from a saved
    /// `qpos` is not the same bits as the step that made them.
    pub(crate) fn write_state(&self, out: &mut Vec<u8>) {
        let d = self.d();
        out.push(u8::from(self.fresh));
        let ints = [
            d.nstack,
            d.nbuffer,
            d.pstack,
            d.maxuse_stack,
            d.maxuse_con,
            d.maxuse_efc,
            d.solver_iter,
            d.solver_nnz,
            d.ne,
            d.nf,
            d.nefc,
            d.ncon,
        ];
        for v in ints {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for w in &d.warning {
            out.extend_from_slice(&w.lastinfo.to_le_bytes());
            out.extend_from_slice(&w.number.to_le_bytes());
        }
        for v in [d.solver_fwdinv[0], d.solver_fwdinv[1], d.time, d.energy[0], d.energy[1]] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        // SAFETY: the buffer is nbuffer bytes that mj_makeData allocated and
        // mj_resetData zeroed, so every byte is initialised; &self excludes writers.
        out.extend_from_slice(unsafe { slice(d.buffer as *const u8, d.nbuffer as usize) });
    }

    /// How many bytes [`Data::write_state`] writes.
    pub(crate) fn state_len(&self) -> usize {
        1 + 4 * (12 + 2 * NWARNING) + 8 * 5 + self.buffer_len()
    }

    /// Puts back a state [`Data::write_state`] wrote for a model of these sizes (the
    /// sizes are checked): the next steps are the same bits as after the save.
    pub(crate) fn read_state(&mut self, bytes: &[u8]) -> Result<(), MjError> {
        let refuse = |why: String| MjError::Invalid {
            what: "saved physics state",
            value: why,
            why: "it is a state of another model",
        };
        if bytes.len() != self.state_len() {
            return Err(refuse(format!(
                "{} bytes, the model needs {}",
                bytes.len(),
                self.state_len()
            )));
        }
        let int = |k: usize| i32::from_le_bytes(bytes[1 + 4 * k..5 + 4 * k].try_into().expect("4"));
        let (nstack, nbuffer) = (int(0), int(1));
        if (nstack, nbuffer) != (self.d().nstack, self.d().nbuffer) {
            return Err(refuse(format!("stack {nstack} and buffer {nbuffer} sizes")));
        }
        let fresh = bytes[0] != 0;
        let nint = 12 + 2 * NWARNING;
        let float = |k: usize| {
            let at = 1 + 4 * nint + 8 * k;
            f64::from_le_bytes(bytes[at..at + 8].try_into().expect("8"))
        };
        let buffer = &bytes[1 + 4 * nint + 8 * 5..];
        // SAFETY: exclusive access through &mut self; plain fields, and a buffer of
        // exactly nbuffer bytes (checked above) into which every array pointer points.
        unsafe {
            let d = self.raw.as_mut();
            d.pstack = int(2);
            d.maxuse_stack = int(3);
            d.maxuse_con = int(4);
            d.maxuse_efc = int(5);
            d.solver_iter = int(6);
            d.solver_nnz = int(7);
            d.ne = int(8);
            d.nf = int(9);
            d.nefc = int(10);
            d.ncon = int(11);
            for (w, k) in d.warning.iter_mut().zip((12..).step_by(2)) {
                w.lastinfo = int(k);
                w.number = int(k + 1);
            }
            d.solver_fwdinv = [float(0), float(1)];
            d.time = float(2);
            d.energy = [float(3), float(4)];
            slice_mut(d.buffer as *mut u8, buffer.len()).copy_from_slice(buffer);
        }
        self.fresh = fresh;
        Ok(())
    }

    /// Bytes of the main buffer (every array of the state).
    pub(crate) fn buffer_len(&self) -> usize {
        self.d().nbuffer as usize
    }

    /// The raw state, for the render layer's `mjv_updateScene` (which takes it mutable).
    pub(crate) fn as_mut_ptr(&mut self) -> *mut sys::mjData {
        self.raw.as_ptr()
    }

    fn d(&self) -> &sys::mjData {
        // SAFETY: raw is valid for the lifetime of self; &self excludes &mut access.
        unsafe { self.raw.as_ref() }
    }

    fn run(
        &mut self,
        call: &'static str,
        f: unsafe extern "C" fn(*const sys::mjModel, *mut sys::mjData) -> c_int,
    ) -> Result<StepReport, MjError> {
        self.arm_counters();
        // SAFETY: model and data are valid and belong together (Data::new); f is one of
        // the guard's wrappers, which never unwind and report fatal errors by return code.
        let rc = unsafe { f(self.model.as_ptr(), self.raw.as_ptr()) };
        self.finish(call, rc)
    }

    /// Zeroes the warning counters, so after the call every nonzero counter fired during
    /// it (a NaN reset also zeroes them before it counts, so nothing is lost).
    fn arm_counters(&mut self) {
        // SAFETY: exclusive access through &mut self; warning is a plain array.
        let d = unsafe { self.raw.as_mut() };
        for w in d.warning.iter_mut() {
            w.number = 0;
        }
    }

    fn finish(&mut self, call: &'static str, rc: c_int) -> Result<StepReport, MjError> {
        if rc != 0 {
            self.fresh = false;
            return Err(fatal(call));
        }
        let mut report = StepReport::default();
        for (i, w) in self.d().warning.iter().enumerate() {
            report.counts[i] = w.number.max(0) as u32;
            report.info[i] = w.lastinfo;
        }
        for (t, c) in self.totals.iter_mut().zip(report.counts) {
            *t += u64::from(c);
        }
        Ok(report)
    }

    /// `n` calls of `mj_step`. Afterwards xipos, contacts etc. describe the state before
    /// the last integration (MuJoCo's usual one-substep lag).
    pub fn step(&mut self, n: usize) -> Result<StepReport, MjError> {
        self.fresh = false;
        self.arm_counters();
        // SAFETY: as in run().
        let rc = unsafe { sys::mjg_step(self.model.as_ptr(), self.raw.as_ptr(), n as c_int) };
        self.finish("mj_step", rc)
    }

    /// `n` calls of `mj_step` with no warning bookkeeping (the benchmarks' raw loop).
    pub(crate) fn step_bare(&mut self, n: usize) -> Result<(), MjError> {
        self.fresh = false;
        // SAFETY: as in run().
        let rc = unsafe { sys::mjg_step(self.model.as_ptr(), self.raw.as_ptr(), n as c_int) };
        if rc != 0 { Err(fatal("mj_step")) } else { Ok(()) }
    }

    /// The same physics as `step(n)` (bit for bit with the Euler integrator), arranged so
    /// that afterwards the position- and velocity-dependent quantities (xipos, xquat,
    /// cvel, contacts) describe the state after the step: `mj_step2`, `n - 1` x
    /// `mj_step`, `mj_step1`. Runs `mj_step1` first if the state was changed since.
    pub fn step_split(&mut self, n: usize) -> Result<StepReport, MjError> {
        if n == 0 {
            return Ok(StepReport::default());
        }
        if !self.fresh {
            self.step1()?;
        }
        self.arm_counters();
        // SAFETY: as in run().
        let rc = unsafe { sys::mjg_step_split(self.model.as_ptr(), self.raw.as_ptr(), n as c_int) };
        self.fresh = rc == 0;
        self.finish("mj_step", rc)
    }

    /// `mj_forward`: every derived quantity for the current state.
    pub fn forward(&mut self) -> Result<StepReport, MjError> {
        let r = self.run("mj_forward", sys::mjg_forward);
        self.fresh = r.is_ok();
        r
    }

    /// `mj_step1`: the position- and velocity-dependent quantities for the current state.
    pub(crate) fn step1(&mut self) -> Result<StepReport, MjError> {
        let r = self.run("mj_step1", sys::mjg_step1);
        self.fresh = r.is_ok();
        r
    }

    /// `mj_resetData`: the model's reference configuration, zero velocity, time 0.
    pub fn reset(&mut self) -> Result<(), MjError> {
        self.fresh = false;
        self.run("mj_resetData", sys::mjg_reset_data).map(|_| ())
    }

    /// Every warning counted by this Data's guarded calls since it was made.
    pub fn warning_totals(&self) -> [u64; NWARNING] {
        self.totals
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.d().time
    }
    /// Joint positions (`nq`).
    pub fn qpos(&self) -> &[f64] {
        // SAFETY: qpos has nq entries; &self excludes writers.
        unsafe { slice(self.d().qpos, self.model.nq()) }
    }
    /// Joint positions, to set.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        self.fresh = false;
        let nq = self.model.nq();
        // SAFETY: qpos has nq entries; &mut self gives exclusive access.
        unsafe { slice_mut(self.raw.as_ref().qpos, nq) }
    }
    /// Joint velocities (`nv`).
    pub fn qvel(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qvel, self.model.nv()) }
    }
    /// Joint velocities, to set.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        self.fresh = false;
        let nv = self.model.nv();
        // SAFETY: nv entries; exclusive through &mut self.
        unsafe { slice_mut(self.raw.as_ref().qvel, nv) }
    }
    /// Joint accelerations (`nv`).
    pub fn qacc(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qacc, self.model.nv()) }
    }
    pub(crate) fn ctrl(&self) -> &[f64] {
        // SAFETY: nu entries.
        unsafe { slice(self.d().ctrl, self.model.nu()) }
    }
    /// Controls are read only by the acceleration stage, so writing them keeps the
    /// position/velocity quantities valid.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        let nu = self.model.nu();
        // SAFETY: nu entries; exclusive through &mut self.
        unsafe { slice_mut(self.raw.as_ref().ctrl, nu) }
    }
    /// Body frame origins, nbody x 3.
    pub fn xpos(&self) -> &[f64] {
        // SAFETY: nbody x 3.
        unsafe { slice(self.d().xpos, 3 * self.model.nbody()) }
    }
    /// Body frame orientations (w, x, y, z), nbody x 4.
    pub(crate) fn xquat(&self) -> &[f64] {
        // SAFETY: nbody x 4.
        unsafe { slice(self.d().xquat, 4 * self.model.nbody()) }
    }
    /// Body centres of mass, nbody x 3.
    pub fn xipos(&self) -> &[f64] {
        // SAFETY: nbody x 3.
        unsafe { slice(self.d().xipos, 3 * self.model.nbody()) }
    }
    /// Orientations of the bodies' principal inertia frames (row-major 3x3), nbody x 9.
    pub(crate) fn ximat(&self) -> &[f64] {
        // SAFETY: nbody x 9.
        unsafe { slice(self.d().ximat, 9 * self.model.nbody()) }
    }
    /// Geom centres, ngeom x 3.
    pub fn geom_xpos(&self) -> &[f64] {
        // SAFETY: ngeom x 3.
        unsafe { slice(self.d().geom_xpos, 3 * self.model.ngeom()) }
    }
    /// Number of contacts and of constraint rows MuJoCo built in the last collision pass.
    pub fn ncon(&self) -> usize {
        self.d().ncon.max(0) as usize
    }
    /// Active constraints.
    pub fn nefc(&self) -> usize {
        self.d().nefc.max(0) as usize
    }
    /// The contacts of the last collision pass.
    pub fn contacts(&self) -> impl ExactSizeIterator<Item = Contact> + '_ {
        // SAFETY: contact holds ncon (<= nconmax) initialised entries.
        let c = unsafe { slice(self.d().contact, self.ncon()) };
        c.iter().map(|c| Contact {
            geom1: c.geom1 as usize,
            geom2: c.geom2 as usize,
            dist: c.dist,
            active: c.exclude == 0,
        })
    }
    /// (angular, linear) velocity of body `b` at its centre of mass, in world axes
    /// (`mj_objectVelocity`, needs a current velocity stage).
    pub(crate) fn body_com_velocity(&self, b: usize) -> [f64; 6] {
        assert!(b < self.model.nbody(), "body {b} out of range");
        let mut res = [0.0; 6];
        // SAFETY: a valid model/data pair, a body id in range and a 6-element output.
        // mj_objectVelocity only reads the data (cvel, xipos, subtree_com).
        unsafe {
            sys::mj_objectVelocity(
                self.model.as_ptr(),
                self.raw.as_ptr(),
                sys::mjOBJ_BODY as c_int,
                b as c_int,
                res.as_mut_ptr(),
                0,
            )
        };
        res
    }
}
