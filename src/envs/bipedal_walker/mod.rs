//! BipedalWalker as the MCTSPO paper ran it: gym's walker (v2, normal terrain) with
//! TERRAIN_LENGTH 30, a sparse reward and a reset re-seeded with 0 every episode
//! (docs/tasks.md §4), on Box2D 2.4.1.
//!
//! - Reset builds a new `b2World` (the authors reused one, which made their resets differ
//!   from each other), draws terrain -> clouds -> push from gym 0.10.11's seeding
//!   ([`seeding`]), creates the terrain edges, the hull (pushed by `(F, 0)` for one step),
//!   the legs and the four motorised hip/knee joints, then takes one zero-action step
//!   whose observation is the first one.
//! - Step: the action is clipped to [-1, 1]; joint k gets motor speed
//!   `SPEED_k * sign(a_k)` and torque limit `80 |a_k|`; one `Step(1/50, 240, 60)` (gym
//!   asks for 180 velocity iterations; see below); ten
//!   lidar rays report the closest terrain hit (gym v3's callback; with this terrain the
//!   v2 "first reported" hit is the same fixture); the 24-value observation.
//! - Reward `(-sum_k |a_k| / 10 + 100 [x > goal]) / 100` with the clipped action, goal
//!   `x > (TERRAIN_LENGTH - 10) * 14/30` (9.333 m); done on hull contact, `x < 0` or the
//!   goal; no fall penalty. The horizon (100) belongs to the rollout.
//! - Joint limits, Box2D 2.3's way. 2.3 switched a revolute limit on only once the
//!   joint angle had reached it at the start of a step (then held it and pulled it back
//!   to within the angular slop); 2.4 keeps the limit always on with a speculative term
//!   that stops the joint exactly at the limit. The difference shows when a knee
//!   reaches its limit (the zero-action rollout's step 15: 2.4 stops it 0.03 rad early).
//!   Each step therefore enables a joint's limit only when its angle is at or beyond
//!   one of its limits, which is 2.3's rule; a change of state zeroes the limit
//!   impulses, as 2.3's did (2.4's `EnableLimit` also wakes the two bodies, which
//!   2.3's state change did not; the walker is awake while its joints move anyway).
//! - 2.3 solved a joint's point and limit constraints as one 3x3 block, 2.4 in
//!   sequence, which converges more slowly: with gym's 180 velocity iterations the
//!   impact when the knees lock (zero-action rollout, step 16) differs from 2.3 by 0.13
//!   in the observation, with 240 by 0.07, with 300 by 0.03, and the first steps after
//!   the reset get closer too. The port uses 240 (`VELOCITY_ITERATIONS`), inside the
//!   golden envelope of 0.1 at about 1.25x gym's step cost (300 costs about 1.5x);
//!   [`WalkerOptions::velocity_iterations`] sets any other count (180: gym's).
//! - Box2D 2.4 wakes bodies on `SetMotorSpeed`/`SetMaxMotorTorque` only when the value
//!   changes, 2.3 on every call (which wakes a sleeping body and leaves an awake one
//!   alone). Each step therefore wakes any sleeping hull or leg before setting the
//!   motors, which is exactly what 2.3's calls did (docs/engines.md §2.4).
//! - The hip joints' reference angle is the leg's initial angle (+-0.05): pybox2d's
//!   `revoluteJointDef(bodyA=.., bodyB=..)` sets it to `bodyB.angle - bodyA.angle`, so
//!   the hip angle in the observation and the hip limits are relative to it. (The
//!   golden reset observation shows it: hip angles 0.092 and 0.033, not 0.042 and 0.083.)
//!
//! Numbers cross into Box2D as f32 and come back as f32 widened to f64, with the
//! observation arithmetic done in f64 in gym's order, as Python did.

pub(crate) mod box2d;
pub mod seeding;

use std::time::Instant;

use self::box2d::{
    BodyId, BodyKind, BodyState, Box2dError, Filter, JointId, MassProps, Material, RevoluteDef,
    World,
};
use self::seeding::{RandomState, SeedingError};
use super::registry::{EnvConfig, EnvSpec, Family, ObsBounds, ParamSpec};
use super::{Env, EnvError, Step};

