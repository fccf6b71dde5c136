//! The one locomotion task behind Hopper, HalfCheetah and Ant: Roboschool's observation,
//! the MCTSPO sparse reward (+1000 within the target radius) and fall tests, on MuJoCo
//! physics (docs/design.md §2). A [`Robot`] supplies the per-robot facts; everything else is
//! shared.
//!
//! One env step, in order (Roboschool's `step` with the MCTSPO reward):
//! 1. ctrl = clip(a, -1, 1); the actuator gear is power x power_coef, so the torque is
//!    power x power_coef x clip(a) (the default Ant's ankles: half of it on a unit axis,
//!    which is how Bullet's sqrt-2-long ankle axes respond; docs/robots.md);
//! 2. four physics substeps of 0.004125 s, arranged (mj_step2, 3 x mj_step, mj_step1) so
//!    positions, velocities and contacts afterwards describe the state after the step;
//! 3. the observation, with the foot contacts of the previous step;
//! 4. alive test (HalfCheetah's uses the previous step's contacts), then the foot
//!    contacts are refreshed from the current contacts;
//! 5. reward = min(alive, 0) + 1000 `[goal]` + electricity + joints-at-limit + feet
//!    collision; done on a fall or the goal.

use std::sync::{Arc, OnceLock};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::data::Data;
use super::error::MjError;
use super::model::{Model, ObjType};
use crate::envs::{Env, EnvConfig, EnvError, Step};

/// Physics substeps per env step (Roboschool's frame skip).
pub const FRAME_SKIP: usize = 4;
/// Seed of the fixed reset draw (each ordered joint uniform in [-0.1, 0.1)).
pub(crate) const RESET_SEED: u64 = 0;
/// Half-width of the reset draw of each joint position.
pub(crate) const RESET_NOISE: f64 = 0.1;
/// Reward on the step the body (x, y) comes within the target radius.
pub const GOAL_BONUS: f64 = 1000.0;
pub(crate) const ELECTRICITY_COST: f64 = -2.0;
pub(crate) const STALL_TORQUE_COST: f64 = -0.1;
pub(crate) const JOINTS_AT_LIMIT_COST: f64 = -0.2;
pub(crate) const FOOT_COLLISION_COST: f64 = -1.0;
/// Reward on the step the robot falls.
pub(crate) const FALL_PENALTY: f64 = -1.0;
/// |relative position| above which a joint counts as at its limit.
pub(crate) const AT_LIMIT: f64 = 0.99;
/// Observation clip.
pub(crate) const OBS_CLIP: f64 = 5.0;
/// Scale of the relative joint speed (Roboschool, revolute joints).
pub(crate) const SPEED_SCALE: f64 = 0.1;

/// The robot is alive while all of these hold (Roboschool's alive_bonus).
#[derive(Clone, Copy, Debug)]
pub(crate) struct AliveRule {
    /// Torso z must stay above this.
    pub(crate) min_z: Option<f64>,
    /// |pitch| must stay below this.
    pub(crate) max_abs_pitch: Option<f64>,
    /// Indices into the foot list that must not touch the floor (previous step's contacts).
    pub(crate) no_floor_contact: &'static [usize],
}

/// Per-robot facts; the task is the same for all.
pub struct Robot {
    /// The registry name.
    pub name: &'static str,
    /// The embedded MJCF's file name and text.
    pub(crate) file: &'static str,
    /// The MJCF text.
    pub xml: &'static str,
    pub(crate) torso: &'static str,
    /// Roboschool's ordered joints: action n drives `joints[n]` (through actuator n).
    pub joints: &'static [&'static str],
    /// Bodies whose contacts are tracked, in Roboschool's foot_list order.
    pub feet: &'static [&'static str],
    /// Roboschool's `power`: the torque scale of every joint.
    pub power: f64,
    /// Per-joint torque scale, in `joints` order.
    pub power_coef: &'static [f64],
    pub(crate) alive: AliveRule,
    /// The embedded model, compiled once per process.
    pub(crate) cache: OnceLock<Result<Arc<Model>, MjError>>,
}

