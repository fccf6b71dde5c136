//! The default robots against pybullet's (issue 23): the numbers in `tests/data/bullet/`
//! were measured on pybullet 3.2.7's Roboschool robots by `tools/bullet-reference/`; the
//! project's side is measured here, through `mctspo::envs::mujoco::probe`, on the same
//! starts and actions. No pybullet is needed.
//!
//! The targets (docs/robots.md, "Against Bullet"): one-step joint response within 10%
//! for every joint; the first not-alive step of a zero-action drop from the task's reset
//! within 25% (and the Ant not alive within 40 steps); the mean length of 100 random-action
//! episodes within 15%.

use std::collections::BTreeMap;

use mctspo::envs::mujoco::Robot;
use mctspo::envs::mujoco::probe::{self, ActionStream, DropStart};
use mctspo::envs::mujoco::robots::{ANT, HALF_CHEETAH, HOPPER};

use crate::support::repo_file;

static ROBOTS: [&Robot; 3] = [&HOPPER, &HALF_CHEETAH, &ANT];

type Row = BTreeMap<String, String>;

fn rows(file: &str) -> Vec<Row> {
    let path = repo_file(&format!("tests/data/bullet/{file}"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().expect("header").split(',').map(String::from).collect();
    let out: Vec<Row> = lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{file}: row `{l}`");
            header.iter().cloned().zip(cells.into_iter().map(String::from)).collect()
        })
        .collect();
    assert!(!out.is_empty(), "{file} has no rows");
    out
}

fn num(row: &Row, key: &str) -> f64 {
    row[key].parse().unwrap_or_else(|_| panic!("`{key}` is not a number in {row:?}"))
}

fn of<'a>(all: &'a [Row], robot: &Robot) -> Vec<&'a Row> {
    let mine: Vec<&Row> = all.iter().filter(|r| r["robot"] == robot.name).collect();
    assert!(!mine.is_empty(), "no Bullet rows for {}", robot.name);
    mine
}

#[test]
fn the_tools_reset_angles_are_the_tasks_reset_draw() {
    let file = rows("reset-angles.csv");
    for r in &ROBOTS {
        let ours = probe::reset_angles(r).unwrap();
        let theirs = of(&file, r);
        assert_eq!(ours.len(), theirs.len(), "{}", r.name);
        for ((joint, a), row) in ours.iter().zip(theirs) {
            assert_eq!(row["joint"], *joint, "{}", r.name);
            assert_eq!(
                num(row, "angle"),
                *a,
                "{} {joint}: the reset draw changed; rerun the tool",
                r.name
            );
        }
    }
}

#[test]
fn the_action_stream_is_the_tools() {
    let file = rows("actions-check.csv");
    let mut streams: BTreeMap<u64, ActionStream> = BTreeMap::new();
    for row in &file {
        let seed: u64 = row["seed"].parse().unwrap();
        let s = streams.entry(seed).or_insert_with(|| ActionStream::new(seed));
        let ours = s.next_action();
        // Python's and Rust's libm may differ in the last bit of ln/cos.
        assert!(
            (ours - num(row, "value")).abs() < 1e-12,
            "seed {seed} index {}: {ours} vs {}",
            row["index"],
            row["value"]
        );
    }
    assert_eq!(streams.len(), 3);
}

#[test]
fn links_have_bullets_mass_centre_of_mass_and_inertia() {
    let file = rows("links.csv");
    for r in &ROBOTS {
        let ours = probe::link_inertias(r).unwrap();
        let theirs = of(&file, r);
        assert_eq!(ours.len(), theirs.len(), "{}: bodies with mass", r.name);
        for row in theirs {
            let l = ours
                .iter()
                .find(|l| l.body == row["link"])
                .unwrap_or_else(|| panic!("{}: no body {}", r.name, row["link"]));
            let what = format!("{} {}", r.name, l.body);
            // Bullet stores link frames in single precision; the models write its numbers to
            // six significant digits.
            assert!(
                (l.mass / num(row, "mass") - 1.0).abs() < 1e-5,
                "{what}: mass {} vs {}",
                l.mass,
                row["mass"]
            );
            for (k, key) in ["com_x", "com_y", "com_z"].iter().enumerate() {
                assert!(
                    (l.com[k] - num(row, key)).abs() < 1e-6,
                    "{what}: {key} {} vs {}",
                    l.com[k],
                    row[*key]
                );
            }
            for (k, key) in ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"].iter().enumerate() {
                let (a, b) = (l.inertia[k], num(row, key));
                assert!((a - b).abs() <= 1e-5 * b.abs().max(1e-3), "{what}: {key} {a} vs {b}");
            }
        }
    }
}

