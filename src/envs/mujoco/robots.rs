//! The three robots of the paper's MuJoCo tasks and their registry entries. Each is the
//! same [`Locomotion`] task with its own facts (environments.md §4.2, design.md §2).

use std::sync::OnceLock;

use super::locomotion::{AliveRule, GOAL_BONUS, Locomotion, Robot};
use crate::envs::{Env, EnvConfig, EnvError, EnvSpec, Family, ParamSpec};

pub static HOPPER: Robot = Robot {
    name: "hopper",
    file: "hopper.xml",
    xml: include_str!("../../../models/hopper.xml"),
    torso: "torso",
    joints: &["thigh_joint", "leg_joint", "foot_joint"],
    feet: &["foot"],
    power: 0.75,
    power_coef: &[100.0, 100.0, 100.0],
    alive: AliveRule { min_z: Some(0.8), max_abs_pitch: Some(1.0), no_floor_contact: &[] },
    cache: OnceLock::new(),
};

pub static HALF_CHEETAH: Robot = Robot {
    name: "half-cheetah",
    file: "half_cheetah.xml",
    xml: include_str!("../../../models/half_cheetah.xml"),
    torso: "torso",
    joints: &["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"],
    feet: &["ffoot", "fshin", "fthigh", "bfoot", "bshin", "bthigh"],
    power: 0.90,
    power_coef: &[120.0, 90.0, 60.0, 140.0, 60.0, 30.0],
    // Alive while |pitch| < 1 and none of fshin, fthigh, bshin, bthigh touches the floor.
    alive: AliveRule { min_z: None, max_abs_pitch: Some(1.0), no_floor_contact: &[1, 2, 4, 5] },
    cache: OnceLock::new(),
};

pub static ANT: Robot = Robot {
    name: "ant",
    file: "ant.xml",
    xml: include_str!("../../../models/ant.xml"),
    torso: "torso",
    joints: &["hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4"],
    feet: &["front_left_foot", "front_right_foot", "left_back_foot", "right_back_foot"],
    power: 2.5,
    power_coef: &[100.0; 8],
    alive: AliveRule { min_z: Some(0.26), max_abs_pitch: None, no_floor_contact: &[] },
    cache: OnceLock::new(),
};

/// Every robot, in registry order.
pub static ROBOTS: [&Robot; 3] = [&HOPPER, &HALF_CHEETAH, &ANT];

/// The robot behind a registry name.
pub fn robot(name: &str) -> Option<&'static Robot> {
    ROBOTS.iter().copied().find(|r| r.name == name)
}

const PARAMS: &[ParamSpec] = &[ParamSpec {
    name: "target_x",
    default: 3.0,
    min: -1000.0,
    max: 1000.0,
    integer: false,
    help: "x of the goal (radius 1 m, the model's `target` site); 3 is the paper's 2 m goal",
}];

fn build(robot: &'static Robot, config: &EnvConfig) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(Locomotion::new(robot, config)?))
}

pub static HOPPER_SPEC: EnvSpec = EnvSpec {
    name: "hopper",
    obs_dim: 15,
    act_dim: 3,
    horizon: 500,
    family: Family::Mujoco,
    params: PARAMS,
    accepts_model: true,
    goal_bonus: Some(GOAL_BONUS),
    build: |c| build(&HOPPER, c),
};

pub static HALF_CHEETAH_SPEC: EnvSpec = EnvSpec {
    name: "half-cheetah",
    obs_dim: 26,
    act_dim: 6,
    horizon: 500,
    family: Family::Mujoco,
    params: PARAMS,
    accepts_model: true,
    goal_bonus: Some(GOAL_BONUS),
    build: |c| build(&HALF_CHEETAH, c),
};

pub static ANT_SPEC: EnvSpec = EnvSpec {
    name: "ant",
    obs_dim: 28,
    act_dim: 8,
    horizon: 500,
    family: Family::Mujoco,
    params: PARAMS,
    accepts_model: true,
    goal_bonus: Some(GOAL_BONUS),
    build: |c| build(&ANT, c),
};

/// Builds the concrete task for a MuJoCo registry entry (the benchmark and tests need
/// more than the `Env` trait shows).
pub fn locomotion(config: &EnvConfig) -> Result<Locomotion, EnvError> {
    let r = robot(config.name()).ok_or_else(|| EnvError::UnknownEnv {
        name: config.name().to_string(),
        known: ROBOTS.iter().map(|r| r.name).collect::<Vec<_>>().join(", "),
    })?;
    Locomotion::new(r, config)
}
