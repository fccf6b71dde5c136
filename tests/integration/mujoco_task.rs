//! The locomotion task on all six bodies (the default robots and their `-gym`
//! variants): determinism, goal, falls, reward terms, the lag of the foot contacts,
//! warning-free random rollouts, the target parameter, model errors, and that the task
//! steps the same physics as a bare mj_step loop.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use mctspo::envs::mujoco::robots::{self, HALF_CHEETAH};
use mctspo::envs::mujoco::{Data, Locomotion, ObjType, locomotion::FRAME_SKIP};
use mctspo::envs::{Env, EnvConfig, EnvError, Step};

const NAMES: [&str; 6] =
    ["hopper", "half-cheetah", "ant", "hopper-gym", "half-cheetah-gym", "ant-gym"];
/// The default bodies' names carry no suffix, the gym bodies' `-gym`.
const BODIES: [&str; 2] = ["", "-gym"];

fn env(name: &str, params: &[(&str, f64)]) -> Locomotion {
    let p: Vec<(String, f64)> = params.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    robots::locomotion(&EnvConfig::new(name, &p, None).unwrap()).unwrap()
}

fn random_actions(seed: u64, steps: usize, na: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..steps).map(|_| (0..na).map(|_| rng.random_range(-1.0..1.0)).collect()).collect()
}

/// Foot k of `e` touches the floor / anything else in the data's current contacts,
/// computed from the model's names (independently of the task's own index tables).
fn foot_touch(e: &Locomotion, k: usize) -> (bool, bool) {
    let m = e.model();
    let foot = m.name2id(ObjType::Body, e.robot().feet[k]).unwrap();
    let floor = m.name2id(ObjType::Geom, "floor").unwrap();
    let (mut on_floor, mut other) = (false, false);
    for c in e.data().contacts().filter(|c| c.active) {
        for (g, o) in [(c.geom1, c.geom2), (c.geom2, c.geom1)] {
            if m.geom_bodyid()[g] as usize == foot {
                if o == floor { on_floor = true } else { other = true }
            }
        }
    }
    (on_floor, other)
}

/// The index of a joint's qpos and dof, by name.
fn joint_adr(e: &Locomotion, joint: &str) -> (usize, usize) {
    let m = e.model();
    let j = m.name2id(ObjType::Joint, joint).unwrap();
    (m.jnt_qposadr()[j] as usize, m.jnt_dofadr()[j] as usize)
}

#[test]
fn same_actions_give_byte_identical_rollouts() {
    for name in NAMES {
        let run = |e: &mut Locomotion| {
            let acts = random_actions(7, 300, e.act_dim());
            let mut obs = vec![0.0; e.obs_dim()];
            e.reset(&mut obs);
            let mut bits: Vec<u64> = obs.iter().map(|o| o.to_bits()).collect();
            for a in &acts {
                let s = e.step(a, &mut obs).unwrap();
                bits.extend(obs.iter().map(|o| o.to_bits()));
                bits.push(s.reward.to_bits());
                bits.push(s.done as u64);
                if s.done {
                    e.reset(&mut obs);
                    bits.extend(obs.iter().map(|o| o.to_bits()));
                }
            }
            bits
        };
        let mut a = env(name, &[]);
        let mut b = env(name, &[]);
        let first = run(&mut a);
        assert_eq!(first, run(&mut b), "{name}: two envs differ");
        assert_eq!(first, run(&mut a), "{name}: a reset env differs from its first run");
    }
}

/// Resets, moves the whole robot by `dx` along x, steps once with zero action.
fn shifted_step(e: &mut Locomotion, dx: f64) -> Step {
    let mut obs = vec![0.0; e.obs_dim()];
    e.reset(&mut obs);
    let mut qpos = e.data().qpos().to_vec();
    qpos[0] += dx; // rootx (Hopper, HalfCheetah) or the free joint's x (Ant)
    let qvel = vec![0.0; e.model().nv()];
    e.set_state(&qpos, &qvel).unwrap();
    e.step(&vec![0.0; e.act_dim()], &mut obs).unwrap()
}