pub(crate) const NAME: &str = "bipedal-walker";
pub(crate) const OBS_DIM: usize = 24;
pub(crate) const ACT_DIM: usize = 4;
pub(crate) const HORIZON: usize = 100;
pub(crate) const DEFAULT_TERRAIN_LENGTH: usize = 30;
pub(crate) const MIN_TERRAIN_LENGTH: usize = 21;
pub(crate) const MAX_TERRAIN_LENGTH: usize = 200;

// gym's constants, as Python computes them (f64; `/` is true division).
pub(crate) const FPS: f64 = 50.0;
/// Box2D units per world unit (gym's `SCALE`).
pub const SCALE: f64 = 30.0;
pub(crate) const MOTORS_TORQUE: f64 = 80.0;
pub(crate) const SPEED_HIP: f64 = 4.0;
pub(crate) const SPEED_KNEE: f64 = 6.0;
pub(crate) const LIDAR_RANGE: f64 = 160.0 / SCALE;
pub(crate) const LIDAR_RAYS: usize = 10;
pub(crate) const INITIAL_RANDOM: f64 = 5.0;
/// The hull polygon in pixels; divided by SCALE for metres.
pub const HULL_POLY: [(f64, f64); 5] =
    [(-30.0, 9.0), (6.0, 9.0), (34.0, 1.0), (34.0, -8.0), (-30.0, -8.0)];
pub(crate) const LEG_DOWN: f64 = -8.0 / SCALE;
/// A leg's width.
pub const LEG_W: f64 = 8.0 / SCALE;
/// A leg's length.
pub const LEG_H: f64 = 34.0 / SCALE;
pub(crate) const VIEWPORT_W: f64 = 600.0;
pub(crate) const VIEWPORT_H: f64 = 400.0;
pub(crate) const TERRAIN_STEP: f64 = 14.0 / SCALE;
/// The terrain's base height.
pub const TERRAIN_HEIGHT: f64 = VIEWPORT_H / SCALE / 4.0;
pub(crate) const TERRAIN_GRASS: usize = 10;
pub(crate) const TERRAIN_STARTPAD: usize = 20;
pub(crate) const FRICTION: f64 = 2.5;
/// `init_x`, `init_y`: where the hull starts.
pub(crate) const INIT_X: f64 = TERRAIN_STEP * TERRAIN_STARTPAD as f64 / 2.0;
pub(crate) const INIT_Y: f64 = TERRAIN_HEIGHT + 2.0 * LEG_H;
/// Box2D velocity iterations gym asks for (6·30).
pub const GYM_VELOCITY_ITERATIONS: i32 = 180;
/// The velocity iterations this port uses by default (8·30; see the module docs:
/// Box2D 2.4 solves a revolute joint's limit and point constraints one after the other
/// where 2.3 solved them as one 3x3 block, and needs more sweeps to reach 2.3's impulses).
pub(crate) const VELOCITY_ITERATIONS: i32 = 240;
/// Box2D position iterations, gym's 2·30.
pub(crate) const POSITION_ITERATIONS: i32 = 60;
/// The authors' reset seed (SeedEnv(reset_seed=0)).
pub(crate) const RESET_SEED: u64 = 0;

/// Terrain fixtures are category 1 (what the lidar sees); the walker's are 0x20 and
/// collide with category 1 only.
const TERRAIN_CATEGORY: u16 = 0x0001;
const LIMITS: [(f32, f32); 4] = [(-0.8, 1.1), (-1.6, -0.1), (-0.8, 1.1), (-1.6, -0.1)];
const WALKER_FILTER: Filter = Filter { category: 0x0020, mask: 0x0001 };

/// The goal: hull x beyond this many metres.
pub(crate) fn goal_x(terrain_length: usize) -> f64 {
    (terrain_length - TERRAIN_GRASS) as f64 * TERRAIN_STEP
}

