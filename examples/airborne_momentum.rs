//! Replays an actions CSV through a MuJoCo task and checks a law of physics along the
//! way: while nothing touches the robot, its centre of mass moves at constant horizontal
//! velocity. Numerical error of the simulation shows up as a change of that velocity.
//!
//! Usage: `cargo run --release --example airborne_momentum -- ENV ACTIONS.csv`
//! (`MCTSPO_MODEL=PATH` loads another MJCF for the task, as `--model` does).
//!
//! For every pair of consecutive env steps whose substeps saw no contact (checked after
//! each step and the one before), the change of the mass-weighted centre of mass's x
//! velocity, estimated by finite differences of its position over three steps, is
//! compared with 0. Prints the number of such airborne windows and the largest change in
//! m/s, with the step where it happened; and how far the centre of mass moved in x.

use mctspo::envs::mujoco::{Locomotion, robots};
use mctspo::envs::{Env, EnvConfig};
use mctspo::rollout_csv::read_actions;

fn com_x(e: &Locomotion) -> f64 {
    let m = e.model();
    let (mut mx, mut total) = (0.0, 0.0);
    for b in 1..m.nbody() {
        mx += m.body_mass()[b] * e.data().xipos()[3 * b];
        total += m.body_mass()[b];
    }
    mx / total
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 2 {
        eprintln!("error: usage: airborne_momentum ENV ACTIONS.csv");
        std::process::exit(2);
    }
    let model = std::env::var_os("MCTSPO_MODEL").map(std::path::PathBuf::from);
    let config = EnvConfig::new(&args[0], &[], model).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let actions = read_actions(std::path::Path::new(&args[1]), &config).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let mut env = robots::locomotion(&config).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let dt = 0.0165;
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(&mut obs);
    let x0 = com_x(&env);
    // (x, airborne) of the last steps.
    let mut hist: Vec<(f64, bool)> = vec![(x0, false)];
    let (mut windows, mut worst, mut worst_t) = (0usize, 0.0f64, 0usize);
    for t in 0..actions.len() {
        let s = env.step(actions.row(t), &mut obs).unwrap_or_else(|e| {
            eprintln!("error: step {t}: {e}");
            std::process::exit(1)
        });
        hist.push((com_x(&env), env.data().ncon() == 0));
        let n = hist.len();
        if n >= 3 && hist[n - 1].1 && hist[n - 2].1 {
            let v1 = (hist[n - 2].0 - hist[n - 3].0) / dt;
            let v2 = (hist[n - 1].0 - hist[n - 2].0) / dt;
            windows += 1;
            if (v2 - v1).abs() > worst {
                (worst, worst_t) = ((v2 - v1).abs(), t);
            }
        }
        if s.done {
            break;
        }
    }
    println!(
        "{} steps={} airborne_windows={windows} max_dvx={worst:.4} m/s (step {worst_t}) \
         com_dx={:.3} m",
        config.name(),
        hist.len() - 1,
        hist.last().unwrap().0 - x0
    );
}
