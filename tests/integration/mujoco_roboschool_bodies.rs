//! The default Hopper, HalfCheetah and Ant are Roboschool's robots as Bullet's MJCF
//! importer built them. This pins, against the model files' own geometry and against
//! numbers copied from Roboschool's XMLs (`roboschool/mujoco_assets/{hopper,
//! half_cheetah,ant}.xml` in the openai/roboschool repository):
//! - every body weighs 1000 kg/m^3 times the volume of its geoms, computed here from the
//!   geom sizes written in the XML (a capsule is a cylinder plus a sphere), except
//!   HalfCheetah's bfoot and ffoot, which Roboschool gives an explicit 10 kg. The models
//!   write Bullet's own masses (pybullet's getDynamicsInfo, to six digits, in explicit
//!   `<inertial>` elements), so the rule holds to 1e-5; the inertias and centres of mass
//!   are pinned against Bullet's in `mujoco_bullet_reference.rs`;
//! - no joint has damping, stiffness or armature (the importer ignored all three, and
//!   MuJoCo needs none to stay finite at 0.004125 s);
//! - the joint ranges are Roboschool's, and the Hopper's root hinge sits at the world
//!   origin, where Roboschool's XML puts it.

use std::f64::consts::PI;

use mctspo::envs::mujoco::robots::{ANT, HALF_CHEETAH, HOPPER};
use mctspo::envs::mujoco::{JointType, ObjType, Robot};

const DEG: f64 = PI / 180.0;
/// The importer's density, which is also MuJoCo's default.
const DENSITY: f64 = 1000.0;
/// Roboschool's `<inertial mass="10"/>` in HalfCheetah's bfoot and ffoot.
const CHEETAH_FOOT_MASS: f64 = 10.0;

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

/// Volume of one `<geom>` from its type and size (and fromto for a capsule).
fn geom_volume(g: roxmltree::Node) -> f64 {
    let size = numbers(g.attribute("size").expect("geom size"));
    let r = size[0];
    let sphere = 4.0 / 3.0 * PI * r.powi(3);
    match g.attribute("type").unwrap_or("sphere") {
        "sphere" => sphere,
        "capsule" => {
            let length = match g.attribute("fromto") {
                Some(ft) => {
                    let p = numbers(ft);
                    ((p[3] - p[0]).powi(2) + (p[4] - p[1]).powi(2) + (p[5] - p[2]).powi(2)).sqrt()
                }
                None => 2.0 * size[1],
            };
            PI * r * r * length + sphere
        }
        other => panic!("no volume rule for geom type {other}"),
    }
}

/// (body name, expected mass) for every body of the robot's XML, from its own geoms.
fn expected_masses(r: &Robot, explicit: &[(&str, f64)]) -> Vec<(String, f64)> {
    let doc = roxmltree::Document::parse(r.xml).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("body"))
        .map(|b| {
            let name = b.attribute("name").unwrap().to_string();
            let volume: f64 =
                b.children().filter(|g| g.has_tag_name("geom")).map(geom_volume).sum();
            let mass =
                explicit.iter().find(|(n, _)| *n == name).map_or(DENSITY * volume, |(_, m)| *m);
            (name, mass)
        })
        .collect()
}

fn check_masses(r: &Robot, explicit: &[(&str, f64)]) -> f64 {
    let m = r.embedded_model().unwrap();
    let expected = expected_masses(r, explicit);
    assert_eq!(expected.len(), m.nbody() - 1, "{}: every body is in the XML", r.name);
    for (name, mass) in &expected {
        let b = m.name2id(ObjType::Body, name).unwrap();
        let got = m.body_mass()[b];
        assert!((got - mass).abs() <= 1e-5 * mass, "{} {name}: {got} vs {mass}", r.name);
    }
    let total: f64 = expected.iter().map(|(_, m)| m).sum();
    let got: f64 = m.body_mass().iter().sum();
    assert!((got - total).abs() <= 1e-5 * total, "{} total: {got} vs {total}", r.name);
    println!("{}: total mass {total:.4} kg", r.name);
    total
}

#[test]
fn every_body_weighs_1000_times_its_geom_volume() {
    check_masses(&HOPPER, &[]);
    check_masses(&ANT, &[]);
    let cheetah =
        check_masses(&HALF_CHEETAH, &[("bfoot", CHEETAH_FOOT_MASS), ("ffoot", CHEETAH_FOOT_MASS)]);
    // The two feet are most of the cheetah: far from gym's 14 kg in all.
    assert!(cheetah > 2.0 * CHEETAH_FOOT_MASS + 14.0, "{cheetah}");
}