fn body_mean_x(e: &Locomotion) -> f64 {
    let n = e.model().nbody();
    (1..n).map(|b| e.data().xipos()[3 * b]).sum::<f64>() / (n - 1) as f64
}

#[test]
fn torso_at_the_target_gives_1000_and_done() {
    for name in NAMES {
        let mut near = env(name, &[]);
        let mut far = env(name, &[("target_x", 100.0)]);
        let mut obs = vec![0.0; near.obs_dim()];
        near.reset(&mut obs);
        let x0 = body_mean_x(&near);
        // Inside the radius (0.9 m from the target) vs outside (1.1 m).
        let inside = shifted_step(&mut near, 3.0 - 0.9 - x0);
        let control = shifted_step(&mut far, 3.0 - 0.9 - x0);
        assert!(inside.done && !control.done, "{name}: {inside:?} {control:?}");
        assert!(
            (inside.reward - control.reward - 1000.0).abs() < 1e-9,
            "{name}: {inside:?} {control:?}"
        );
        let outside = shifted_step(&mut near, 3.0 - 1.1 - x0);
        assert!(!outside.done && outside.reward <= 0.0, "{name}: {outside:?}");
        // No bonus from the start position.
        near.reset(&mut obs);
        let s = near.step(&vec![0.0; near.act_dim()], &mut obs).unwrap();
        assert!(!s.done && s.reward <= 0.0, "{name}: {s:?}");
    }
}

#[test]
fn target_x_moves_the_target() {
    for name in NAMES {
        // The robot starts within 1 m of x = 0: the goal is reached on the first step.
        let mut e = env(name, &[("target_x", 0.0)]);
        assert_eq!(e.target(), ([0.0, 0.0], 1.0));
        let mut obs = vec![0.0; e.obs_dim()];
        e.reset(&mut obs);
        let s = e.step(&vec![0.0; e.act_dim()], &mut obs).unwrap();
        assert!(s.done && s.reward > 990.0, "{name}: {s:?}");
        assert_eq!(
            EnvConfig::new(name, &[("target_x".into(), 5.0)], None).unwrap().label(),
            format!("{name}@target_x=5")
        );
    }
    // Out of range is an error naming the value.
    let err = EnvConfig::new("hopper", &[("target_x".into(), 1e9)], None).unwrap_err().to_string();
    assert!(err.contains("target_x=1000000000"), "{err}");
}

/// -1 + joints-at-limit cost + foot-collision cost of a zero-action step, recomputed
/// from the step's observation (relative positions) and the data's contacts.
fn expected_fall_reward(e: &Locomotion, obs: &[f64]) -> f64 {
    let n = e.act_dim();
    let at_limit = (0..n).filter(|j| obs[8 + 2 * j].abs() > 0.99).count();
    let collisions = (0..e.robot().feet.len()).filter(|&k| foot_touch(e, k).1).count();
    -1.0 - 0.2 * at_limit as f64 - 1.0 * collisions as f64
}

#[test]
fn robot_pushed_over_ends_with_minus_one_and_done() {
    // Hopper and HalfCheetah: pitched past 1 rad (rooty is qpos[2]).
    for name in ["hopper", "half-cheetah", "hopper-gym", "half-cheetah-gym"] {
        let mut e = env(name, &[]);
        let mut obs = vec![0.0; e.obs_dim()];
        e.reset(&mut obs);
        let mut qpos = e.data().qpos().to_vec();
        qpos[2] = 1.2;
        e.set_state(&qpos, &vec![0.0; e.model().nv()]).unwrap();
        let s = e.step(&vec![0.0; e.act_dim()], &mut obs).unwrap();
        assert!(s.done, "{name}: {s:?}");
        assert!(obs[7] >= 1.0, "{name}: pitch {}", obs[7]);
        assert!((s.reward - expected_fall_reward(&e, &obs)).abs() < 1e-12, "{name}: {s:?}");
    }
    for body in BODIES {
        hopper_pushed_backwards_falls(&format!("hopper{body}"));
        ant_pushed_down_falls(&format!("ant{body}"));
    }
}