const PARAMS: &[ParamSpec] = &[ParamSpec {
    name: "terrain_length",
    default: DEFAULT_TERRAIN_LENGTH as f64,
    min: MIN_TERRAIN_LENGTH as f64,
    max: MAX_TERRAIN_LENGTH as f64,
    integer: true,
    help: "terrain points (goal at (terrain_length - 10) * 14/30 m; paper 30, also 25; gym 200)",
}];

pub(crate) static SPEC: EnvSpec = EnvSpec {
    name: NAME,
    obs_dim: OBS_DIM,
    act_dim: ACT_DIM,
    horizon: HORIZON,
    family: Family::Classic,
    params: PARAMS,
    accepts_model: false,
    // `100 [x > goal] / 100` in the reward.
    goal_bonus: Some(1.0),
    // gym's walker states no bound (its speeds and angles are not clamped).
    obs_bounds: ObsBounds::Symmetric(f64::INFINITY),
    behaviour: &["hull_x", "hull_y"],
    build: build_boxed,
};

fn build_boxed(config: &EnvConfig) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(BipedalWalker::from_config(config)?))
}

/// One random draw of the reset, as the JSON golden file lists them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Draw {
    /// `np_random.randint(low, high)`.
    RandInt {
        /// The lower bound.
        low: i64,
        /// The upper bound (exclusive).
        high: i64,
        /// The value drawn.
        value: i64,
    },
    /// `np_random.uniform(low, high)`.
    Uniform {
        /// The lower bound.
        low: f64,
        /// The upper bound (exclusive).
        high: f64,
        /// The value drawn.
        value: f64,
    },
}

/// Everything random about a reset: the terrain, the draws made, and the push.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ResetPlan {
    /// The terrain's x coordinates.
    pub terrain_x: Vec<f64>,
    /// The terrain's y coordinates.
    pub terrain_y: Vec<f64>,
    /// Every draw in order: terrain, clouds, push.
    pub draws: Vec<Draw>,
    /// The drawn horizontal push on the hull (newtons).
    pub push: f64,
}

struct Recorder<'a> {
    rng: RandomState,
    draws: &'a mut Vec<Draw>,
}

impl Recorder<'_> {
    fn uniform(&mut self, low: f64, high: f64) -> Result<f64, SeedingError> {
        let value = self.rng.uniform(low, high)?;
        self.draws.push(Draw::Uniform { low, high, value });
        Ok(value)
    }
    fn randint(&mut self, low: i64, high: i64) -> Result<i64, SeedingError> {
        let value = self.rng.randint(low, high)?;
        self.draws.push(Draw::RandInt { low, high, value });
        Ok(value)
    }
}

/// numpy's sign: -1, 0 or +1 (0 for either zero).
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl ResetPlan {
    /// gym's `_generate_terrain(hardcore=False)`, `_generate_clouds()` and the push draw,
    /// from `np_random(seed)`, into `self` (reusing its buffers).
    pub fn generate(&mut self, seed: u64, terrain_length: usize) -> Result<(), SeedingError> {
        self.terrain_x.clear();
        self.terrain_y.clear();
        self.draws.clear();
        let mut r = Recorder { rng: RandomState::from_gym_seed(seed), draws: &mut self.draws };

        // Terrain: a GRASS random walk; a "oneshot" point after each counter expiry.
        let grass = true; // the normal walker never leaves GRASS
        let mut velocity = 0.0f64;
        let mut y = TERRAIN_HEIGHT;
        let mut counter = TERRAIN_STARTPAD as i64;
        let mut oneshot = false;
        for i in 0..terrain_length {
            self.terrain_x.push(i as f64 * TERRAIN_STEP);
            if grass && !oneshot {
                velocity = 0.8 * velocity + 0.01 * sign(TERRAIN_HEIGHT - y);
                if i > TERRAIN_STARTPAD {
                    velocity += r.uniform(-1.0, 1.0)? / SCALE;
                }
                y += velocity;
            }
            oneshot = false;
            self.terrain_y.push(y);
            counter -= 1;
            if counter == 0 {
                // randint(TERRAIN_GRASS/2, TERRAIN_GRASS): 5.0 truncates to 5.
                counter = r.randint((TERRAIN_GRASS / 2) as i64, TERRAIN_GRASS as i64)?;
                oneshot = true;
            }
        }

        // Clouds: cosmetic, but they consume draws (x, then 5 x (dx, dy)).
        for _ in 0..terrain_length / 20 {
            r.uniform(0.0, terrain_length as f64)?;
            for _ in 0..5 {
                r.uniform(0.0, 5.0 * TERRAIN_STEP)?;
                r.uniform(0.0, 5.0 * TERRAIN_STEP)?;
            }
        }

        self.push = r.uniform(-INITIAL_RANDOM, INITIAL_RANDOM)?;
        Ok(())
    }
}

