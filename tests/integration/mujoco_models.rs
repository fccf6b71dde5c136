//! The six MJCF models against the task's decisions (timestep 0.004125 s, gravity 9.8,
//! Euler, Roboschool's torques as gears, actuators in Roboschool's joint order, the target
//! site, small `<size>` limits), and the `-gym` bodies against the facts of gym's
//! MuJoCo-native robots (masses as MuJoCo computes them from gym's XMLs, joint ranges):
//! the bodies the three robots had before the defaults became Roboschool's.

use std::f64::consts::PI;

use mctspo::envs::mujoco::robots::{
    ANT, ANT_GYM, HALF_CHEETAH, HALF_CHEETAH_GYM, HOPPER, HOPPER_GYM,
};
use mctspo::envs::mujoco::{JointType, Model, ObjType, Robot};
use mctspo::envs::{EnvConfig, registry};

const DEG: f64 = PI / 180.0;

fn body_mass(m: &Model, name: &str) -> f64 {
    m.body_mass()[m.name2id(ObjType::Body, name).unwrap_or_else(|| panic!("no body {name}"))]
}

fn range(m: &Model, joint: &str) -> (f64, f64) {
    let j = m.name2id(ObjType::Joint, joint).unwrap_or_else(|| panic!("no joint {joint}"));
    assert!(m.jnt_limited(j), "{joint} must be limited");
    m.jnt_range(j)
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

/// The default Ant's ankles: Roboschool's axes there have length sqrt 2 and Bullet uses
/// them as written, which halves the joint's response to its torque; the MuJoCo body
/// expresses that as half the gear on a unit axis (docs/robots.md, "Against Bullet").
fn gear_factor(r: &Robot, joint: &str) -> f64 {
    if r.name == "ant" && joint.starts_with("ankle_") { 0.5 } else { 1.0 }
}

fn common(r: &Robot, nq: usize, nv: usize, nu: usize) {
    let m = r.embedded_model().unwrap();
    assert_eq!((m.nq(), m.nv(), m.nu()), (nq, nv, nu), "{} nq/nv/nu", r.name);
    assert_eq!(m.load_warning(), None, "{} loads with a warning", r.name);
    // 0.0165 s per env step = 4 x 0.004125, gravity 9.8, Euler.
    assert_eq!(m.timestep(), 0.004125);
    assert_eq!(m.gravity(), [0.0, 0.0, -9.8]);
    assert_eq!(m.integrator(), mujoco_sys::mjINT_EULER as i32);
    // Actuator n drives Roboschool's joint n with gear power x power_coef_n, ctrl +-1.
    assert_eq!(r.joints.len(), nu);
    for (n, joint) in r.joints.iter().enumerate() {
        let j = m.name2id(ObjType::Joint, joint).unwrap();
        assert_eq!(m.actuator_joint(n), Some(j), "actuator {n} of {}", r.name);
        close(m.actuator_gear(n), r.power * r.power_coef[n] * gear_factor(r, joint), 1e-12, "gear");
        assert_eq!(m.actuator_ctrlrange(n), (-1.0, 1.0, true));
        assert_eq!(m.jnt_type(j), JointType::Hinge);
    }
    // The goal: a site `target` at (3, 0) whose size is the 1 m radius; a floor geom.
    let s = m.name2id(ObjType::Site, "target").expect("target site");
    assert_eq!(&m.site_pos(s)[..2], &[3.0, 0.0]);
    assert_eq!(m.site_size(s)[0], 1.0);
    assert!(m.name2id(ObjType::Geom, "floor").is_some());
    for foot in r.feet {
        assert!(m.name2id(ObjType::Body, foot).is_some(), "foot {foot}");
    }
    // Small <size> limits, so an mjData stays small (MuJoCo's defaults make it megabytes).
    let (njmax, nconmax) = m.size_limits();
    assert!(njmax <= 200 && nconmax <= 50, "{njmax} {nconmax}");
    // The registry agrees with the model.
    let spec = registry::find(r.name).unwrap();
    assert_eq!((spec.obs_dim, spec.act_dim, spec.horizon), (r.obs_dim(), r.act_dim(), 500));
    assert_eq!(spec.family, registry::Family::Mujoco);
    assert!(spec.accepts_model);
    let c = EnvConfig::new(r.name, &[], None).unwrap();
    assert_eq!(c.param("target_x"), 3.0);
    assert_eq!(c.horizon(), 500);
}

#[test]
fn dims() {
    for (r, g) in [(&HOPPER, &HOPPER_GYM), (&HALF_CHEETAH, &HALF_CHEETAH_GYM), (&ANT, &ANT_GYM)] {
        assert_eq!(g.name, format!("{}-gym", r.name));
        assert_eq!((r.obs_dim(), r.act_dim()), (g.obs_dim(), g.act_dim()));
    }
    assert_eq!((HOPPER.obs_dim(), HOPPER.act_dim()), (15, 3));
    assert_eq!((HALF_CHEETAH.obs_dim(), HALF_CHEETAH.act_dim()), (26, 6));
    assert_eq!((ANT.obs_dim(), ANT.act_dim()), (28, 8));
    for name in ["hopper", "half-cheetah", "ant", "hopper-gym", "half-cheetah-gym", "ant-gym"] {
        let env = EnvConfig::new(name, &[], None).unwrap().build().unwrap();
        let spec = registry::find(name).unwrap();
        assert_eq!((env.obs_dim(), env.act_dim()), (spec.obs_dim, spec.act_dim));
    }
}

#[test]
fn every_model_follows_the_task_decisions() {
    common(&HOPPER, 6, 6, 3);
    common(&HALF_CHEETAH, 9, 9, 6);
    common(&ANT, 15, 14, 8);
    common(&HOPPER_GYM, 6, 6, 3);
    common(&HALF_CHEETAH_GYM, 9, 9, 6);
    common(&ANT_GYM, 15, 14, 8);
}

fn total_mass(r: &Robot) -> f64 {
    r.embedded_model().unwrap().body_mass().iter().sum()
}

#[test]
fn hopper_gym_matches_gym_facts() {
    close(total_mass(&HOPPER_GYM), 15.82, 1e-4, "total mass");
    let m = HOPPER_GYM.embedded_model().unwrap();
    for (b, mass) in
        [("torso", 3.665191), ("thigh", 4.057891), ("leg", 2.781357), ("foot", 5.315575)]
    {
        close(body_mass(&m, b), mass, 1e-6, b);
    }
    assert_eq!(range(&m, "thigh_joint"), (-150.0 * DEG, 0.0));
    assert_eq!(range(&m, "leg_joint"), (-150.0 * DEG, 0.0));
    assert_eq!(range(&m, "foot_joint"), (-45.0 * DEG, 45.0 * DEG));
    // rootz has ref 1.25, so qpos0 holds the torso height.
    assert_eq!(m.qpos0(), &[0.0, 1.25, 0.0, 0.0, 0.0, 0.0]);
    for root in ["rootx", "rootz", "rooty"] {
        assert!(!m.jnt_limited(m.name2id(ObjType::Joint, root).unwrap()));
    }
}

#[test]
fn half_cheetah_gym_matches_gym_facts() {
    close(total_mass(&HALF_CHEETAH_GYM), 14.0, 1e-4, "total mass");
    let m = HALF_CHEETAH_GYM.embedded_model().unwrap();
    let table = [
        ("torso", 6.250209, None),
        ("bthigh", 1.543515, Some((-0.52, 1.05))),
        ("bshin", 1.587448, Some((-0.785, 0.785))),
        ("bfoot", 1.095397, Some((-0.4, 0.785))),
        ("fthigh", 1.438075, Some((-1.0, 0.7))),
        ("fshin", 1.200837, Some((-1.2, 0.87))),
        ("ffoot", 0.884519, Some((-0.5, 0.5))),
    ];
    for (b, mass, r) in table {
        close(body_mass(&m, b), mass, 1e-6, b);
        if let Some(r) = r {
            assert_eq!(range(&m, b), r, "{b}");
        }
    }
}

#[test]
fn ant_gym_matches_gym_facts() {
    close(total_mass(&ANT_GYM), 0.91088, 1e-4, "total mass");
    let m = ANT_GYM.embedded_model().unwrap();
    close(body_mass(&m, "torso"), 0.327249, 1e-6, "torso");
    let legs = [
        ("front_left_leg", "aux_1", "front_left_foot", (30.0, 70.0)),
        ("front_right_leg", "aux_2", "front_right_foot", (-70.0, -30.0)),
        ("left_back_leg", "aux_3", "left_back_foot", (-70.0, -30.0)),
        ("right_back_leg", "aux_4", "right_back_foot", (30.0, 70.0)),
    ];
    for (k, (leg, aux, foot, ankle)) in legs.iter().enumerate() {
        close(body_mass(&m, leg), 0.039158, 1e-6, leg);
        close(body_mass(&m, aux), 0.039158, 1e-6, aux);
        close(body_mass(&m, foot), 0.067592, 1e-6, foot);
        let (lo, hi) = range(&m, &format!("hip_{}", k + 1));
        close(lo, -30.0 * DEG, 1e-12, "hip lo");
        close(hi, 30.0 * DEG, 1e-12, "hip hi");
        let (lo, hi) = range(&m, &format!("ankle_{}", k + 1));
        close(lo, ankle.0 * DEG, 1e-12, "ankle lo");
        close(hi, ankle.1 * DEG, 1e-12, "ankle hi");
    }
    let root = m.name2id(ObjType::Joint, "root").unwrap();
    assert_eq!(m.jnt_type(root), JointType::Free);
    assert_eq!(&m.qpos0()[..7], &[0.0, 0.0, 0.75, 1.0, 0.0, 0.0, 0.0]);
}
