//! Random-action episodes on a MuJoCo task: how often the goal is reached, how long the
//! episodes last, and whether MuJoCo ever diverges (its silent NaN reset, reported by the
//! task as `Diverged`).
//!
//! Usage: `cargo run --release --example random_episodes -- ENV EPISODES [SEED [through]]`
//!
//! Episode k draws its actions from ChaCha8 seeded with SEED + k (default SEED 0): each
//! value standard normal, clipped to [-1, 1], until the episode ends or its horizon (500).
//! With `through`, a fall or the goal does not end the episode: it runs the whole horizon,
//! which tests the physics in the states after a fall (goals are then not counted).
//! The environment variable `MCTSPO_MODEL=PATH` loads another MJCF for the task (as
//! `--model` does), for comparing variants of a body.
//! Prints one line: goals, mean length, NaN resets, other engine errors, the largest
//! number of contacts and constraint rows seen against the model's `<size>` limits, the
//! largest forward distance of the body's mean x (and its episode), the highest torso z
//! and the largest |qvel| entry.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use mctspo::envs::mujoco::robots;
use mctspo::envs::{Env, EnvConfig, EnvError};

fn body_mean_x(e: &mctspo::envs::mujoco::Locomotion) -> f64 {
    let n = e.model().nbody();
    (1..n).map(|b| e.data().xipos()[3 * b]).sum::<f64>() / (n - 1) as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("error: usage: random_episodes ENV EPISODES [SEED]");
        std::process::exit(2);
    }
    let episodes: u64 = args[1].parse().unwrap_or_else(|_| {
        eprintln!("error: EPISODES must be a whole number, got `{}`", args[1]);
        std::process::exit(2)
    });
    let seed: u64 = args.get(2).map_or(Ok(0), |s| s.parse()).unwrap_or_else(|_| {
        eprintln!("error: SEED must be a whole number");
        std::process::exit(2)
    });
    let through = match args.get(3).map(String::as_str) {
        None => false,
        Some("through") => true,
        Some(other) => {
            eprintln!("error: the fourth argument must be `through`, got `{other}`");
            std::process::exit(2)
        }
    };
    let model = std::env::var_os("MCTSPO_MODEL").map(std::path::PathBuf::from);
    let config = EnvConfig::new(&args[0], &[], model).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let mut env = robots::locomotion(&config).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let horizon = config.horizon();
    let (njmax, nconmax) = env.model().size_limits();
    let (na, no) = (env.act_dim(), env.obs_dim());
    let (mut goals, mut nan, mut other, mut steps) = (0u64, 0u64, 0u64, 0u64);
    let (mut max_con, mut max_efc, mut best_dx) = (0usize, 0usize, f64::NEG_INFINITY);
    let (mut best_ep, mut max_z, mut max_v) = (0u64, f64::NEG_INFINITY, 0.0f64);
    let mut obs = vec![0.0; no];
    let mut act = vec![0.0; na];
    for k in 0..episodes {
        let mut rng = ChaCha8Rng::seed_from_u64(seed + k);
        env.reset(&mut obs);
        let x0 = body_mean_x(&env);
        for _ in 0..horizon {
            for a in act.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut rng);
                *a = z.clamp(-1.0, 1.0);
            }
            steps += 1;
            match env.step(&act, &mut obs) {
                Ok(s) => {
                    max_con = max_con.max(env.data().ncon());
                    max_efc = max_efc.max(env.data().nefc());
                    let dx = body_mean_x(&env) - x0;
                    if dx > best_dx {
                        (best_dx, best_ep) = (dx, k);
                    }
                    max_z = max_z.max(obs[0] + env.initial_z());
                    max_v = env.data().qvel().iter().fold(max_v, |m, v| m.max(v.abs()));
                    if s.done && !through {
                        if s.reward > 500.0 {
                            goals += 1;
                        }
                        break;
                    }
                }
                Err(EnvError::Diverged(_)) => {
                    nan += 1;
                    break;
                }
                Err(e) => {
                    eprintln!("episode {k}: {e}");
                    other += 1;
                    break;
                }
            }
        }
    }
    println!(
        "{} episodes={episodes} seed={seed} through={through} goals={goals} mean_len={:.1} nan_resets={nan} \
         other_errors={other} max_ncon={max_con}/{nconmax} max_nefc={max_efc}/{njmax} \
         best_dx={best_dx:.3} (episode {best_ep}) max_torso_z={max_z:.3} max_abs_qvel={max_v:.1}",
        config.name(),
        steps as f64 / episodes as f64
    );
}