/// How to build a walker: the registry uses seed 0 and the drawn push; tests may inject
/// another push (docs/engines.md §2.6 suggests it) to make situations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkerOptions {
    /// Terrain points.
    pub terrain_length: usize,
    /// The reset's random seed.
    pub seed: u64,
    /// Use this horizontal push (N) instead of the drawn one (the draw is still made).
    pub push_override: Option<f64>,
    /// Box2D velocity iterations per step (`VELOCITY_ITERATIONS`; gym's is
    /// [`GYM_VELOCITY_ITERATIONS`]).
    pub velocity_iterations: i32,
}

impl Default for WalkerOptions {
    fn default() -> Self {
        WalkerOptions {
            terrain_length: DEFAULT_TERRAIN_LENGTH,
            seed: RESET_SEED,
            push_override: None,
            velocity_iterations: VELOCITY_ITERATIONS,
        }
    }
}

/// The walker's bodies: hull, then legs in gym's order
/// [upper(-1), lower(-1), upper(+1), lower(+1)].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The hull.
    Hull,
    /// Leg body `k`, in the order above.
    Leg(usize),
}

struct Bodies {
    world: World,
    hull: BodyId,
    legs: [BodyId; 4],
    /// [hip(-1), knee(-1), hip(+1), knee(+1)]; action k drives joint k.
    joints: [JointId; 4],
}

fn engine(e: Box2dError) -> EnvError {
    EnvError::Engine(e.to_string())
}

/// Half-extents (metres) of the upper and lower leg boxes; gym's boxes.
pub(crate) const UPPER_LEG_HALF: (f64, f64) = (LEG_W / 2.0, LEG_H / 2.0);
pub(crate) const LOWER_LEG_HALF: (f64, f64) = (0.8 * LEG_W / 2.0, LEG_H / 2.0);

