//! The safe wrapper over the Box2D 2.4.1 shim (`shim.cpp`).
//!
//! A [`World`] owns its `b2World` and everything in it: bodies and joints are addressed
//! by [`BodyId`] / [`JointId`] indices into the world's own tables, never by pointer, and
//! are only destroyed with the world. A world is `Send` (it can move to a worker thread)
//! but not `Sync`; Box2D itself is single-threaded per world.
//!
//! Contacts: every body carries its index as Box2D user data; the shim forwards each
//! begin/end contact event with the two bodies' tags to [`on_contact`], which keeps, per
//! body, "touching" (set on begin, cleared on end: the last event wins, not a count) and
//! "began" (latched on the first begin). That is all gym's contact detector needs.
//!
//! Box2D checks its preconditions with `assert` (which aborts the process), so every
//! shape and joint is validated here first and bad input comes back as a
//! [`Box2dError`].
#![allow(unsafe_code)]

use std::ffi::{c_int, c_void};
use std::marker::{PhantomData, PhantomPinned};
use std::ptr::NonNull;
use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

use thiserror::Error;

/// Box2D's `b2_maxPolygonVertices` in 2.4.
pub(crate) const MAX_POLYGON_VERTICES: usize = 8;
/// Box2D's `b2_linearSlop`.
pub(crate) const LINEAR_SLOP: f32 = 0.005;

#[repr(C)]
struct RawWorld {
    _data: [u8; 0],
    _marker: PhantomData<(*mut u8, PhantomPinned)>,
}
#[repr(C)]
struct RawBody {
    _data: [u8; 0],
    _marker: PhantomData<(*mut u8, PhantomPinned)>,
}
#[repr(C)]
struct RawJoint {
    _data: [u8; 0],
    _marker: PhantomData<(*mut u8, PhantomPinned)>,
}

type ContactFn = unsafe extern "C" fn(ctx: *mut c_void, begin: c_int, tag_a: usize, tag_b: usize);

unsafe extern "C" {
    fn b2s_world_new(
        gx: f32,
        gy: f32,
        allow_sleep: c_int,
        f: Option<ContactFn>,
        ctx: *mut c_void,
    ) -> *mut RawWorld;
    fn b2s_world_free(w: *mut RawWorld);
    fn b2s_world_step(
        w: *mut RawWorld,
        dt: f32,
        velocity_iterations: c_int,
        position_iterations: c_int,
    );
    fn b2s_world_ray_cast_closest(
        w: *mut RawWorld,
        x1: f32,
        y1: f32,
        x2: f32,
        y2: f32,
        mask: u16,
    ) -> f32;
    fn b2s_body_new(
        w: *mut RawWorld,
        kind: c_int,
        x: f32,
        y: f32,
        angle: f32,
        tag: usize,
    ) -> *mut RawBody;
    fn b2s_body_add_polygon(
        b: *mut RawBody,
        xy: *const f32,
        n: c_int,
        density: f32,
        friction: f32,
        restitution: f32,
        category: u16,
        mask: u16,
    ) -> c_int;
    fn b2s_body_add_box(
        b: *mut RawBody,
        hx: f32,
        hy: f32,
        density: f32,
        friction: f32,
        restitution: f32,
        category: u16,
        mask: u16,
    ) -> c_int;
    fn b2s_body_add_edge(
        b: *mut RawBody,
        x1: f32,
        y1: f32,
        x2: f32,
        y2: f32,
        friction: f32,
        category: u16,
        mask: u16,
    ) -> c_int;
    fn b2s_body_state(b: *const RawBody, out: *mut f32);
    fn b2s_body_mass(b: *const RawBody, out: *mut f32);
    fn b2s_body_apply_force_to_center(b: *mut RawBody, fx: f32, fy: f32, wake: c_int);
    fn b2s_body_is_awake(b: *const RawBody) -> c_int;
    fn b2s_body_set_awake(b: *mut RawBody, awake: c_int);
    fn b2s_revolute_new(
        w: *mut RawWorld,
        a: *mut RawBody,
        b: *mut RawBody,
        ax: f32,
        ay: f32,
        bx: f32,
        by: f32,
        reference_angle: f32,
        enable_motor: c_int,
        motor_speed: f32,
        max_motor_torque: f32,
        enable_limit: c_int,
        lower: f32,
        upper: f32,
    ) -> *mut RawJoint;
    fn b2s_revolute_set_motor(j: *mut RawJoint, speed: f32, max_torque: f32);
    fn b2s_revolute_enable_limit(j: *mut RawJoint, enable: c_int);
    fn b2s_revolute_angle(j: *const RawJoint) -> f32;
    fn b2s_revolute_speed(j: *const RawJoint) -> f32;
    fn b2s_init_contact_tables() -> c_int;
}