fn hopper_pushed_backwards_falls(name: &str) {
    // Pushed hard backwards: it falls within a few steps, the last reward holds -1.
    let mut e = env(name, &[]);
    let mut obs = vec![0.0; e.obs_dim()];
    e.reset(&mut obs);
    let mut qvel = vec![0.0; 6];
    qvel[2] = -4.0; // rooty angular velocity
    let qpos = e.data().qpos().to_vec();
    e.set_state(&qpos, &qvel).unwrap();
    let mut last = None;
    for t in 0..100 {
        let s = e.step(&[0.0; 3], &mut obs).unwrap();
        if s.done {
            last = Some((t, s));
            break;
        }
        // Still alive: the same costs without the -1.
        assert!((s.reward - expected_fall_reward(&e, &obs) - 1.0).abs() < 1e-12, "{name} {s:?}");
    }
    let (t, s) = last.unwrap_or_else(|| panic!("the pushed {name} must fall"));
    assert!(t < 60, "{name} fell only after {t} steps");
    assert!((s.reward - expected_fall_reward(&e, &obs)).abs() < 1e-12, "{name} {s:?}");
}

fn ant_pushed_down_falls(name: &str) {
    // Torso below 0.26 m.
    let mut e = env(name, &[]);
    e.reset(&mut vec![0.0; 28]);
    let mut qpos = e.data().qpos().to_vec();
    qpos[2] = 0.2;
    e.set_state(&qpos, &[0.0; 14]).unwrap();
    let mut obs = vec![0.0; 28];
    let s = e.step(&[0.0; 8], &mut obs).unwrap();
    assert!(s.done, "{name} {s:?}");
    assert!(obs[0] + e.initial_z() <= 0.26, "{name}");
    assert!((s.reward - expected_fall_reward(&e, &obs)).abs() < 1e-12, "{name} {s:?}");
}

#[test]
fn half_cheetah_falls_one_step_after_a_thigh_touches_the_floor() {
    for body in BODIES {
        half_cheetah_lowered_falls(&format!("half-cheetah{body}"));
    }
}

fn half_cheetah_lowered_falls(name: &str) {
    // Lowered so the shins and thighs hit the floor: the alive test reads the previous
    // step's contacts, so the first step is alive and the second ends the episode.
    let mut e = env(name, &[]);
    let mut obs = vec![0.0; 26];
    e.reset(&mut obs);
    let mut qpos = e.data().qpos().to_vec();
    qpos[1] = -0.45; // rootz: torso at 0.25 m
    e.set_state(&qpos, &[0.0; 9]).unwrap();
    let first = e.step(&[0.0; 6], &mut obs).unwrap();
    let thigh_or_shin = [1usize, 2, 4, 5].iter().any(|&k| foot_touch(&e, k).0);
    assert!(thigh_or_shin, "the lowered cheetah's thighs/shins must touch the floor");
    assert!(!first.done, "{first:?}");
    let second = e.step(&[0.0; 6], &mut obs).unwrap();
    assert!(second.done, "{second:?}");
    assert!(obs[7].abs() < 1.0, "the fall comes from the contact, not the pitch");
    assert!((second.reward - expected_fall_reward(&e, &obs)).abs() < 1e-12, "{second:?}");
}

#[test]
fn electricity_and_joint_limit_terms_match_a_hand_computation() {
    // The joint ranges of Roboschool's half_cheetah.xml and of gym's.
    let roboschool =
        [(-0.52, 1.05), (-0.785, 0.785), (-0.4, 0.785), (-1.5, 0.8), (-1.2, 1.1), (-3.1, -0.3)];
    let gym =
        [(-0.52, 1.05), (-0.785, 0.785), (-0.4, 0.785), (-1.0, 0.7), (-1.2, 0.87), (-0.5, 0.5)];
    electricity_by_hand("half-cheetah", roboschool);
    electricity_by_hand("half-cheetah-gym", gym);
}