fn build_world(plan: &ResetPlan, push: f64) -> Result<Bodies, Box2dError> {
    // pybox2d's b2World(): gravity (0, -10), sleeping allowed.
    let mut world = World::new((0.0, -10.0), true)?;

    let terrain = Filter { category: TERRAIN_CATEGORY, mask: 0xFFFF };
    for i in 0..plan.terrain_x.len().saturating_sub(1) {
        let body = world.create_body(BodyKind::Static, (0.0, 0.0), 0.0)?;
        let p1 = (plan.terrain_x[i] as f32, plan.terrain_y[i] as f32);
        let p2 = (plan.terrain_x[i + 1] as f32, plan.terrain_y[i + 1] as f32);
        world.add_edge(body, p1, p2, FRICTION as f32, terrain)?;
    }

    let hull = world.create_body(BodyKind::Dynamic, (INIT_X as f32, INIT_Y as f32), 0.0)?;
    let mut poly = [(0.0f32, 0.0f32); 5];
    for (p, &(x, y)) in poly.iter_mut().zip(HULL_POLY.iter()) {
        *p = ((x / SCALE) as f32, (y / SCALE) as f32);
    }
    let hull_material =
        Material { density: 5.0, friction: 0.1, restitution: 0.0, filter: WALKER_FILTER };
    world.add_polygon(hull, &poly, hull_material)?;
    world.apply_force_to_center(hull, (push as f32, 0.0), true);

    let leg_material =
        Material { density: 1.0, friction: 0.2, restitution: 0.0, filter: WALKER_FILTER };
    let mut legs = [hull; 4];
    let mut joints = Vec::with_capacity(4);
    for (side, i) in [-1.0f64, 1.0].into_iter().enumerate() {
        let angle = (i * 0.05) as f32;
        let upper_y = INIT_Y - LEG_H / 2.0 - LEG_DOWN;
        let upper = world.create_body(BodyKind::Dynamic, (INIT_X as f32, upper_y as f32), angle)?;
        world.add_box(upper, UPPER_LEG_HALF.0 as f32, UPPER_LEG_HALF.1 as f32, leg_material)?;
        let hip = RevoluteDef {
            anchor_a: (0.0, LEG_DOWN as f32),
            anchor_b: (0.0, (LEG_H / 2.0) as f32),
            // pybox2d's revoluteJointDef(bodyA=.., bodyB=..) sets the reference angle to
            // bodyB.angle - bodyA.angle (the hull starts at angle 0).
            reference_angle: angle,
            enable_motor: true,
            motor_speed: i as f32,
            max_motor_torque: MOTORS_TORQUE as f32,
            enable_limit: true,
            lower: -0.8,
            upper: 1.1,
        };
        joints.push(world.create_revolute(hull, upper, &hip)?);

        let lower_y = INIT_Y - LEG_H * 3.0 / 2.0 - LEG_DOWN;
        let lower = world.create_body(BodyKind::Dynamic, (INIT_X as f32, lower_y as f32), angle)?;
        world.add_box(lower, LOWER_LEG_HALF.0 as f32, LOWER_LEG_HALF.1 as f32, leg_material)?;
        let knee = RevoluteDef {
            anchor_a: (0.0, (-LEG_H / 2.0) as f32),
            anchor_b: (0.0, (LEG_H / 2.0) as f32),
            // Both legs of a side start at the same angle.
            reference_angle: 0.0,
            enable_motor: true,
            motor_speed: 1.0,
            max_motor_torque: MOTORS_TORQUE as f32,
            enable_limit: true,
            lower: -1.6,
            upper: -0.1,
        };
        joints.push(world.create_revolute(upper, lower, &knee)?);
        legs[2 * side] = upper;
        legs[2 * side + 1] = lower;
    }
    let joints = [joints[0], joints[1], joints[2], joints[3]];
    Ok(Bodies { world, hull, legs, joints })
}

/// The paper's BipedalWalker (see the module docs).
pub struct BipedalWalker {
    options: WalkerOptions,
    goal_x: f64,
    plan: ResetPlan,
    bodies: Bodies,
    lidar: [f64; LIDAR_RAYS],
    /// Rays' directions (sin, cos of 1.5 i / 10), computed once.
    rays: [(f64, f64); LIDAR_RAYS],
    resets: u64,
    profiling: bool,
    box2d_seconds: f64,
}

impl BipedalWalker {
    /// The walker of a registry config.
    pub fn from_config(config: &EnvConfig) -> Result<Self, EnvError> {
        let tl = config.param("terrain_length");
        let opts = WalkerOptions { terrain_length: tl as usize, ..WalkerOptions::default() };
        Self::new(opts)
    }

    /// The walker `options` describe.
    pub fn new(options: WalkerOptions) -> Result<Self, EnvError> {
        let tl = options.terrain_length;
        if !(MIN_TERRAIN_LENGTH..=MAX_TERRAIN_LENGTH).contains(&tl) {
            return Err(EnvError::ParamOutOfRange {
                env: NAME.to_string(),
                key: "terrain_length".to_string(),
                value: tl as f64,
                expected: format!("a whole number in [{MIN_TERRAIN_LENGTH}, {MAX_TERRAIN_LENGTH}]"),
            });
        }
        if let Some(f) = options.push_override
            && !(f.is_finite() && f.abs() <= 1e6)
        {
            return Err(EnvError::ParamOutOfRange {
                env: NAME.to_string(),
                key: "push".to_string(),
                value: f,
                expected: "a force within [-1e6, 1e6] N".to_string(),
            });
        }
        if !(1..=10_000).contains(&options.velocity_iterations) {
            return Err(EnvError::ParamOutOfRange {
                env: NAME.to_string(),
                key: "velocity_iterations".to_string(),
                value: f64::from(options.velocity_iterations),
                expected: "a whole number in [1, 10000]".to_string(),
            });
        }
        let mut plan = ResetPlan::default();
        plan.generate(options.seed, tl).map_err(|e| EnvError::Engine(e.to_string()))?;
        let push = options.push_override.unwrap_or(plan.push);
        let bodies = build_world(&plan, push).map_err(engine)?;
        let mut rays = [(0.0, 0.0); LIDAR_RAYS];
        for (i, r) in rays.iter_mut().enumerate() {
            let a = 1.5 * i as f64 / 10.0;
            *r = (a.sin(), a.cos());
        }
        let mut env = BipedalWalker {
            options,
            goal_x: goal_x(tl),
            plan,
            bodies,
            lidar: [1.0; LIDAR_RAYS],
            rays,
            resets: 0,
            profiling: false,
            box2d_seconds: 0.0,
        };
        let mut obs = [0.0; OBS_DIM];
        env.reset_step(&mut obs);
        Ok(env)
    }