#[derive(Debug, Error, Clone, PartialEq)]
pub(crate) enum Box2dError {
    #[error("Box2D could not allocate a {0}")]
    Alloc(&'static str),
    #[error("Box2D refused the {0} fixture")]
    Fixture(&'static str),
    #[error("the contact-table warm-up collision made no contact")]
    WarmUp,
    #[error("invalid {what}: {detail}")]
    Invalid { what: &'static str, detail: String },
}

fn invalid(what: &'static str, detail: String) -> Box2dError {
    Box2dError::Invalid { what, detail }
}

static CONTACT_TABLES: Once = Once::new();
static CONTACT_TABLES_OK: AtomicBool = AtomicBool::new(false);

/// Fills Box2D's lazily built contact-function table once, on the calling thread, before
/// any world exists (Box2D fills it without a lock on the first contact otherwise).
/// [`World::new`] calls this, so every world is created after it.
pub(crate) fn init_contact_tables() -> Result<(), Box2dError> {
    CONTACT_TABLES.call_once(|| {
        // SAFETY: the shim builds, steps and drops a private world. No other Box2D call
        // runs concurrently: every `World` is created after `call_once` has returned,
        // and `call_once` blocks other callers until this closure is done.
        let ok = unsafe { b2s_init_contact_tables() } == 0;
        CONTACT_TABLES_OK.store(ok, Ordering::Release);
    });
    if CONTACT_TABLES_OK.load(Ordering::Acquire) { Ok(()) } else { Err(Box2dError::WarmUp) }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct BodyId(usize);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct JointId(usize);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BodyKind {
    Static,
    // Box2D's three body types, mirrored whole: the walker creates no kinematic body.
    #[allow(dead_code)]
    Kinematic,
    Dynamic,
}

/// Collision filter: two fixtures collide iff each one's category meets the other's mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Filter {
    pub(crate) category: u16,
    pub(crate) mask: u16,
}

impl Default for Filter {
    fn default() -> Self {
        Filter { category: 0x0001, mask: 0xFFFF }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Material {
    pub(crate) density: f32,
    pub(crate) friction: f32,
    pub(crate) restitution: f32,
    pub(crate) filter: Filter,
}

/// A body's state: origin position, angle, centre-of-mass velocity, angular velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyState {
    pub x: f32,
    pub y: f32,
    pub angle: f32,
    pub(crate) vx: f32,
    pub(crate) vy: f32,
    pub(crate) omega: f32,
}

/// Mass, inertia about the body origin (Box2D's `GetInertia`), local centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProps {
    pub mass: f32,
    pub inertia: f32,
    pub center: (f32, f32),
}

/// A revolute joint's definition (Box2D's `b2RevoluteJointDef` without `Initialize`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RevoluteDef {
    pub(crate) anchor_a: (f32, f32),
    pub(crate) anchor_b: (f32, f32),
    pub(crate) reference_angle: f32,
    pub(crate) enable_motor: bool,
    pub(crate) motor_speed: f32,
    pub(crate) max_motor_torque: f32,
    pub(crate) enable_limit: bool,
    pub(crate) lower: f32,
    pub(crate) upper: f32,
}

/// What the contact events said about one body.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct ContactFlags {
    /// The last event involving the body was a begin (gym's `ground_contact`).
    pub(crate) touching: bool,
    /// Some contact involving the body began since the world was built (gym's `game_over`).
    pub(crate) began: bool,
}

/// Per-body contact flags, indexed by body tag. Reached from Box2D's callback through
/// a raw pointer, so it lives in its own heap allocation owned by the world.
struct ContactTable {
    flags: Vec<ContactFlags>,
}

impl ContactTable {
    fn record(&mut self, begin: bool, tag: usize) {
        if let Some(f) = self.flags.get_mut(tag) {
            f.touching = begin;
            f.began |= begin;
        }
    }
}

/// Box2D's contact callback. Must not panic (it runs inside C++).
unsafe extern "C" fn on_contact(ctx: *mut c_void, begin: c_int, tag_a: usize, tag_b: usize) {
    // SAFETY: `ctx` is the `ContactTable` allocation its world registered, alive until
    // the world is freed (which unregisters the callback first). Box2D only calls back
    // from inside `b2s_world_step`, which `World::step` calls through `&mut self`, so no
    // other reference to the table exists while this one does.
    let table = unsafe { &mut *ctx.cast::<ContactTable>() };
    table.record(begin != 0, tag_a);
    table.record(begin != 0, tag_b);
}

/// One Box2D world and everything in it.
pub(crate) struct World {
    raw: NonNull<RawWorld>,
    bodies: Vec<NonNull<RawBody>>,
    joints: Vec<NonNull<RawJoint>>,
    contacts: NonNull<ContactTable>,
}

// SAFETY: a `World` exclusively owns its b2World, its bodies, joints and contact table;
// no pointer into them is shared with anything outside the world. Box2D keeps no
// thread-local state, and its global tables are filled once by `init_contact_tables`
// before any world exists. (Box2D's global profiling counters, b2_gjkCalls and
// friends, are bumped without atomics by every world; nothing reads them.) So moving
// a world to another thread is sound; it is not `Sync`.
unsafe impl Send for World {}

impl World {
    /// A world with the given gravity. `allow_sleep` is Box2D's (and pybox2d's
    /// `doSleep`) default `true`; warm starting and continuous physics are on.
    pub(crate) fn new(gravity: (f32, f32), allow_sleep: bool) -> Result<World, Box2dError> {
        if !(gravity.0.is_finite() && gravity.1.is_finite()) {
            return Err(invalid("gravity", format!("{gravity:?}")));
        }
        init_contact_tables()?;
        let contacts = NonNull::from(Box::leak(Box::new(ContactTable { flags: Vec::new() })));
        // SAFETY: the callback and its context stay valid for the world's life: the
        // table is freed in `Drop` only after `b2s_world_free`, which unregisters the
        // listener before tearing the world down.
        let raw = unsafe {
            b2s_world_new(
                gravity.0,
                gravity.1,
                c_int::from(allow_sleep),
                Some(on_contact),
                contacts.as_ptr().cast(),
            )
        };
        match NonNull::new(raw) {
            Some(raw) => Ok(World { raw, bodies: Vec::new(), joints: Vec::new(), contacts }),
            None => {
                // SAFETY: the table came from `Box::leak` above and nothing refers to it.
                drop(unsafe { Box::from_raw(contacts.as_ptr()) });
                Err(Box2dError::Alloc("world"))
            }
        }
    }

