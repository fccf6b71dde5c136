//! The measurements that compare a robot with Bullet's (issue 23). The same quantities are
//! measured on pybullet's Roboschool robots by `tools/bullet-reference/`, which writes them
//! to `tests/data/bullet/`; the tests compare the two without pybullet.
//!
//! Both sides must start from the same states and see the same actions, so:
//! - the reset angles are this project's fixed reset draw, exported by
//!   [`reset_angles`] (the tool reads the CSV the `bullet_probe` example writes);
//! - random actions come from [`ActionStream`], a generator small enough to be written
//!   identically in Python (splitmix64 plus Box-Muller).

use std::sync::Arc;

use super::locomotion::{GOAL_BONUS, Locomotion, Robot};
use super::model::{Model, ObjType};
use crate::envs::{Env, EnvError};

/// Steps recorded in a zero-action drop (the episode's fall does not stop it).
pub const DROP_STEPS: usize = 100;
/// How far the robot is lifted for the joint-response test, so that no part touches the
/// floor during the step (m).
pub(crate) const RESPONSE_LIFT: f64 = 1.0;
/// Episode horizon of the random-action test (the task's).
pub(crate) const HORIZON: usize = 500;
/// x of the target in the drops: out of reach, so a drop ends only by a fall.
const FAR_TARGET_X: f64 = 1000.0;
/// x of the task's target (the 2 m goal).
const TASK_TARGET_X: f64 = 3.0;

/// splitmix64 (Steele, Lea, Flood 2014) driving Box-Muller: standard normal values,
/// clipped to [-1, 1]. Chosen for being reproducible bit for bit in a few lines of Python,
/// not for statistical quality beyond what a random-action baseline needs.
#[derive(Clone, Debug)]
pub struct ActionStream {
    state: u64,
}

impl ActionStream {
    /// The stream seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        ActionStream { state: seed }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1]: never 0, so the logarithm below is finite.
    fn next_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// One standard normal value (Box-Muller's cosine branch; the sine is dropped so each
    /// value costs exactly two draws), clipped to [-1, 1].
    pub fn next_action(&mut self) -> f64 {
        let (u1, u2) = (self.next_unit(), self.next_unit());
        let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        z.clamp(-1.0, 1.0)
    }
}

/// The task on the robot's embedded model, with the target at `target_x`.
fn task(robot: &'static Robot, target_x: f64) -> Result<Locomotion, EnvError> {
    Locomotion::with_model(robot, robot.embedded_model()?, target_x)
}

/// The ordered joints' angles of the fixed reset draw, in action order.
pub fn reset_angles(robot: &'static Robot) -> Result<Vec<(&'static str, f64)>, EnvError> {
    let env = task(robot, TASK_TARGET_X)?;
    let model = env.model();
    robot
        .joints
        .iter()
        .map(|name| {
            let j = model
                .name2id(ObjType::Joint, name)
                .ok_or_else(|| EnvError::Model(format!("no joint `{name}`")))?;
            Ok((*name, env.initial_qpos()[model.jnt_qposadr()[j] as usize]))
        })
        .collect()
}

/// Mass, centre of mass and inertia tensor of one body, in world axes at the model's
/// initial pose (all joints at zero).
#[derive(Clone, Debug)]
pub struct LinkInertia {
    /// The body's name.
    pub body: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass, world axes.
    pub com: [f64; 3],
    /// (xx, yy, zz, xy, xz, yz) about the centre of mass, world axes.
    pub inertia: [f64; 6],
}

/// Every named body but the world, with its inertia expressed in world axes (so that it
/// compares with Bullet's whatever frame either engine chose for the principal axes).
pub fn link_inertias(robot: &'static Robot) -> Result<Vec<LinkInertia>, EnvError> {
    let mut env = task(robot, TASK_TARGET_X)?;
    let model = env.model().clone();
    let qpos0 = model.qpos0().to_vec();
    env.set_state(&qpos0, &vec![0.0; model.nv()])?;
    let d = env.data();
    let mut out = Vec::new();
    for b in 1..model.nbody() {
        let r = &d.ximat()[9 * b..9 * b + 9];
        let p = &model.body_inertia()[3 * b..3 * b + 3];
        // I_world = R diag(p) R^T, R's columns being the principal axes in world axes.
        let mut i = [[0.0; 3]; 3];
        for (row, irow) in i.iter_mut().enumerate() {
            for (col, v) in irow.iter_mut().enumerate() {
                *v = (0..3).map(|k| r[3 * row + k] * p[k] * r[3 * col + k]).sum();
            }
        }
        out.push(LinkInertia {
            body: model.id2name(ObjType::Body, b).unwrap_or("").to_string(),
            mass: model.body_mass()[b],
            com: [d.xipos()[3 * b], d.xipos()[3 * b + 1], d.xipos()[3 * b + 2]],
            inertia: [i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]],
        });
    }
    Ok(out)
}

