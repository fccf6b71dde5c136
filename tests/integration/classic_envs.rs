//! Acrobot and MountainCar against the authors' own code (`tests/data/golden/`), the documented
//! check values (docs/tasks.md §2.5, §3.4) and the reward rules of docs/design.md §2.

use mctspo::envs::acrobot::Acrobot;
use mctspo::envs::mountain_car::MountainCar;
use mctspo::envs::{Env, EnvConfig};

use crate::support::golden;

/// The golden layout: `t, a0.., obs0.., reward, done[, info_*]`; t = -1 is the reset.
struct GoldenRow {
    t: i64,
    action: Vec<f64>,
    obs: Vec<f64>,
    reward: f64,
    done: bool,
    info: Vec<f64>,
}

fn parse_golden(text: &str, act_dim: usize, obs_dim: usize) -> Vec<GoldenRow> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[1], "a0");
    assert_eq!(header[1 + act_dim], "obs0");
    assert_eq!(header[1 + act_dim + obs_dim], "reward");
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse::<f64>().unwrap()).collect();
            let r = 1 + act_dim + obs_dim;
            GoldenRow {
                t: v[0] as i64,
                action: v[1..1 + act_dim].to_vec(),
                obs: v[1 + act_dim..r].to_vec(),
                reward: v[r],
                done: v[r + 1] != 0.0,
                info: v[r + 2..].to_vec(),
            }
        })
        .collect()
}

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want} (tolerance {tol})");
}

/// Replays a golden file through the registered task with the README's tolerances.
fn replay_golden(name: &str, file: &str) {
    let config = EnvConfig::new(name, &[], None).unwrap();
    let mut env = config.build().unwrap();
    let (o, a) = (env.obs_dim(), env.act_dim());
    let rows = parse_golden(&golden(file), a, o);
    assert_eq!(rows.len(), 101, "{file}: reset + 100 steps");
    let mut obs = vec![0.0; o];
    env.reset(&mut obs);
    assert_eq!(rows[0].t, -1);
    for (i, (g, w)) in obs.iter().zip(&rows[0].obs).enumerate() {
        assert_close(&format!("{file} reset obs{i}"), *g, *w, 1e-9);
    }
    for row in &rows[1..] {
        let step = env.step(&row.action, &mut obs).unwrap();
        for (i, (g, w)) in obs.iter().zip(&row.obs).enumerate() {
            assert_close(&format!("{file} t={} obs{i}", row.t), *g, *w, 1e-9);
        }
        assert_close(&format!("{file} t={} reward", row.t), step.reward, row.reward, 1e-12);
        assert_eq!(step.done, row.done, "{file} t={} done", row.t);
    }
}

#[test]
fn acrobot_matches_the_authors_rollout() {
    replay_golden("acrobot", "acrobot-const-pos.csv");
    // The wrapped angles (info_theta1, info_theta2) too, through the concrete type.
    let rows = parse_golden(&golden("acrobot-const-pos.csv"), 1, 6);
    let mut env = Acrobot::new(1.999);
    let mut obs = [0.0; 6];
    env.reset(&mut obs);
    for row in &rows[1..] {
        env.step(&row.action, &mut obs).unwrap();
        let s = env.state();
        assert_close(&format!("t={} theta1", row.t), s[0], row.info[0], 1e-9);
        assert_close(&format!("t={} theta2", row.t), s[1], row.info[1], 1e-9);
    }
}

#[test]
fn mountain_car_matches_the_authors_rollout() {
    replay_golden("mountain-car", "mountain-car-const-pos.csv");
}