    fn body_ptr(&self, id: BodyId) -> NonNull<RawBody> {
        self.bodies[id.0]
    }

    fn joint_ptr(&self, id: JointId) -> NonNull<RawJoint> {
        self.joints[id.0]
    }

    pub(crate) fn create_body(
        &mut self,
        kind: BodyKind,
        position: (f32, f32),
        angle: f32,
    ) -> Result<BodyId, Box2dError> {
        if !(position.0.is_finite() && position.1.is_finite() && angle.is_finite()) {
            return Err(invalid("body pose", format!("{position:?} angle {angle}")));
        }
        let tag = self.bodies.len();
        let kind = match kind {
            BodyKind::Static => 0,
            BodyKind::Kinematic => 1,
            BodyKind::Dynamic => 2,
        };
        self.bodies.reserve(1);
        // SAFETY: no Box2D call is in progress (we hold `&mut self`), so the callback
        // cannot be using the table.
        unsafe { (*self.contacts.as_ptr()).flags.push(ContactFlags::default()) };
        // SAFETY: `self.raw` is a live world; the shim copies the arguments.
        let raw =
            unsafe { b2s_body_new(self.raw.as_ptr(), kind, position.0, position.1, angle, tag) };
        let body = NonNull::new(raw).ok_or(Box2dError::Alloc("body"))?;
        self.bodies.push(body);
        Ok(BodyId(tag))
    }