#[test]
fn one_step_joint_response_is_within_10_percent_of_bullets() {
    let file = rows("response.csv");
    for r in &ROBOTS {
        let ours = probe::joint_response(r).unwrap();
        for row in of(&file, r) {
            let (_, v) = ours.iter().find(|(j, _)| *j == row["joint"]).expect("joint");
            let ratio = v / num(row, "qvel");
            assert!(
                (ratio - 1.0).abs() <= 0.10,
                "{} {}: {v} rad/s vs Bullet's {} (x{ratio:.3})",
                r.name,
                row["joint"],
                row["qvel"]
            );
        }
    }
}

fn bullet_first_not_alive(file: &[Row], r: &Robot, start: DropStart) -> usize {
    let row = of(file, r).into_iter().find(|x| x["start"] == start.name()).expect("start");
    row["first_not_alive"]
        .parse()
        .unwrap_or_else(|_| panic!("{}: Bullet's robot never fell", r.name))
}

#[test]
fn zero_action_drop_from_the_reset_falls_within_25_percent_of_bullets_step() {
    let file = rows("drops-summary.csv");
    for r in &ROBOTS {
        let theirs = bullet_first_not_alive(&file, r, DropStart::Reset);
        let ours = probe::zero_action_drop(r, DropStart::Reset).unwrap().first_not_alive;
        let ours = ours.unwrap_or_else(|| {
            panic!("{} never fell in {} steps (Bullet's: step {theirs})", r.name, probe::DROP_STEPS)
        });
        let rel = (ours as f64 / theirs as f64 - 1.0).abs();
        assert!(rel <= 0.25, "{}: not alive at step {ours}, Bullet's at {theirs}", r.name);
        if r.name == "ant" {
            assert!(ours <= 40, "ant: not alive only at step {ours}");
        }
    }
}

#[test]
fn zero_action_drop_from_zero_angles_falls_with_bullets_where_the_start_is_not_balanced() {
    // The all-zero Hopper stands on an unstable equilibrium and is left out: see
    // docs/robots.md ("Against Bullet") for why its fall time is not a property of the body.
    let file = rows("drops-summary.csv");
    for r in [&HALF_CHEETAH, &ANT] {
        let theirs = bullet_first_not_alive(&file, r, DropStart::Zero);
        let ours =
            probe::zero_action_drop(r, DropStart::Zero).unwrap().first_not_alive.expect("a fall");
        let rel = (ours as f64 / theirs as f64 - 1.0).abs();
        assert!(rel <= 0.25, "{}: not alive at step {ours}, Bullet's at {theirs}", r.name);
    }
}

#[test]
fn random_action_mean_episode_length_is_within_15_percent_of_bullets() {
    let file = rows("episodes.csv");
    for r in &ROBOTS {
        let theirs = of(&file, r);
        let ours = probe::random_episodes(r, theirs.len() as u64).unwrap();
        let mean_b = theirs.iter().map(|x| num(x, "length")).sum::<f64>() / theirs.len() as f64;
        let mean_p = ours.iter().map(|e| e.length as f64).sum::<f64>() / ours.len() as f64;
        assert!(
            (mean_p / mean_b - 1.0).abs() <= 0.15,
            "{}: mean length {mean_p} vs Bullet's {mean_b}",
            r.name
        );
    }
}