fn electricity_by_hand(name: &str, ranges: [(f64, f64); 6]) {
    // HalfCheetah: only the floor collides with it (no foot-collision cost); on the first
    // step after a reset the alive test sees no contacts; far from the target. So the
    // reward is exactly electricity + joints-at-limit.
    let mut e = env(name, &[]);
    let mut obs = vec![0.0; 26];
    e.reset(&mut obs);
    let mut qpos = e.data().qpos().to_vec();
    let mut qvel = vec![0.0; 9];
    let (bthigh_q, _) = joint_adr(&e, "bthigh");
    qpos[bthigh_q] = 1.2; // beyond its upper limit 1.05
    let speeds = [2.0, -3.0, 1.5, 4.0, -0.5, 6.0];
    for (joint, v) in HALF_CHEETAH.joints.iter().zip(speeds) {
        qvel[joint_adr(&e, joint).1] = v;
    }
    e.set_state(&qpos, &qvel).unwrap();
    let action = [0.5, -2.0, 0.3, 1.5, -0.2, 0.0];
    let s = e.step(&action, &mut obs).unwrap();
    assert!(!s.done, "{name} {s:?}");

    // Hand computation from the state after the step and the stated ranges.
    let clipped: Vec<f64> = action.iter().map(|a| a.clamp(-1.0, 1.0)).collect();
    let (mut sum_aw, mut sum_a2, mut at_limit) = (0.0, 0.0, 0);
    for (j, joint) in HALF_CHEETAH.joints.iter().enumerate() {
        let (qa, da) = joint_adr(&e, joint);
        let (lo, hi) = ranges[j];
        let rel = 2.0 * (e.data().qpos()[qa] - 0.5 * (lo + hi)) / (hi - lo);
        let omega = 0.1 * e.data().qvel()[da];
        sum_aw += (clipped[j] * omega).abs();
        sum_a2 += clipped[j] * clipped[j];
        if rel.abs() > 0.99 {
            at_limit += 1;
        }
        assert!((obs[8 + 2 * j] - rel.clamp(-5.0, 5.0)).abs() < 1e-12, "{name} {joint}");
        assert!((obs[9 + 2 * j] - omega.clamp(-5.0, 5.0)).abs() < 1e-12, "{name} {joint}");
    }
    assert!(at_limit >= 1, "{name}: bthigh was put beyond its limit");
    let electricity = -2.0 * sum_aw / 6.0 - 0.1 * sum_a2 / 6.0;
    let expected = electricity - 0.2 * at_limit as f64;
    assert!((s.reward - expected).abs() < 1e-12, "{name}: reward {} expected {expected}", s.reward);
}

#[test]
fn a_foot_on_the_floor_shows_in_the_next_observation() {
    for name in NAMES {
        let mut e = env(name, &[]);
        let nf = e.robot().feet.len();
        let base = e.obs_dim() - nf;
        let mut obs = vec![0.0; e.obs_dim()];
        e.reset(&mut obs);
        assert!(obs[base..].iter().all(|&c| c == 0.0), "{name}: reset shows no contacts");
        if name == "ant" {
            // The default Ant's reset leaves its ankles outside their range, where, as in
            // Bullet, nothing brings them back: with zero action it lands on its torso, legs
            // out flat, and no foot ever touches. Stand it on its legs (ankles mid-range).
            let m = e.model().clone();
            let mut qpos = e.initial_qpos().to_vec();
            for k in 1..=4 {
                let j = m.name2id(ObjType::Joint, &format!("ankle_{k}")).unwrap();
                let (lo, hi) = m.jnt_range(j);
                qpos[m.jnt_qposadr()[j] as usize] = 0.5 * (lo + hi);
            }
            e.set_state(&qpos, &vec![0.0; m.nv()]).unwrap();
        }
        let mut previous = vec![0.0; nf];
        let mut seen = false;
        for t in 0..200 {
            let s = e.step(&vec![0.0; e.act_dim()], &mut obs).unwrap();
            assert_eq!(
                &obs[base..],
                &previous[..],
                "{name} step {t}: the observation shows the previous step's contacts"
            );
            let now: Vec<f64> =
                (0..nf).map(|k| if foot_touch(&e, k).0 { 1.0 } else { 0.0 }).collect();
            assert_eq!(e.feet_contact(), &now[..]);
            seen |= now.iter().zip(&previous).any(|(n, p)| *n == 1.0 && *p == 0.0) && !s.done;
            previous = now;
            if s.done {
                break;
            }
        }
        assert!(seen, "{name}: some foot must land");
    }
}