#[test]
fn no_joint_has_damping_stiffness_or_armature() {
    for r in [&HOPPER, &HALF_CHEETAH, &ANT] {
        let m = r.embedded_model().unwrap();
        assert!(m.jnt_stiffness().iter().all(|&k| k == 0.0), "{}", r.name);
        assert!(m.dof_damping().iter().all(|&d| d == 0.0), "{}", r.name);
        assert!(m.dof_armature().iter().all(|&a| a == 0.0), "{}", r.name);
    }
}

fn assert_range(r: &Robot, joint: &str, lo: f64, hi: f64) {
    let m = r.embedded_model().unwrap();
    let j = m.name2id(ObjType::Joint, joint).unwrap_or_else(|| panic!("no joint {joint}"));
    assert!(m.jnt_limited(j), "{joint} must be limited");
    let (a, b) = m.jnt_range(j);
    assert!((a - lo).abs() < 1e-12 && (b - hi).abs() < 1e-12, "{joint}: [{a}, {b}]");
}

#[test]
fn joint_ranges_are_roboschools() {
    // Roboschool's hopper.xml (degrees).
    assert_range(&HOPPER, "thigh_joint", -150.0 * DEG, 0.0);
    assert_range(&HOPPER, "leg_joint", -150.0 * DEG, 0.0);
    assert_range(&HOPPER, "foot_joint", -45.0 * DEG, 45.0 * DEG);
    // Roboschool's half_cheetah.xml (radians).
    for (joint, lo, hi) in [
        ("bthigh", -0.52, 1.05),
        ("bshin", -0.785, 0.785),
        ("bfoot", -0.4, 0.785),
        ("fthigh", -1.5, 0.8),
        ("fshin", -1.2, 1.1),
        ("ffoot", -3.1, -0.3),
    ] {
        assert_range(&HALF_CHEETAH, joint, lo, hi);
    }
    // Roboschool's ant.xml (degrees): hips +-40, ankles per leg.
    for (k, (lo, hi)) in
        [(30.0, 100.0), (-100.0, -30.0), (-100.0, -30.0), (30.0, 100.0)].into_iter().enumerate()
    {
        assert_range(&ANT, &format!("hip_{}", k + 1), -40.0 * DEG, 40.0 * DEG);
        assert_range(&ANT, &format!("ankle_{}", k + 1), lo * DEG, hi * DEG);
    }
}

#[test]
fn hopper_root_hinge_is_at_the_world_origin() {
    // Roboschool's hopper.xml is in global coordinates with every body pos deleted; its
    // root hinge has pos "0 0 0", the world origin, below the torso (gym's is at z 1.25).
    let m = HOPPER.embedded_model().unwrap();
    let j = m.name2id(ObjType::Joint, "rooty").unwrap();
    assert_eq!(m.jnt_type(j), JointType::Hinge);
    let doc = roxmltree::Document::parse(HOPPER.xml).unwrap();
    for b in doc.descendants().filter(|n| n.has_tag_name("body")) {
        assert_eq!(numbers(b.attribute("pos").unwrap_or("0 0 0")), [0.0; 3], "body frames at 0");
    }
    assert_eq!(m.jnt_pos(j), [0.0, 0.0, 0.0]);
    // The other hinges at their global heights.
    for (joint, z) in [("thigh_joint", 1.05), ("leg_joint", 0.6), ("foot_joint", 0.1)] {
        let j = m.name2id(ObjType::Joint, joint).unwrap();
        assert_eq!(m.jnt_pos(j), [0.0, 0.0, z], "{joint}");
    }
}

#[test]
fn ant_has_a_free_joint() {
    // Roboschool's ant.xml comments its free joint out (Bullet floats a jointless top
    // body; MuJoCo would weld it): the model adds one.
    let m = ANT.embedded_model().unwrap();
    let root = m.name2id(ObjType::Joint, "root").unwrap();
    assert_eq!(m.jnt_type(root), JointType::Free);
    assert_eq!(&m.qpos0()[..7], &[0.0, 0.0, 0.75, 1.0, 0.0, 0.0, 0.0]);
}