/// The robot's model with gravity switched off (its MJCF text with the gravity attribute
/// replaced; the attribute must be written as every model here writes it).
fn weightless_model(robot: &'static Robot) -> Result<Arc<Model>, EnvError> {
    const GRAVITY: &str = r#"gravity="0 0 -9.8""#;
    if robot.xml.matches(GRAVITY).count() != 1 {
        return Err(EnvError::Model(format!("{}: expected one `{GRAVITY}`", robot.file)));
    }
    let xml = robot.xml.replace(GRAVITY, r#"gravity="0 0 0""#);
    Ok(Arc::new(Model::from_xml_str(robot.file, &xml)?))
}

/// The joint-response start: every ordered joint at the middle of its range (far from its
/// limits), zero velocity, the robot lifted by [`RESPONSE_LIFT`].
fn response_start(env: &Locomotion) -> Vec<f64> {
    let model = env.model();
    let mut qpos = model.qpos0().to_vec();
    for name in env.robot().joints {
        let j = model.name2id(ObjType::Joint, name).expect("ordered joint");
        let (lo, hi) = model.jnt_range(j);
        qpos[model.jnt_qposadr()[j] as usize] = 0.5 * (lo + hi);
    }
    // The vertical root coordinate: Hopper's and HalfCheetah's `rootz` slide, or the free
    // joint's z (qpos[2]) on the Ant.
    match model.name2id(ObjType::Joint, "rootz") {
        Some(j) => qpos[model.jnt_qposadr()[j] as usize] += RESPONSE_LIFT,
        None => qpos[2] += RESPONSE_LIFT,
    }
    qpos
}

/// For each ordered joint n: the joint's velocity after one env step (`FRAME_SKIP` substeps) of
/// action +1 on joint n alone, gravity off, from `response_start`. rad/s, action order.
pub fn joint_response(robot: &'static Robot) -> Result<Vec<(&'static str, f64)>, EnvError> {
    let mut env = Locomotion::with_model(robot, weightless_model(robot)?, FAR_TARGET_X)?;
    let start = response_start(&env);
    let nv = env.model().nv();
    let mut obs = vec![0.0; env.obs_dim()];
    let mut out = Vec::new();
    for (n, name) in robot.joints.iter().enumerate() {
        env.reset(&mut obs);
        env.set_state(&start, &vec![0.0; nv])?;
        let mut act = vec![0.0; robot.act_dim()];
        act[n] = 1.0;
        env.step(&act, &mut obs)?;
        let model = env.model();
        let j = model.name2id(ObjType::Joint, name).expect("ordered joint");
        out.push((*name, env.data().qvel()[model.jnt_dofadr()[j] as usize]));
    }
    Ok(out)
}

/// Where a zero-action drop starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DropStart {
    /// The task's fixed reset (joint angles of [`reset_angles`]).
    Reset,
    /// Every joint at zero.
    Zero,
}

impl DropStart {
    /// The start's name, as the reports print it.
    pub fn name(self) -> &'static str {
        match self {
            DropStart::Reset => "reset",
            DropStart::Zero => "zero",
        }
    }
}

/// A zero-action drop: torso height (centre of mass) and pitch after each of
/// [`DROP_STEPS`] steps, and the first step (1-based) at which the robot is not alive.
#[derive(Clone, Debug)]
pub struct Drop {
    /// Torso height after each step.
    pub z: Vec<f64>,
    /// Torso pitch after each step.
    pub pitch: Vec<f64>,
    /// The first step (1-based) at which the robot is not alive.
    pub first_not_alive: Option<usize>,
}

/// Drops `robot` with zero actions from `start` for [`DROP_STEPS`] steps.
pub fn zero_action_drop(robot: &'static Robot, start: DropStart) -> Result<Drop, EnvError> {
    let mut env = task(robot, FAR_TARGET_X)?;
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(&mut obs);
    if start == DropStart::Zero {
        let qpos0 = env.model().qpos0().to_vec();
        env.set_state(&qpos0, &vec![0.0; env.model().nv()])?;
    }
    let act = vec![0.0; robot.act_dim()];
    let mut drop = Drop { z: Vec::new(), pitch: Vec::new(), first_not_alive: None };
    for t in 1..=DROP_STEPS {
        let step = env.step(&act, &mut obs)?;
        // obs[0] is z relative to the reset's torso z, obs[7] the pitch; neither comes near
        // the observation clip (5) in a drop.
        drop.z.push(obs[0] + env.initial_z());
        drop.pitch.push(obs[7]);
        if step.done && drop.first_not_alive.is_none() {
            drop.first_not_alive = Some(t);
        }
    }
    Ok(drop)
}

/// One random-action episode of the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Episode {
    /// Steps it ran.
    pub length: usize,
    /// Whether it ended on a fall.
    pub fell: bool,
    /// Whether it ended on the goal.
    pub goal: bool,
}

/// Episode k (0-based) draws its actions from `ActionStream::new(k)`, action by action in
/// joint order, step by step, until a fall, the goal or the horizon.
pub fn random_episodes(robot: &'static Robot, episodes: u64) -> Result<Vec<Episode>, EnvError> {
    let mut env = task(robot, TASK_TARGET_X)?;
    let mut obs = vec![0.0; env.obs_dim()];
    let mut act = vec![0.0; robot.act_dim()];
    let mut out = Vec::new();
    for k in 0..episodes {
        let mut stream = ActionStream::new(k);
        env.reset(&mut obs);
        let mut ep = Episode { length: HORIZON, fell: false, goal: false };
        for t in 1..=HORIZON {
            act.iter_mut().for_each(|a| *a = stream.next_action());
            let step = env.step(&act, &mut obs)?;
            if step.done {
                // The goal bonus is the only reward above 1 in magnitude.
                ep.goal = step.reward > 0.5 * GOAL_BONUS;
                ep.fell = !ep.goal;
                ep.length = t;
                break;
            }
        }
        out.push(ep);
    }
    Ok(out)
}