impl Robot {
    /// Observation length: 8 + 2 per joint + 1 per foot.
    pub fn obs_dim(&self) -> usize {
        8 + 2 * self.joints.len() + self.feet.len()
    }
    /// Action length: one per joint.
    pub fn act_dim(&self) -> usize {
        self.joints.len()
    }
    /// The embedded model (compiled on first use, then shared).
    pub fn embedded_model(&self) -> Result<Arc<Model>, MjError> {
        self.cache.get_or_init(|| Model::from_xml_str(self.file, self.xml).map(Arc::new)).clone()
    }
}

#[derive(Clone, Copy, Debug)]
struct JointIx {
    qpos: usize,
    dof: usize,
    limited: bool,
    mid: f64,
    half_range: f64,
}

/// The task on one MuJoCo state. Built once per worker; `step` allocates nothing.
pub struct Locomotion {
    robot: &'static Robot,
    data: Data,
    torso: usize,
    joints: Vec<JointIx>,
    /// For each geom, the index of the foot body it belongs to, or -1.
    geom_foot: Vec<i32>,
    floor: usize,
    target: [f64; 2],
    radius: f64,
    init_qpos: Vec<f64>,
    initial_z: f64,
    /// The contacts the next observation shows (set at the end of each step).
    feet_contact: Vec<f64>,
    // Per-step scratch (kept to avoid allocation).
    /// The clipped action of the current step.
    act: Vec<f64>,
    touch_floor: Vec<bool>,
    touch_other: Vec<bool>,
    /// An error from `reset` (which cannot return one), reported by the next `step`.
    pending: Option<EnvError>,
}

fn model_err(robot: &Robot, model: &Model, what: String) -> EnvError {
    EnvError::Model(format!("{} model {} {what}", robot.name, model.source()))
}

impl Locomotion {
    /// Builds the task for `robot`: the embedded model, or `config.model` if set, with the
    /// target at x = `target_x`.
    pub(crate) fn new(robot: &'static Robot, config: &EnvConfig) -> Result<Self, EnvError> {
        let model = match &config.model {
            Some(path) => Arc::new(Model::from_file(path)?),
            None => robot.embedded_model()?,
        };
        Self::with_model(robot, model, config.param("target_x"))
    }

    /// Builds the task on a loaded model. The model must name the robot's torso, ordered
    /// joints (actuator n on joint n), feet, a geom `floor` and a site `target` (whose y
    /// and size, the goal radius, are used; x is `target_x`).
    pub(crate) fn with_model(
        robot: &'static Robot,
        model: Arc<Model>,
        target_x: f64,
    ) -> Result<Self, EnvError> {
        let find = |kind: ObjType, name: &str, what: &str| {
            model
                .name2id(kind, name)
                .ok_or_else(|| model_err(robot, &model, format!("has no {what} named `{name}`")))
        };
        let torso = find(ObjType::Body, robot.torso, "body")?;
        let floor = find(ObjType::Geom, "floor", "geom")?;
        let site = find(ObjType::Site, "target", "site")?;
        if model.nu() != robot.act_dim() {
            return Err(model_err(
                robot,
                &model,
                format!("has {} actuators, expected {}", model.nu(), robot.act_dim()),
            ));
        }
        let mut joints = Vec::with_capacity(robot.joints.len());
        for (n, name) in robot.joints.iter().enumerate() {
            let j = find(ObjType::Joint, name, "joint")?;
            if model.actuator_joint(n) != Some(j) {
                return Err(model_err(
                    robot,
                    &model,
                    format!("actuator {n} does not drive joint `{name}`"),
                ));
            }
            let (lo, hi) = model.jnt_range(j);
            joints.push(JointIx {
                qpos: model.jnt_qposadr()[j] as usize,
                dof: model.jnt_dofadr()[j] as usize,
                limited: model.jnt_limited(j) && hi > lo,
                mid: 0.5 * (lo + hi),
                half_range: 0.5 * (hi - lo),
            });
        }
        let mut geom_foot = vec![-1; model.ngeom()];
        for (k, foot) in robot.feet.iter().enumerate() {
            let b = find(ObjType::Body, foot, "body")?;
            for (g, &gb) in model.geom_bodyid().iter().enumerate() {
                if gb as usize == b {
                    geom_foot[g] = k as i32;
                }
            }
        }
        let site_body = model.site_bodyid(site);
        let sp = model.site_pos(site);
        if site_body != 0 {
            return Err(model_err(
                robot,
                &model,
                "has its `target` site outside the worldbody".into(),
            ));
        }
        let radius = model.site_size(site)[0];

        // The fixed reset: qpos0 with each ordered joint drawn uniform in [-0.1, 0.1), in
        // ordered-joint order, from a fixed seed; zero velocity.
        let mut rng = ChaCha8Rng::seed_from_u64(RESET_SEED);
        let mut init_qpos = model.qpos0().to_vec();
        for j in &joints {
            init_qpos[j.qpos] = rng.random_range(-RESET_NOISE..RESET_NOISE);
        }

        let data = Data::new(model)?;
        let nf = robot.feet.len();
        let mut env = Locomotion {
            robot,
            data,
            torso,
            joints,
            geom_foot,
            floor,
            target: [target_x, sp[1]],
            radius,
            init_qpos,
            initial_z: 0.0,
            feet_contact: vec![0.0; nf],
            act: vec![0.0; robot.act_dim()],
            touch_floor: vec![false; nf],
            touch_other: vec![false; nf],
            pending: None,
        };
        env.restart()?;
        Ok(env)
    }