    /// The options it was built with.
    pub fn options(&self) -> &WalkerOptions {
        &self.options
    }

    /// The draws, terrain and push of the last reset.
    pub fn reset_plan(&self) -> &ResetPlan {
        &self.plan
    }

    /// The hull x at which the goal is reached.
    pub fn goal_x(&self) -> f64 {
        self.goal_x
    }

    /// How many times the world has been built (construction included).
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// The position and velocity of `part`.
    pub fn body_state(&self, part: Part) -> BodyState {
        self.bodies.world.state(self.body(part))
    }

    /// The mass properties of `part`.
    pub fn mass(&self, part: Part) -> MassProps {
        self.bodies.world.mass(self.body(part))
    }

    /// gym's `game_over`: the hull touched the ground since the reset.
    pub fn hull_contact(&self) -> bool {
        self.bodies.world.contact(self.bodies.hull).began
    }

    /// gym's `ground_contact` of lower leg `side` (0: the -1 leg, 1: the +1 leg).
    pub fn leg_contact(&self, side: usize) -> bool {
        self.bodies.world.contact(self.bodies.legs[2 * side + 1]).touching
    }

    fn body(&self, part: Part) -> BodyId {
        match part {
            Part::Hull => self.bodies.hull,
            Part::Leg(k) => self.bodies.legs[k],
        }
    }

    /// Time the Box2D world steps and ray casts (for `bench`); off by default.
    pub(crate) fn set_profiling(&mut self, on: bool) {
        self.profiling = on;
    }

    /// Seconds spent inside Box2D's world steps and ray casts while profiling.
    pub(crate) fn box2d_seconds(&self) -> f64 {
        self.box2d_seconds
    }

    fn rebuild(&mut self) {
        // `new` built this exact world (same seed, terrain length and push) successfully,
        // so only an allocation failure inside Box2D could make this fail.
        if let Err(e) = self.plan.generate(self.options.seed, self.options.terrain_length) {
            panic!("walker reset: seeding failed after succeeding before: {e}");
        }
        let push = self.options.push_override.unwrap_or(self.plan.push);
        match build_world(&self.plan, push) {
            Ok(b) => self.bodies = b,
            Err(e) => panic!("walker reset: Box2D failed to rebuild the world: {e}"),
        }
    }

    /// gym's reset ends with one zero-action step; its observation is the reset's.
    fn reset_step(&mut self, obs: &mut [f64]) {
        self.resets += 1;
        self.physics([0.0; ACT_DIM], obs);
    }