    /// A convex polygon fixture: 3 to 8 vertices in either winding, strictly convex,
    /// vertices further apart than half Box2D's linear slop (Box2D's own hull
    /// computation would otherwise drop or weld them, or assert).
    pub(crate) fn add_polygon(
        &mut self,
        body: BodyId,
        vertices: &[(f32, f32)],
        material: Material,
    ) -> Result<(), Box2dError> {
        check_material(&material)?;
        check_convex(vertices)?;
        let mut xy = [0.0f32; 2 * MAX_POLYGON_VERTICES];
        for (i, &(x, y)) in vertices.iter().enumerate() {
            xy[2 * i] = x;
            xy[2 * i + 1] = y;
        }
        let b = self.body_ptr(body);
        // SAFETY: `b` belongs to this live world; `xy` holds `vertices.len()` (<= 8)
        // pairs and outlives the call, which copies them.
        let rc = unsafe {
            b2s_body_add_polygon(
                b.as_ptr(),
                xy.as_ptr(),
                vertices.len() as c_int,
                material.density,
                material.friction,
                material.restitution,
                material.filter.category,
                material.filter.mask,
            )
        };
        if rc == 0 { Ok(()) } else { Err(Box2dError::Fixture("polygon")) }
    }

    /// An axis-aligned box centred on the body origin, half-extents `hx`, `hy`.
    pub(crate) fn add_box(
        &mut self,
        body: BodyId,
        hx: f32,
        hy: f32,
        material: Material,
    ) -> Result<(), Box2dError> {
        check_material(&material)?;
        // Box2D's polygon mass computation asserts a positive area.
        if !(hx.is_finite() && hy.is_finite() && hx > LINEAR_SLOP && hy > LINEAR_SLOP) {
            return Err(invalid(
                "box half-extents",
                format!("({hx}, {hy}), expected > {LINEAR_SLOP}"),
            ));
        }
        let b = self.body_ptr(body);
        // SAFETY: `b` belongs to this live world; the arguments are plain values.
        let rc = unsafe {
            b2s_body_add_box(
                b.as_ptr(),
                hx,
                hy,
                material.density,
                material.friction,
                material.restitution,
                material.filter.category,
                material.filter.mask,
            )
        };
        if rc == 0 { Ok(()) } else { Err(Box2dError::Fixture("box")) }
    }

    /// A two-sided edge from `p1` to `p2` (Box2D 2.3's `b2EdgeShape::Set`).
    pub(crate) fn add_edge(
        &mut self,
        body: BodyId,
        p1: (f32, f32),
        p2: (f32, f32),
        friction: f32,
        filter: Filter,
    ) -> Result<(), Box2dError> {
        let finite = [p1.0, p1.1, p2.0, p2.1, friction].iter().all(|v| v.is_finite());
        let (dx, dy) = (p2.0 - p1.0, p2.1 - p1.1);
        if !finite || friction < 0.0 || dx * dx + dy * dy <= LINEAR_SLOP * LINEAR_SLOP {
            return Err(invalid("edge", format!("{p1:?} -> {p2:?}, friction {friction}")));
        }
        let b = self.body_ptr(body);
        // SAFETY: `b` belongs to this live world; the arguments are plain values.
        let rc = unsafe {
            b2s_body_add_edge(
                b.as_ptr(),
                p1.0,
                p1.1,
                p2.0,
                p2.1,
                friction,
                filter.category,
                filter.mask,
            )
        };
        if rc == 0 { Ok(()) } else { Err(Box2dError::Fixture("edge")) }
    }

    pub(crate) fn state(&self, body: BodyId) -> BodyState {
        let b = self.body_ptr(body);
        let mut out = [0.0f32; 6];
        // SAFETY: `b` belongs to this live world; `out` has the 6 floats the shim writes.
        unsafe { b2s_body_state(b.as_ptr(), out.as_mut_ptr()) };
        BodyState { x: out[0], y: out[1], angle: out[2], vx: out[3], vy: out[4], omega: out[5] }
    }

    pub(crate) fn mass(&self, body: BodyId) -> MassProps {
        let b = self.body_ptr(body);
        let mut out = [0.0f32; 4];
        // SAFETY: `b` belongs to this live world; `out` has the 4 floats the shim writes.
        unsafe { b2s_body_mass(b.as_ptr(), out.as_mut_ptr()) };
        MassProps { mass: out[0], inertia: out[1], center: (out[2], out[3]) }
    }

    /// Box2D's `ApplyForceToCenter`: the force acts during the next step only.
    pub(crate) fn apply_force_to_center(&mut self, body: BodyId, force: (f32, f32), wake: bool) {
        debug_assert!(force.0.is_finite() && force.1.is_finite());
        let b = self.body_ptr(body);
        // SAFETY: `b` belongs to this live world; the arguments are plain values.
        unsafe { b2s_body_apply_force_to_center(b.as_ptr(), force.0, force.1, c_int::from(wake)) };
    }