    /// The robot this task runs.
    pub fn robot(&self) -> &'static Robot {
        self.robot
    }
    /// The compiled model.
    pub fn model(&self) -> &Arc<Model> {
        self.data.model()
    }
    /// The physics state (read it after a step: it describes the state after the step).
    pub fn data(&self) -> &Data {
        &self.data
    }
    /// The qpos every reset restores.
    pub fn initial_qpos(&self) -> &[f64] {
        &self.init_qpos
    }
    /// The torso's body index (what the renderer's camera follows).
    pub fn torso_body(&self) -> usize {
        self.torso
    }
    /// Target (x, y) and radius.
    pub fn target(&self) -> ([f64; 2], f64) {
        (self.target, self.radius)
    }
    /// Torso z at the last reset (the observation's z is relative to it).
    pub fn initial_z(&self) -> f64 {
        self.initial_z
    }
    /// The foot contacts the next observation will show.
    pub fn feet_contact(&self) -> &[f64] {
        &self.feet_contact
    }

    /// Puts the robot into another state (tests, studies). Keeps the episode's initial z
    /// and the pending foot contacts; the next `step` starts from this state.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), EnvError> {
        if qpos.len() != self.model().nq() || qvel.len() != self.model().nv() {
            return Err(EnvError::Engine(format!(
                "set_state: got qpos/qvel of {}/{} values, the model has nq={} nv={}",
                qpos.len(),
                qvel.len(),
                self.model().nq(),
                self.model().nv()
            )));
        }
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.qvel_mut().copy_from_slice(qvel);
        let report = self.data.step1()?;
        if report.is_clean() {
            Ok(())
        } else if report.nan_reset() {
            Err(EnvError::Diverged(report.describe()))
        } else {
            Err(engine_err(report.describe()))
        }
    }

    fn restart(&mut self) -> Result<(), MjError> {
        self.data.reset()?;
        self.data.qpos_mut().copy_from_slice(&self.init_qpos);
        self.data.step1()?;
        self.initial_z = self.data.xipos()[3 * self.torso + 2];
        self.feet_contact.fill(0.0);
        Ok(())
    }

    /// Torso (roll, pitch, yaw), ZYX, from the body frame's quaternion (Roboschool's
    /// formulas).
    fn rpy(&self) -> (f64, f64, f64) {
        let q = &self.data.xquat()[4 * self.torso..4 * self.torso + 4];
        let (qw, qx, qy, qz) = (q[0], q[1], q[2], q[3]);
        let n2 = qw * qw + qx * qx + qy * qy + qz * qz;
        let roll = (2.0 * (qy * qz + qx * qw)).atan2(-qx * qx - qy * qy + qz * qz + qw * qw);
        let pitch = (-2.0 * (qx * qz - qy * qw) / n2).clamp(-1.0, 1.0).asin();
        let yaw = (2.0 * (qx * qy + qz * qw)).atan2(qx * qx - qy * qy - qz * qz + qw * qw);
        (roll, pitch, yaw)
    }

    /// The body's position on the ground: the mean of its bodies' centres of mass (the
    /// point the goal distance is measured from).
    fn body_xy(&self) -> (f64, f64) {
        let xipos = self.data.xipos();
        let nb = self.model().nbody();
        let (mut sx, mut sy) = (0.0, 0.0);
        for b in 1..nb {
            sx += xipos[3 * b];
            sy += xipos[3 * b + 1];
        }
        let inv = 1.0 / (nb - 1) as f64;
        (sx * inv, sy * inv)
    }

    /// Writes the observation (with the stored, previous foot contacts) and returns
    /// (torso z, pitch, body x, body y, joints at limit, sum |a*omega|, sum a^2) for the
    /// reward; `ctrl` is the clipped action (empty at reset).
    fn observe(&self, obs: &mut [f64], ctrl: &[f64]) -> Observed {
        let d = &self.data;
        let xipos = d.xipos();
        let (bx, by) = self.body_xy();
        let z = xipos[3 * self.torso + 2];
        let (roll, pitch, yaw) = self.rpy();
        let angle = (self.target[1] - by).atan2(self.target[0] - bx) - yaw;
        let v = d.body_com_velocity(self.torso);
        let (c, s) = (yaw.cos(), yaw.sin());
        let (vx, vy, vz) = (c * v[3] + s * v[4], -s * v[3] + c * v[4], v[5]);
        let more = [
            z - self.initial_z,
            angle.sin(),
            angle.cos(),
            0.3 * vx,
            0.3 * vy,
            0.3 * vz,
            roll,
            pitch,
        ];
        obs[..8].copy_from_slice(&more);
        let (qpos, qvel) = (d.qpos(), d.qvel());
        let mut at_limit = 0usize;
        let (mut sum_aw, mut sum_a2) = (0.0, 0.0);
        for (n, j) in self.joints.iter().enumerate() {
            let rel = if j.limited { (qpos[j.qpos] - j.mid) / j.half_range } else { qpos[j.qpos] };
            let speed = SPEED_SCALE * qvel[j.dof];
            obs[8 + 2 * n] = rel;
            obs[9 + 2 * n] = speed;
            if rel.abs() > AT_LIMIT {
                at_limit += 1;
            }
            if let Some(&a) = ctrl.get(n) {
                sum_aw += (a * speed).abs();
                sum_a2 += a * a;
            }
        }
        let base = 8 + 2 * self.joints.len();
        obs[base..base + self.feet_contact.len()].copy_from_slice(&self.feet_contact);
        let mut finite = true;
        for o in obs.iter_mut() {
            finite &= o.is_finite();
            *o = o.clamp(-OBS_CLIP, OBS_CLIP);
        }
        Observed { z, pitch, bx, by, at_limit, sum_aw, sum_a2, finite }
    }

    /// Refreshes touch_floor / touch_other from the current contacts.
    fn scan_contacts(&mut self) {
        self.touch_floor.fill(false);
        self.touch_other.fill(false);
        for c in self.data.contacts() {
            if !c.active {
                continue;
            }
            for (g, other) in [(c.geom1, c.geom2), (c.geom2, c.geom1)] {
                let k = self.geom_foot[g];
                if k >= 0 {
                    if other == self.floor {
                        self.touch_floor[k as usize] = true;
                    } else {
                        self.touch_other[k as usize] = true;
                    }
                }
            }
        }
    }

    fn alive(&self, z: f64, pitch: f64) -> bool {
        let rule = &self.robot.alive;
        rule.min_z.is_none_or(|m| z > m)
            && rule.max_abs_pitch.is_none_or(|m| pitch.abs() < m)
            && rule.no_floor_contact.iter().all(|&k| self.feet_contact[k] == 0.0)
    }
}

