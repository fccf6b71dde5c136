//! The three robots of the paper's MuJoCo tasks and their registry entries. Each is the
//! same [`Locomotion`] task with its own facts: joints, feet, torques and fall rule.
//!
//! Every robot comes with two bodies, embedded from `models/`:
//! - the default (`hopper`, `half-cheetah`, `ant`): Roboschool's robots as Bullet's MJCF
//!   importer built them (`models/*.xml`);
//! - the `-gym` variant: gym's MuJoCo-native bodies (`models/gym/*.xml`).
//!
//! Both share everything else, so a `-gym` task differs from its default only in the
//! MJCF it loads.

use std::sync::OnceLock;

use super::locomotion::{AliveRule, GOAL_BONUS, Locomotion, Robot};
use crate::envs::{Env, EnvConfig, EnvError, EnvSpec, Family, ObsBounds, ParamSpec};

const fn hopper(name: &'static str, file: &'static str, xml: &'static str) -> Robot {
    Robot {
        name,
        file,
        xml,
        torso: "torso",
        joints: &["thigh_joint", "leg_joint", "foot_joint"],
        feet: &["foot"],
        power: 0.75,
        power_coef: &[100.0, 100.0, 100.0],
        alive: AliveRule { min_z: Some(0.8), max_abs_pitch: Some(1.0), no_floor_contact: &[] },
        cache: OnceLock::new(),
    }
}

const fn half_cheetah(name: &'static str, file: &'static str, xml: &'static str) -> Robot {
    Robot {
        name,
        file,
        xml,
        torso: "torso",
        joints: &["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"],
        feet: &["ffoot", "fshin", "fthigh", "bfoot", "bshin", "bthigh"],
        power: 0.90,
        power_coef: &[120.0, 90.0, 60.0, 140.0, 60.0, 30.0],
        // Alive while |pitch| < 1 and none of fshin, fthigh, bshin, bthigh touches the floor.
        alive: AliveRule { min_z: None, max_abs_pitch: Some(1.0), no_floor_contact: &[1, 2, 4, 5] },
        cache: OnceLock::new(),
    }
}

const fn ant(name: &'static str, file: &'static str, xml: &'static str) -> Robot {
    Robot {
        name,
        file,
        xml,
        torso: "torso",
        joints: &["hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4"],
        feet: &["front_left_foot", "front_right_foot", "left_back_foot", "right_back_foot"],
        power: 2.5,
        power_coef: &[100.0; 8],
        alive: AliveRule { min_z: Some(0.26), max_abs_pitch: None, no_floor_contact: &[] },
        cache: OnceLock::new(),
    }
}

/// Roboschool's Hopper.
pub static HOPPER: Robot =
    hopper("hopper", "hopper.xml", include_str!("../../../models/hopper.xml"));
/// Roboschool's HalfCheetah.
pub static HALF_CHEETAH: Robot = half_cheetah(
    "half-cheetah",
    "half_cheetah.xml",
    include_str!("../../../models/half_cheetah.xml"),
);
/// Roboschool's Ant.
pub static ANT: Robot = ant("ant", "ant.xml", include_str!("../../../models/ant.xml"));

/// Gym's Hopper body under the same task.
pub static HOPPER_GYM: Robot =
    hopper("hopper-gym", "gym_hopper.xml", include_str!("../../../models/gym/hopper.xml"));
/// Gym's HalfCheetah body under the same task.
pub static HALF_CHEETAH_GYM: Robot = half_cheetah(
    "half-cheetah-gym",
    "gym_half_cheetah.xml",
    include_str!("../../../models/gym/half_cheetah.xml"),
);
/// Gym's Ant body under the same task.
pub static ANT_GYM: Robot =
    ant("ant-gym", "gym_ant.xml", include_str!("../../../models/gym/ant.xml"));

/// Every robot, in registry order.
pub(crate) static ROBOTS: [&Robot; 6] =
    [&HOPPER, &HALF_CHEETAH, &ANT, &HOPPER_GYM, &HALF_CHEETAH_GYM, &ANT_GYM];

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

const fn spec(
    name: &'static str,
    obs_dim: usize,
    act_dim: usize,
    build: fn(&EnvConfig) -> Result<Box<dyn Env>, EnvError>,
) -> EnvSpec {
    EnvSpec {
        name,
        obs_dim,
        act_dim,
        horizon: 500,
        family: Family::Mujoco,
        params: PARAMS,
        accepts_model: true,
        goal_bonus: Some(GOAL_BONUS),
        obs_bounds: ObsBounds::Symmetric(super::locomotion::OBS_CLIP),
        behaviour: &["body_x", "body_y"],
        build,
    }
}

pub(crate) static HOPPER_SPEC: EnvSpec = spec("hopper", 15, 3, |c| build(&HOPPER, c));
pub(crate) static HALF_CHEETAH_SPEC: EnvSpec =
    spec("half-cheetah", 26, 6, |c| build(&HALF_CHEETAH, c));
pub(crate) static ANT_SPEC: EnvSpec = spec("ant", 28, 8, |c| build(&ANT, c));
pub(crate) static HOPPER_GYM_SPEC: EnvSpec = spec("hopper-gym", 15, 3, |c| build(&HOPPER_GYM, c));
pub(crate) static HALF_CHEETAH_GYM_SPEC: EnvSpec =
    spec("half-cheetah-gym", 26, 6, |c| build(&HALF_CHEETAH_GYM, c));
pub(crate) static ANT_GYM_SPEC: EnvSpec = spec("ant-gym", 28, 8, |c| build(&ANT_GYM, c));

/// Builds the concrete task for a MuJoCo registry entry (the benchmark and tests need
/// more than the `Env` trait shows).
pub fn locomotion(config: &EnvConfig) -> Result<Locomotion, EnvError> {
    let r = robot(config.name()).ok_or_else(|| EnvError::UnknownEnv {
        name: config.name().to_string(),
        known: ROBOTS.iter().map(|r| r.name).collect::<Vec<_>>().join(", "),
    })?;
    Locomotion::new(r, config)
}