    pub(crate) fn is_awake(&self, body: BodyId) -> bool {
        let b = self.body_ptr(body);
        // SAFETY: `b` belongs to this live world.
        unsafe { b2s_body_is_awake(b.as_ptr()) != 0 }
    }

    /// Box2D 2.4's `SetAwake` (which, unlike 2.3's, also restarts the sleep timer of a
    /// body that is already awake).
    pub(crate) fn set_awake(&mut self, body: BodyId, awake: bool) {
        let b = self.body_ptr(body);
        // SAFETY: `b` belongs to this live world.
        unsafe { b2s_body_set_awake(b.as_ptr(), c_int::from(awake)) };
    }

    pub(crate) fn create_revolute(
        &mut self,
        a: BodyId,
        b: BodyId,
        def: &RevoluteDef,
    ) -> Result<JointId, Box2dError> {
        let values = [
            def.anchor_a.0,
            def.anchor_a.1,
            def.anchor_b.0,
            def.anchor_b.1,
            def.reference_angle,
            def.motor_speed,
            def.max_motor_torque,
            def.lower,
            def.upper,
        ];
        if a == b || !values.iter().all(|v| v.is_finite()) || def.lower > def.upper {
            return Err(invalid("revolute joint", format!("{a:?}-{b:?} {def:?}")));
        }
        let (pa, pb) = (self.body_ptr(a), self.body_ptr(b));
        self.joints.reserve(1);
        // SAFETY: both bodies belong to this live world and differ; the rest are values.
        let raw = unsafe {
            b2s_revolute_new(
                self.raw.as_ptr(),
                pa.as_ptr(),
                pb.as_ptr(),
                def.anchor_a.0,
                def.anchor_a.1,
                def.anchor_b.0,
                def.anchor_b.1,
                def.reference_angle,
                c_int::from(def.enable_motor),
                def.motor_speed,
                def.max_motor_torque,
                c_int::from(def.enable_limit),
                def.lower,
                def.upper,
            )
        };
        let joint = NonNull::new(raw).ok_or(Box2dError::Alloc("joint"))?;
        self.joints.push(joint);
        Ok(JointId(self.joints.len() - 1))
    }

    /// `SetMotorSpeed` then `SetMaxMotorTorque` (each wakes the bodies in 2.4 only when
    /// the value changes).
    pub(crate) fn set_motor(&mut self, joint: JointId, speed: f32, max_torque: f32) {
        debug_assert!(speed.is_finite() && max_torque.is_finite());
        let j = self.joint_ptr(joint);
        // SAFETY: `j` belongs to this live world; the arguments are plain values.
        unsafe { b2s_revolute_set_motor(j.as_ptr(), speed, max_torque) };
    }

    /// `EnableLimit`: a change wakes both bodies and zeroes the limit impulses.
    pub(crate) fn enable_limit(&mut self, joint: JointId, enable: bool) {
        let j = self.joint_ptr(joint);
        // SAFETY: `j` belongs to this live world.
        unsafe { b2s_revolute_enable_limit(j.as_ptr(), c_int::from(enable)) };
    }

    /// angle_B - angle_A - reference angle.
    pub(crate) fn joint_angle(&self, joint: JointId) -> f32 {
        let j = self.joint_ptr(joint);
        // SAFETY: `j` belongs to this live world.
        unsafe { b2s_revolute_angle(j.as_ptr()) }
    }

    /// omega_B - omega_A.
    pub(crate) fn joint_speed(&self, joint: JointId) -> f32 {
        let j = self.joint_ptr(joint);
        // SAFETY: `j` belongs to this live world.
        unsafe { b2s_revolute_speed(j.as_ptr()) }
    }

    /// `b2World::Step`. Contact events raised during it update [`World::contact`].
    pub(crate) fn step(&mut self, dt: f32, velocity_iterations: i32, position_iterations: i32) {
        // SAFETY: `self.raw` is a live world; `&mut self` guarantees that nothing else
        // touches the world or its contact table while Box2D (and the callback) runs.
        unsafe { b2s_world_step(self.raw.as_ptr(), dt, velocity_iterations, position_iterations) };
    }

