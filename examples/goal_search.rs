//! A small cross-entropy search over open-loop action sequences for a MuJoCo task: does
//! any sequence of actions bring the robot to the goal at all?
//!
//! Usage: `cargo run --release --example goal_search -- ENV PARAM SEED ITERATIONS OUT.csv`
//!
//! PARAM picks the family of action sequences searched:
//! - `gait`: a_j(t) = clip(b_j + A_j sin(2 pi t / T + phi_j)), one (b, A, phi) per joint and
//!   one period T in [5, 60] steps (a periodic open-loop gait, 3n + 1 numbers);
//! - `blocks`: the horizon cut into blocks of 10 steps, one action per block (50 n numbers).
//!
//! The search's own score (not the task's reward) is the largest forward distance of the
//! body's mean x reached before the episode ends, plus 1000 if the goal is reached. Each
//! iteration draws 64 candidates from a diagonal Gaussian (ChaCha8, seeded with SEED),
//! keeps the best 8 and refits. The best sequence found is written to OUT.csv in the
//! layout `mctspo rollout --actions` reads, cut at the step its episode ended; one line
//! per iteration reports the best score so far.

use std::f64::consts::PI;
use std::io::Write;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use mctspo::envs::mujoco::{Locomotion, robots};
use mctspo::envs::{Env, EnvConfig};

const POPULATION: usize = 64;
const ELITES: usize = 8;
const BLOCK: usize = 10;

#[derive(Clone, Copy, PartialEq)]
enum Param {
    Gait,
    Blocks,
}

fn fail(msg: &str) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn body_mean_x(e: &Locomotion) -> f64 {
    let n = e.model().nbody();
    (1..n).map(|b| e.data().xipos()[3 * b]).sum::<f64>() / (n - 1) as f64
}

/// The action sequence a parameter vector stands for.
fn actions(param: Param, theta: &[f64], na: usize, horizon: usize) -> Vec<Vec<f64>> {
    (0..horizon)
        .map(|t| match param {
            Param::Gait => {
                let period = 5.0 + 55.0 / (1.0 + (-theta[3 * na]).exp());
                (0..na)
                    .map(|j| {
                        let (b, a, phi) = (theta[3 * j], theta[3 * j + 1], theta[3 * j + 2]);
                        (b + a * (2.0 * PI * t as f64 / period + phi).sin()).clamp(-1.0, 1.0)
                    })
                    .collect()
            }
            Param::Blocks => {
                let k = t / BLOCK;
                (0..na).map(|j| theta[k * na + j].clamp(-1.0, 1.0)).collect()
            }
        })
        .collect()
}

/// (score, steps run, goal reached) of one action sequence.
fn evaluate(env: &mut Locomotion, acts: &[Vec<f64>]) -> (f64, usize, bool) {
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(&mut obs);
    let x0 = body_mean_x(env);
    let mut best = 0.0f64;
    for (t, a) in acts.iter().enumerate() {
        match env.step(a, &mut obs) {
            Ok(s) => {
                best = best.max(body_mean_x(env) - x0);
                if s.done {
                    let goal = s.reward > 500.0;
                    return (best + if goal { 1000.0 } else { 0.0 }, t + 1, goal);
                }
            }
            Err(_) => return (f64::NEG_INFINITY, t + 1, false),
        }
    }
    (best, acts.len(), false)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 5 {
        fail("usage: goal_search ENV gait|blocks SEED ITERATIONS OUT.csv");
    }
    let param = match args[1].as_str() {
        "gait" => Param::Gait,
        "blocks" => Param::Blocks,
        other => fail(&format!("PARAM must be gait or blocks, got `{other}`")),
    };
    let seed: u64 = args[2].parse().unwrap_or_else(|_| fail("SEED must be a whole number"));
    let iterations: usize =
        args[3].parse().unwrap_or_else(|_| fail("ITERATIONS must be a whole number"));
    let config = EnvConfig::new(&args[0], &[], None).unwrap_or_else(|e| fail(&e.to_string()));
    let mut env = robots::locomotion(&config).unwrap_or_else(|e| fail(&e.to_string()));
    let (na, horizon) = (env.act_dim(), config.horizon());
    let dim = match param {
        Param::Gait => 3 * na + 1,
        Param::Blocks => horizon.div_ceil(BLOCK) * na,
    };
    let mut mean = vec![0.0; dim];
    let mut std = vec![
        match param {
            Param::Gait => 0.7,
            Param::Blocks => 0.8,
        };
        dim
    ];
    if param == Param::Gait {
        std[3 * na] = 1.5;
        for j in 0..na {
            std[3 * j + 2] = PI;
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best: (f64, Vec<Vec<f64>>, usize, bool) = (f64::NEG_INFINITY, vec![], 0, false);
    for it in 0..iterations {
        let mut scored: Vec<(f64, Vec<f64>)> = Vec::with_capacity(POPULATION);
        for _ in 0..POPULATION {
            let theta: Vec<f64> = (0..dim)
                .map(|i| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    mean[i] + std[i] * z
                })
                .collect();
            let acts = actions(param, &theta, na, horizon);
            let (score, len, goal) = evaluate(&mut env, &acts);
            if score > best.0 {
                best = (score, acts, len, goal);
            }
            scored.push((score, theta));
        }
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        for i in 0..dim {
            let m = scored[..ELITES].iter().map(|(_, t)| t[i]).sum::<f64>() / ELITES as f64;
            let v = scored[..ELITES].iter().map(|(_, t)| (t[i] - m).powi(2)).sum::<f64>()
                / ELITES as f64;
            mean[i] = m;
            std[i] = v.sqrt().max(0.02);
        }
        println!(
            "iteration {it}: best score {:.3} (episode length {}, goal {})",
            best.0, best.2, best.3
        );
        if best.3 {
            break;
        }
    }
    let mut f = std::fs::File::create(&args[4]).unwrap_or_else(|e| fail(&e.to_string()));
    let header: Vec<String> = (0..na).map(|j| format!("a{j}")).collect();
    writeln!(f, "{}", header.join(",")).unwrap();
    for a in &best.1[..best.2] {
        let row: Vec<String> = a.iter().map(|x| format!("{x}")).collect();
        writeln!(f, "{}", row.join(",")).unwrap();
    }
    println!("wrote {} ({} steps, goal {})", args[4], best.2, best.3);
}