/// docs/tasks.md §2.5: +1 for 5 steps, then -1 for 5 steps, then 0.5, from rest.
#[test]
#[allow(clippy::excessive_precision)] // the values as docs/tasks.md §2.5 prints them
fn acrobot_matches_the_spec_check_values() {
    let mut env = Acrobot::new(1.999);
    let mut obs = [0.0; 6];
    env.reset(&mut obs);
    let mut rewards = Vec::new();
    let mut states = Vec::new();
    let mut tips = Vec::new();
    for a in [1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 0.5] {
        let s = env.step(&[a], &mut obs).unwrap();
        assert!(!s.done);
        rewards.push(s.reward);
        states.push(env.state());
        tips.push(env.tip_height());
    }
    let check = |got: [f64; 4], want: [f64; 4], step: usize| {
        for i in 0..4 {
            assert_close(&format!("step {step} s[{i}]"), got[i], want[i], 1e-12);
        }
    };
    check(
        states[0],
        [-0.0132629671772278, 0.03428722934738544, -0.12866185280996106, 0.33450108998660194],
        1,
    );
    assert_close("step 1 tip", tips[0], -1.9996910464809821, 1e-12);
    check(
        states[4],
        [-0.15215600014249514, 0.4701076566458894, -0.0334661310903993, 0.3374552577219223],
        5,
    );
    assert_close("step 5 tip", tips[4], -1.9383243581236962, 1e-12);
    check(
        states[9],
        [0.336563345144354, -0.7143413446540305, 0.207479964606477, -1.105710368800389],
        10,
    );
    assert_close("step 1 reward", rewards[0], -0.001, 1e-15);
    assert_close("step 11 reward", rewards[10], -0.0005, 1e-15);
}

/// docs/tasks.md §3.4's goal and wall cases (gym's float32 observations, so 1e-7), with
/// the paper's reward: 1 - |a|/1000 on the goal step, -|a|/1000 otherwise.
#[test]
fn mountain_car_goal_and_left_wall_from_set_states() {
    let mut env = MountainCar::new(0.0015);
    let mut obs = [0.0; 2];
    env.set_state([0.449, 0.0069], &mut obs);
    let s = env.step(&[1.0], &mut obs).unwrap();
    assert_close("goal p", obs[0], 0.45684516, 1e-7);
    assert_close("goal v", obs[1], 0.00784517, 1e-7);
    assert!(s.done);
    assert_close("goal reward", s.reward, 1.0 - 0.001, 1e-12);

    env.set_state([-1.19, -0.06], &mut obs);
    let s = env.step(&[-1.0], &mut obs).unwrap();
    assert_eq!(obs, [-1.2, 0.0], "the left wall stops the car");
    assert!(!s.done);
    assert_close("wall reward", s.reward, -0.001, 1e-15);
}

/// Tip height from an Acrobot observation: -cos θ1 - cos(θ1 + θ2).
fn tip_from_obs(o: &[f64]) -> f64 {
    -o[0] - (o[0] * o[2] - o[1] * o[3])
}

/// A bang-bang swing-up found offline by a beam search over {-1, 0, 1} that steered the
/// total energy towards the upright one; it reaches the tip height 1.999 on step 91.
const ACROBOT_SWING_UP: [f64; 91] = [
    1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0,
    -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 0.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, -1.0, -1.0, -1.0, 0.0, -1.0, 0.0, 0.0,
    1.0, 1.0, 0.0, -1.0, 1.0,
];

/// MountainCar's energy pumping: push along the velocity (left when at rest). Reaches
/// x >= 0.45 well within the horizon.
fn mountain_car_pump(steps: usize) -> (Vec<f64>, usize) {
    let mut env = MountainCar::new(0.0015);
    let mut obs = [0.0; 2];
    env.reset(&mut obs);
    let mut actions = Vec::new();
    for t in 1..=steps {
        let a = if obs[1] > 0.0 { 1.0 } else { -1.0 };
        actions.push(a);
        if env.step(&[a], &mut obs).unwrap().done {
            return (actions, t);
        }
    }
    panic!("the pumping controller did not reach the goal in {steps} steps");
}