#[test]
fn random_rollouts_raise_no_contact_or_constraint_warning() {
    for name in NAMES {
        for seed in 0..3 {
            let mut e = env(name, &[]);
            let (njmax, nconmax) = e.model().size_limits();
            let mut obs = vec![0.0; e.obs_dim()];
            e.reset(&mut obs);
            let (mut max_con, mut max_efc, mut t) = (0, 0, 0);
            for a in random_actions(seed, 500, e.act_dim()) {
                let s =
                    e.step(&a, &mut obs).unwrap_or_else(|err| panic!("{name} seed {seed}: {err}"));
                max_con = max_con.max(e.data().ncon());
                max_efc = max_efc.max(e.data().nefc());
                t += 1;
                if s.done || t == 500 {
                    e.reset(&mut obs);
                    t = 0;
                }
            }
            assert!(
                e.data().warning_totals().iter().all(|&w| w == 0),
                "{name}: {:?}",
                e.data().warning_totals()
            );
            assert!(
                max_con < nconmax && max_efc < njmax,
                "{name}: ncon {max_con}/{nconmax} nefc {max_efc}/{njmax}"
            );
            println!(
                "{name} seed {seed}: max ncon {max_con}/{nconmax}, max nefc {max_efc}/{njmax}"
            );
        }
    }
}

#[test]
fn the_task_steps_the_same_physics_as_a_bare_mj_step_loop() {
    for name in NAMES {
        let mut e = env(name, &[]);
        let mut raw = Data::new(e.model().clone()).unwrap();
        let mut obs = vec![0.0; e.obs_dim()];
        e.reset(&mut obs);
        raw.reset().unwrap();
        raw.qpos_mut().copy_from_slice(e.initial_qpos());
        for a in random_actions(3, 200, e.act_dim()) {
            let s = e.step(&a, &mut obs).unwrap();
            let clipped: Vec<f64> = a.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
            raw.ctrl_mut().copy_from_slice(&clipped);
            raw.step(FRAME_SKIP).unwrap();
            // Bit for bit, except that the task's closing mj_step1 has already
            // renormalised the Ant's free-joint quaternion in place (MuJoCo 2.2's
            // kinematics does; the raw loop's next mj_step does the same before using it).
            let quat = if name.starts_with("ant") { 3..7 } else { 0..0 };
            for (i, (p, q)) in e.data().qpos().iter().zip(raw.qpos()).enumerate() {
                if quat.contains(&i) {
                    assert!((p - q).abs() <= 4.0 * f64::EPSILON, "{name} qpos[{i}]: {p} vs {q}");
                } else {
                    assert_eq!(p.to_bits(), q.to_bits(), "{name} qpos[{i}]");
                }
            }
            assert_eq!(e.data().qvel(), raw.qvel(), "{name}");
            if s.done {
                break;
            }
        }
    }
}