    /// One step with an action already clipped to [-1, 1]; writes the observation.
    fn physics(&mut self, a: [f64; ACT_DIM], obs: &mut [f64]) {
        let b = &mut self.bodies;
        // Box2D 2.3 woke both bodies of a joint on every motor setter call (a no-op for
        // an awake body); 2.4 only does so when the value changes. Wake sleepers.
        for body in std::iter::once(b.hull).chain(b.legs) {
            if !b.world.is_awake(body) {
                b.world.set_awake(body, true);
            }
        }
        for (k, &(lo, hi)) in LIMITS.iter().enumerate() {
            let angle = b.world.joint_angle(b.joints[k]);
            b.world.enable_limit(b.joints[k], angle <= lo || angle >= hi);
        }
        for (k, &ak) in a.iter().enumerate() {
            let speed = if k % 2 == 0 { SPEED_HIP } else { SPEED_KNEE };
            let torque = MOTORS_TORQUE * ak.abs().clamp(0.0, 1.0);
            b.world.set_motor(b.joints[k], (speed * sign(ak)) as f32, torque as f32);
        }

        let t0 = self.profiling.then(Instant::now);
        b.world.step((1.0 / FPS) as f32, self.options.velocity_iterations, POSITION_ITERATIONS);
        let hull = b.world.state(b.hull);
        let (px, py) = (f64::from(hull.x), f64::from(hull.y));
        for (l, &(s, c)) in self.lidar.iter_mut().zip(&self.rays) {
            let p2 = ((px + s * LIDAR_RANGE) as f32, (py - c * LIDAR_RANGE) as f32);
            *l = f64::from(b.world.ray_cast_closest((hull.x, hull.y), p2, TERRAIN_CATEGORY));
        }
        if let Some(t0) = t0 {
            self.box2d_seconds += t0.elapsed().as_secs_f64();
        }

        obs[0] = f64::from(hull.angle);
        obs[1] = 2.0 * f64::from(hull.omega) / FPS;
        obs[2] = 0.3 * f64::from(hull.vx) * (VIEWPORT_W / SCALE) / FPS;
        obs[3] = 0.3 * f64::from(hull.vy) * (VIEWPORT_H / SCALE) / FPS;
        for side in 0..2 {
            let (hip, knee) = (b.joints[2 * side], b.joints[2 * side + 1]);
            let o = &mut obs[4 + 5 * side..9 + 5 * side];
            o[0] = f64::from(b.world.joint_angle(hip));
            o[1] = f64::from(b.world.joint_speed(hip)) / SPEED_HIP;
            o[2] = f64::from(b.world.joint_angle(knee)) + 1.0;
            o[3] = f64::from(b.world.joint_speed(knee)) / SPEED_KNEE;
            let touching = b.world.contact(b.legs[2 * side + 1]).touching;
            o[4] = if touching { 1.0 } else { 0.0 };
        }
        obs[14..24].copy_from_slice(&self.lidar);
    }
}

impl Env for BipedalWalker {
    fn view(&self) -> crate::envs::View<'_> {
        crate::envs::View::BipedalWalker(self)
    }
    /// The hull's position (metres).
    fn behaviour(&self, out: &mut Vec<f64>) {
        let hull = self.bodies.world.state(self.bodies.hull);
        out.push(f64::from(hull.x));
        out.push(f64::from(hull.y));
    }

    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    fn reset(&mut self, obs: &mut [f64]) {
        self.rebuild();
        self.reset_step(obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, EnvError> {
        if action.len() != ACT_DIM {
            return Err(EnvError::ActionLength { env: NAME, expected: ACT_DIM, got: action.len() });
        }
        crate::envs::reject_nan_action(NAME, action)?;
        let mut a = [0.0; ACT_DIM];
        for (d, &s) in a.iter_mut().zip(action) {
            // garage's `normalize`: clip to the action box [-1, 1] (+-inf to its bounds).
            *d = s.clamp(-1.0, 1.0);
        }
        self.physics(a, obs);

        let hull = self.bodies.world.state(self.bodies.hull);
        let x = f64::from(hull.x);
        if !obs.iter().all(|v| v.is_finite()) || !x.is_finite() {
            return Err(EnvError::Diverged("Box2D state of bipedal-walker is not finite".into()));
        }
        let penalty: f64 = a.iter().map(|v| v.abs().clamp(0.0, 1.0)).sum();
        let goal = x > self.goal_x;
        let bonus = if goal { HORIZON as f64 } else { 0.0 };
        let reward = (-(penalty / 10.0) + bonus) / HORIZON as f64;
        let done = self.hull_contact() || x < 0.0 || goal;
        Ok(Step { reward, done, goal })
    }
}