    /// The closest fixture along `p1 -> p2` whose category bits meet `mask`, as a
    /// fraction of the segment (gym v3's lidar); 1.0 when nothing is hit, and for a
    /// zero-length or non-finite segment (which Box2D would assert on).
    pub(crate) fn ray_cast_closest(&mut self, p1: (f32, f32), p2: (f32, f32), mask: u16) -> f32 {
        let (dx, dy) = (p2.0 - p1.0, p2.1 - p1.1);
        let len2 = dx * dx + dy * dy;
        if !(len2 > 0.0 && len2.is_finite() && p1.0.is_finite() && p1.1.is_finite()) {
            return 1.0;
        }
        // SAFETY: `self.raw` is a live world and the segment is non-degenerate. A ray
        // cast raises no contact events.
        unsafe { b2s_world_ray_cast_closest(self.raw.as_ptr(), p1.0, p1.1, p2.0, p2.1, mask) }
    }

    pub(crate) fn contact(&self, body: BodyId) -> ContactFlags {
        // SAFETY: no Box2D call is running (they all need `&mut self`, we hold `&self`),
        // so the callback cannot be writing the table.
        let table = unsafe { self.contacts.as_ref() };
        table.flags[body.0]
    }
}

impl Drop for World {
    fn drop(&mut self) {
        // SAFETY: `raw` is the live world we own; freeing it frees every body and joint
        // (their pointers in our tables die with it) and unregisters the callback.
        // Then nothing refers to the contact table, which came from `Box::leak`.
        unsafe {
            b2s_world_free(self.raw.as_ptr());
            drop(Box::from_raw(self.contacts.as_ptr()));
        }
    }
}

fn check_material(m: &Material) -> Result<(), Box2dError> {
    let ok = m.density.is_finite()
        && m.density >= 0.0
        && m.friction.is_finite()
        && m.friction >= 0.0
        && m.restitution.is_finite()
        && m.restitution >= 0.0;
    if ok { Ok(()) } else { Err(invalid("material", format!("{m:?}"))) }
}

fn check_convex(v: &[(f32, f32)]) -> Result<(), Box2dError> {
    let n = v.len();
    let bad = |why: &str| invalid("polygon", format!("{v:?}: {why}"));
    if !(3..=MAX_POLYGON_VERTICES).contains(&n) {
        return Err(bad("expected 3 to 8 vertices"));
    }
    if !v.iter().all(|p| p.0.is_finite() && p.1.is_finite()) {
        return Err(bad("non-finite vertex"));
    }
    let weld = 0.5 * LINEAR_SLOP;
    for i in 0..n {
        for j in i + 1..n {
            let (dx, dy) = (v[j].0 - v[i].0, v[j].1 - v[i].1);
            if dx * dx + dy * dy <= weld * weld {
                return Err(bad("two vertices closer than half the linear slop"));
            }
        }
    }
    // Strictly convex: every turn has the same sign, and the area is positive.
    let mut sign = 0.0f64;
    let mut area2 = 0.0f64;
    for i in 0..n {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        let cross = f64::from(b.0 - a.0) * f64::from(c.1 - b.1)
            - f64::from(b.1 - a.1) * f64::from(c.0 - b.0);
        if cross == 0.0 || (sign != 0.0 && cross.signum() != sign) {
            return Err(bad("not strictly convex"));
        }
        sign = cross.signum();
        area2 += f64::from(a.0) * f64::from(b.1) - f64::from(b.0) * f64::from(a.1);
    }
    if area2.abs() * 0.5 <= f64::from(f32::EPSILON) {
        return Err(bad("zero area"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ground_material() -> Material {
        Material { density: 1.0, friction: 0.5, restitution: 0.0, filter: Filter::default() }
    }

    #[test]
    fn falling_box_lands_and_reports_contact() {
        let mut w = World::new((0.0, -10.0), true).unwrap();
        let ground = w.create_body(BodyKind::Static, (0.0, 0.0), 0.0).unwrap();
        w.add_edge(ground, (-5.0, 0.0), (5.0, 0.0), 0.5, Filter::default()).unwrap();
        let b = w.create_body(BodyKind::Dynamic, (0.0, 2.0), 0.0).unwrap();
        w.add_box(b, 0.5, 0.5, ground_material()).unwrap();
        assert_eq!(w.contact(b), ContactFlags::default());
        // Free fall: y(t) = 2 - 5 t^2 (Box2D's symplectic Euler lags slightly behind).
        for _ in 0..10 {
            w.step(1.0 / 60.0, 8, 3);
        }
        let s = w.state(b);
        let t = 10.0 / 60.0;
        assert!((f64::from(s.y) - (2.0 - 5.0 * t * t)).abs() < 0.02, "{s:?}");
        for _ in 0..120 {
            w.step(1.0 / 60.0, 8, 3);
        }
        let s = w.state(b);
        // Resting on the edge: centre half a side up, plus the polygon skin.
        assert!((s.y - 0.51).abs() < 0.01, "{s:?}");
        let c = w.contact(b);
        assert!(c.touching && c.began);
        assert!(w.contact(ground).touching);
        // Mass of a 1 x 1 box of density 1.
        let m = w.mass(b);
        assert!((m.mass - 1.0).abs() < 1e-6);
        assert!((m.inertia - 1.0 / 6.0).abs() < 1e-6);
    }

    #[test]
    fn ray_cast_reports_closest_matching_fixture() {
        let mut w = World::new((0.0, -10.0), true).unwrap();
        let g = w.create_body(BodyKind::Static, (0.0, 0.0), 0.0).unwrap();
        // Edges at y = 1, 2 (ground) and y = 3 (category 2, masked out).
        w.add_edge(g, (-1.0, 1.0), (1.0, 1.0), 1.0, Filter::default()).unwrap();
        w.add_edge(g, (-1.0, 2.0), (1.0, 2.0), 1.0, Filter::default()).unwrap();
        w.add_edge(g, (-1.0, 3.0), (1.0, 3.0), 1.0, Filter { category: 2, mask: 0xFFFF }).unwrap();
        let f = w.ray_cast_closest((0.0, 4.0), (0.0, 0.0), 1);
        assert!((f - 0.5).abs() < 1e-6, "{f}");
        let f = w.ray_cast_closest((0.0, 4.0), (0.0, 0.0), 2);
        assert!((f - 0.25).abs() < 1e-6, "{f}");
        assert_eq!(w.ray_cast_closest((0.0, 4.0), (0.0, 3.5), 0xFFFF), 1.0);
        assert_eq!(w.ray_cast_closest((0.0, 4.0), (0.0, 4.0), 0xFFFF), 1.0);
    }

    #[test]
    fn bad_shapes_are_errors_not_aborts() {
        let mut w = World::new((0.0, -10.0), true).unwrap();
        let b = w.create_body(BodyKind::Dynamic, (0.0, 0.0), 0.0).unwrap();
        let m = ground_material();
        assert!(w.add_polygon(b, &[(0.0, 0.0), (1.0, 0.0)], m).is_err());
        assert!(w.add_polygon(b, &[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)], m).is_err());
        let concave = [(0.0, 0.0), (2.0, 0.0), (1.0, 0.2), (1.0, 2.0)];
        assert!(w.add_polygon(b, &concave, m).is_err());
        assert!(w.add_box(b, 0.0, 1.0, m).is_err());
        assert!(w.add_edge(b, (0.0, 0.0), (0.0, 0.0), 1.0, Filter::default()).is_err());
        assert!(w.create_body(BodyKind::Static, (f32::NAN, 0.0), 0.0).is_err());
        let def = RevoluteDef {
            anchor_a: (0.0, 0.0),
            anchor_b: (0.0, 0.0),
            reference_angle: 0.0,
            enable_motor: false,
            motor_speed: 0.0,
            max_motor_torque: 0.0,
            enable_limit: true,
            lower: 1.0,
            upper: -1.0,
        };
        assert!(w.create_revolute(b, b, &def).is_err());
        // A clockwise square is fine (Box2D recomputes the hull).
        let cw = [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)];
        w.add_polygon(b, &cw, m).unwrap();
    }

    #[test]
    fn world_is_send() {
        fn assert_send<T: Send>() {}
        assert_send::<World>();
        let h = std::thread::spawn(|| {
            let mut w = World::new((0.0, -10.0), true).unwrap();
            let b = w.create_body(BodyKind::Dynamic, (0.0, 0.0), 0.0).unwrap();
            w.add_box(b, 0.5, 0.5, ground_material()).unwrap();
            w.step(0.1, 8, 3);
            w
        });
        let w = h.join().unwrap();
        assert!(w.state(BodyId(0)).y < 0.0);
    }
}