#[test]
fn a_nan_state_ends_the_step_as_diverged() {
    let mut e = env("hopper", &[]);
    let mut obs = vec![0.0; 15];
    e.reset(&mut obs);
    let qpos = e.data().qpos().to_vec();
    let err = e.set_state(&qpos, &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(err, EnvError::Diverged(_)), "{err}");
    // A velocity too large for the integrator blows up during the step.
    e.reset(&mut obs);
    e.set_state(&qpos, &[0.0, 0.0, 0.0, 1e9, -1e9, 1e9]).unwrap();
    let err = e.step(&[0.0; 3], &mut obs).unwrap_err();
    assert!(matches!(err, EnvError::Diverged(_)), "{err}");
    // After a reset the task runs normally again.
    e.reset(&mut obs);
    e.step(&[0.0; 3], &mut obs).unwrap();
}

#[test]
fn bad_model_files_return_mujocos_message() {
    // A missing file is found when the task is configured (its digest names the runs),
    // before MuJoCo would see it.
    let err = EnvConfig::new("hopper", &[], Some("/nonexistent/hopper.xml".into()))
        .expect_err("missing file")
        .to_string();
    assert!(err.contains("cannot read /nonexistent/hopper.xml"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.xml");
    std::fs::write(&broken, "<mujoco><worldbody><body></worldbody></mujoco>").unwrap();
    let err = EnvConfig::new("ant", &[], Some(broken))
        .unwrap()
        .build()
        .err()
        .expect("malformed")
        .to_string();
    assert!(
        err.contains("XML parse error") && err.contains("XML_ERROR_MISMATCHED_ELEMENT"),
        "{err}"
    );
    // A valid MJCF that is not the robot: the first missing name is reported.
    let other = dir.path().join("box.xml");
    std::fs::write(
        &other,
        "<mujoco><worldbody><geom name='floor' type='plane' size='1 1 1'/></worldbody></mujoco>",
    )
    .unwrap();
    let err = EnvConfig::new("hopper", &[], Some(other))
        .unwrap()
        .build()
        .err()
        .expect("not a hopper")
        .to_string();
    assert!(err.contains("no body named `torso`"), "{err}");
    // A copy of the embedded model loads from a path, from any working directory.
    let copy = dir.path().join("hopper.xml");
    std::fs::write(&copy, robots::HOPPER.xml).unwrap();
    let env = EnvConfig::new("hopper", &[], Some(copy)).unwrap().build().unwrap();
    assert_eq!(env.obs_dim(), 15);
}

#[test]
fn observation_geometry() {
    // At reset: z relative to the start is 0, the target straight ahead (sin 0, cos 1
    // up to the body's y offset), no velocity, level torso.
    for name in NAMES {
        let mut e = env(name, &[]);
        let mut obs = vec![0.0; e.obs_dim()];
        e.reset(&mut obs);
        assert_eq!(obs[0], 0.0);
        assert!(obs[1].abs() < 1e-3 && (obs[2] - 1.0).abs() < 1e-6, "{name}: {:?}", &obs[..3]);
        assert!(obs[3..6].iter().all(|v| *v == 0.0));
        assert!(obs[6].abs() < 1e-12 && obs[7].abs() < 1e-12);
        assert!(obs.iter().all(|o| o.abs() <= 5.0));
    }
    // A hopper moving forward at 1 m/s shows 0.3 in obs[3]; pitched by 0.5 rad shows it in
    // obs[7]. Lifted 1 m so that no contact acts during the step (the default hopper's
    // root hinge is at the ground, so pitching it there would press its foot in).
    for body in BODIES {
        let name = format!("hopper{body}");
        let mut e = env(&name, &[]);
        let mut obs = vec![0.0; 15];
        e.reset(&mut obs);
        let mut qpos = e.data().qpos().to_vec();
        qpos[1] += 1.0;
        qpos[2] = 0.5;
        e.set_state(&qpos, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        e.step(&[0.0; 3], &mut obs).unwrap();
        assert!((obs[3] - 0.3).abs() < 0.02, "{name}: {}", obs[3]);
        assert!((obs[7] - 0.5).abs() < 0.01, "{name}: {}", obs[7]);
    }
}