#[test]
fn acrobot_swing_up_gets_the_bonus_and_done_on_the_goal_step() {
    let config = EnvConfig::new("acrobot", &[], None).unwrap();
    let mut env = config.build().unwrap();
    let mut obs = vec![0.0; 6];
    env.reset(&mut obs);
    let mut ended_at = None;
    for (i, &a) in ACROBOT_SWING_UP.iter().enumerate() {
        let s = env.step(&[a], &mut obs).unwrap();
        let tip = tip_from_obs(&obs);
        // The tip height seen in the observation decides, away from the threshold.
        assert!((tip - 1.999).abs() > 1e-9, "step {}: tip {tip} too close to call", i + 1);
        assert_eq!(s.done, tip >= 1.999, "step {}: tip {tip}", i + 1);
        let bonus = if s.done { 1.0 } else { 0.0 };
        assert_close(&format!("step {} reward", i + 1), s.reward, bonus - a.abs() / 1000.0, 1e-15);
        if s.done {
            ended_at = Some(i + 1);
            break;
        }
    }
    assert_eq!(ended_at, Some(ACROBOT_SWING_UP.len()), "goal on the sequence's last step");
}

#[test]
fn mountain_car_pumping_gets_the_bonus_and_done_on_the_goal_step() {
    let (actions, goal_step) = mountain_car_pump(100);
    let config = EnvConfig::new("mountain-car", &[], None).unwrap();
    let mut env = config.build().unwrap();
    let mut obs = vec![0.0; 2];
    env.reset(&mut obs);
    for (i, &a) in actions.iter().enumerate() {
        let s = env.step(&[a], &mut obs).unwrap();
        assert_eq!(s.done, obs[0] >= 0.45, "step {}: x = {}", i + 1, obs[0]);
        assert_eq!(s.done, i + 1 == goal_step);
        let bonus = if s.done { 1.0 } else { 0.0 };
        assert_close(&format!("step {} reward", i + 1), s.reward, bonus - a.abs() / 1000.0, 1e-15);
    }
}

/// Out-of-range actions: the dynamics see clip(a, -1, 1) (bit-identical to the clipped
/// action) while the penalty is -|a|/1000 on the raw value.
#[test]
fn out_of_range_actions_clip_in_dynamics_but_pay_the_raw_penalty() {
    let raw = [3.5, -7.0, 1.25, 0.3, -1.000001, 100.0, -0.5, 2.0];
    for name in ["acrobot", "mountain-car"] {
        let config = EnvConfig::new(name, &[], None).unwrap();
        let (mut wild, mut tame) = (config.build().unwrap(), config.build().unwrap());
        let o = wild.obs_dim();
        let (mut ow, mut ot) = (vec![0.0; o], vec![0.0; o]);
        wild.reset(&mut ow);
        tame.reset(&mut ot);
        for (t, &a) in raw.iter().cycle().take(40).enumerate() {
            let sw = wild.step(&[a], &mut ow).unwrap();
            let st = tame.step(&[a.clamp(-1.0, 1.0)], &mut ot).unwrap();
            assert_eq!(ow, ot, "{name} step {t}: same dynamics");
            assert_eq!(sw.done, st.done);
            let bonus = if sw.done { 1.0 } else { 0.0 };
            assert_close(
                &format!("{name} step {t} reward"),
                sw.reward,
                bonus - a.abs() / 1000.0,
                1e-15,
            );
            if sw.done {
                break;
            }
        }
    }
}

#[test]
fn resets_are_deterministic_and_restore_the_start() {
    for name in ["acrobot", "mountain-car"] {
        let config = EnvConfig::new(name, &[], None).unwrap();
        let mut env = config.build().unwrap();
        let o = env.obs_dim();
        let run = |env: &mut dyn Env| {
            let mut obs = vec![0.0; o];
            env.reset(&mut obs);
            let mut all = obs.clone();
            for t in 0..30 {
                let a = ((t * 7 % 11) as f64 - 5.0) / 3.0;
                let s = env.step(&[a], &mut obs).unwrap();
                all.extend_from_slice(&obs);
                all.push(s.reward);
            }
            all
        };
        let first = run(env.as_mut());
        let second = run(env.as_mut());
        assert_eq!(first, second, "{name}: same actions after a reset, same bytes");
    }
}