struct Observed {
    z: f64,
    pitch: f64,
    bx: f64,
    by: f64,
    at_limit: usize,
    sum_aw: f64,
    sum_a2: f64,
    finite: bool,
}

/// A warning other than the NaN reset (a full contact buffer, say): the state may be
/// wrong from here on, so the episode ends, but the run goes on.
fn engine_err(report_desc: String) -> EnvError {
    EnvError::Warning(format!("MuJoCo warning during the step: {report_desc}"))
}

impl Env for Locomotion {
    fn view(&self) -> crate::envs::View<'_> {
        crate::envs::View::Locomotion(self)
    }
    /// The physics (`Data::write_state`: all of `mjData`), the foot contacts the next
    /// observation shows and the reset's torso height. A task whose reset failed is
    /// replayed instead, so the error comes back as it would.
    fn save_state(&self, out: &mut Vec<u8>) -> bool {
        if self.pending.is_some() {
            return false;
        }
        self.data.write_state(out);
        crate::envs::push_floats(out, &self.feet_contact);
        crate::envs::push_floats(out, &[self.initial_z]);
        true
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), EnvError> {
        let physics = self.data.state_len();
        let nf = self.feet_contact.len();
        let expected = physics + 8 * (nf + 1);
        if bytes.len() != expected {
            return Err(crate::envs::state_length(self.robot.name, bytes.len(), expected));
        }
        let floats = |i: usize| {
            let at = physics + 8 * i;
            f64::from_le_bytes(bytes[at..at + 8].try_into().expect("8"))
        };
        self.data.read_state(&bytes[..physics])?;
        for (k, c) in self.feet_contact.iter_mut().enumerate() {
            *c = floats(k);
        }
        self.initial_z = floats(nf);
        self.pending = None;
        Ok(())
    }
    /// The body's (x, y) on the ground, as the goal measures it.
    fn behaviour(&self, out: &mut Vec<f64>) {
        let (x, y) = self.body_xy();
        out.push(x);
        out.push(y);
    }

    fn obs_dim(&self) -> usize {
        self.robot.obs_dim()
    }

    fn act_dim(&self) -> usize {
        self.robot.act_dim()
    }

    fn fall_penalty(&self) -> f64 {
        FALL_PENALTY
    }

    fn reset(&mut self, obs: &mut [f64]) {
        self.pending = self.restart().err().map(EnvError::from);
        self.observe(obs, &[]);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, EnvError> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        let na = self.act_dim();
        if action.len() != na || obs.len() != self.obs_dim() {
            return Err(EnvError::Engine(format!(
                "{}: step got {} actions and an observation buffer of {}, expected {na} and {}",
                self.robot.name,
                action.len(),
                obs.len(),
                self.obs_dim()
            )));
        }
        crate::envs::reject_nan_action(self.robot.name, action)?;
        for (n, a) in action.iter().enumerate() {
            // Roboschool's `np.clip(a, -1, +1)`: +-inf acts as the bound.
            self.act[n] = a.clamp(-1.0, 1.0);
        }
        self.data.ctrl_mut().copy_from_slice(&self.act);
        let report = self.data.step_split(FRAME_SKIP)?;
        if !report.is_clean() {
            return Err(if report.nan_reset() {
                EnvError::Diverged(report.describe())
            } else {
                engine_err(report.describe())
            });
        }
        let o = self.observe(obs, &self.act);
        if !o.finite {
            return Err(EnvError::Diverged(format!(
                "non-finite observation after a step of {}",
                self.robot.name
            )));
        }
        let alive = self.alive(o.z, o.pitch);
        self.scan_contacts();
        let mut collisions = 0usize;
        for k in 0..self.feet_contact.len() {
            self.feet_contact[k] = if self.touch_floor[k] { 1.0 } else { 0.0 };
            if self.touch_other[k] {
                collisions += 1;
            }
        }
        let dist = (self.target[0] - o.bx).hypot(self.target[1] - o.by);
        let goal = dist < self.radius;
        let n = na as f64;
        let electricity = ELECTRICITY_COST * o.sum_aw / n + STALL_TORQUE_COST * o.sum_a2 / n;
        let reward = if alive { 0.0 } else { FALL_PENALTY }
            + if goal { GOAL_BONUS } else { 0.0 }
            + electricity
            + JOINTS_AT_LIMIT_COST * o.at_limit as f64
            + FOOT_COLLISION_COST * collisions as f64;
        Ok(Step { reward, done: !alive || goal, goal })
    }
}