#[test]
fn params_change_the_task() {
    // A lower goal is reached earlier by the same swing-up; a stronger engine climbs faster.
    let steps_to_goal = |name: &str, params: &[(String, f64)], actions: &[f64]| {
        let mut env = EnvConfig::new(name, params, None).unwrap().build().unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(&mut obs);
        actions.iter().position(|&a| env.step(&[a], &mut obs).unwrap().done).map(|i| i + 1)
    };
    let low = steps_to_goal("acrobot", &[("y_goal".into(), 1.5)], &ACROBOT_SWING_UP).unwrap();
    assert!(low < ACROBOT_SWING_UP.len());
    let full = [1.0; 200];
    let weak = steps_to_goal("mountain-car", &[], &full);
    let strong = steps_to_goal("mountain-car", &[("power".into(), 0.01)], &full);
    assert_eq!(weak, None, "full throttle alone cannot climb at power 0.0015");
    assert!(strong.is_some(), "at power 0.01 full throttle climbs the hill");
    assert!(EnvConfig::new("acrobot", &[("y_goal".into(), 2.5)], None).is_err());
    assert!(EnvConfig::new("mountain-car", &[("power".into(), -1.0)], None).is_err());
}

/// Runs `mctspo rollout` and returns the data rows' (t, done, truncated).
fn rollout_ends(env: &str, actions: &[f64], horizon: usize) -> Vec<(usize, u8, u8)> {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("actions.csv");
    let mut text = String::from("a0\n");
    for a in actions {
        text.push_str(&format!("{a}\n"));
    }
    std::fs::write(&file, text).unwrap();
    let out = crate::support::mctspo()
        .args(["rollout", "--env", env, "--actions"])
        .arg(&file)
        .args(["--param", &format!("horizon={horizon}")])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let n = header.len();
    assert_eq!(&header[n - 3..], ["reward", "done", "truncated"]);
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[0].parse().unwrap(), c[n - 2].parse().unwrap(), c[n - 1].parse().unwrap())
        })
        .collect()
}

#[test]
fn goal_on_the_horizons_last_step_is_done_not_truncated() {
    let (mc_actions, mc_goal) = mountain_car_pump(100);
    let cases: [(&str, &[f64], usize); 2] = [
        ("acrobot", &ACROBOT_SWING_UP, ACROBOT_SWING_UP.len()),
        ("mountain-car", &mc_actions, mc_goal),
    ];
    for (env, actions, goal) in cases {
        // Horizon = the goal step: the goal ends it, not the horizon.
        let rows = rollout_ends(env, actions, goal);
        assert_eq!(rows.len(), goal + 1, "{env}: reset row + {goal} steps");
        assert_eq!(rows[0], (0, 0, 0));
        assert!(rows[1..goal].iter().all(|r| r.1 == 0 && r.2 == 0), "{env}: nothing ends early");
        assert_eq!(rows[goal], (goal, 1, 0), "{env}: goal on the last step");
        // One step shorter: the horizon cuts it.
        let rows = rollout_ends(env, actions, goal - 1);
        assert_eq!(rows.len(), goal);
        assert_eq!(rows[goal - 1], (goal - 1, 1, 1), "{env}: horizon cut");
        // A longer horizon: the goal still ends it, and the rest of the file is ignored.
        let mut longer = actions.to_vec();
        longer.extend([0.0; 5]);
        let rows = rollout_ends(env, &longer, goal + 3);
        assert_eq!(rows.len(), goal + 1);
        assert_eq!(rows[goal], (goal, 1, 0));
    }
}
