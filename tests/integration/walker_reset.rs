//! The walker's seed-0 reset against `tests/data/golden/bipedal-walker-reset.json` (the
//! authors' env under gym 0.10.11 seeding): every draw, terrain vertex and the push force
//! exactly; the first observation within the golden README's Box2D 2.3-vs-2.4 envelope.

use mctspo::envs::bipedal_walker::seeding::{RandomState, gym_seed_words};
use mctspo::envs::bipedal_walker::{
    BipedalWalker, Draw, HULL_POLY, LEG_H, LEG_W, Part, ResetPlan, SCALE, WalkerOptions,
};
use mctspo::envs::{Env, EnvConfig};
use serde_json::Value;

fn golden() -> Value {
    serde_json::from_str(&crate::support::golden("bipedal-walker-reset.json"))
        .expect("golden reset JSON")
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn seeding_words_match_gym() {
    let g = golden();
    let want: Vec<u32> = g["gym_seeding_words"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as u32)
        .collect();
    assert_eq!(g["seed"].as_u64().unwrap(), 0);
    assert_eq!(gym_seed_words(0), want);
}

#[test]
fn every_draw_terrain_vertex_and_push_exact() {
    let g = golden();
    let mut plan = ResetPlan::default();
    plan.generate(0, 30).unwrap();

    let draws = g["rng_draws_in_reset"].as_array().unwrap();
    assert_eq!(plan.draws.len(), draws.len());
    for (k, (got, want)) in plan.draws.iter().zip(draws).enumerate() {
        let kind = want[0].as_str().unwrap();
        let args = f64s(&want[1]);
        match *got {
            Draw::RandInt { low, high, value } => {
                assert_eq!(kind, "randint", "draw {k}");
                assert_eq!([low as f64, high as f64], [args[0], args[1]], "draw {k}");
                assert_eq!(value, want[2].as_i64().unwrap(), "draw {k}");
            }
            Draw::Uniform { low, high, value } => {
                assert_eq!(kind, "uniform", "draw {k}");
                assert_eq!([low, high], [args[0], args[1]], "draw {k}");
                assert_eq!(value.to_bits(), want[2].as_f64().unwrap().to_bits(), "draw {k}");
            }
        }
    }

    let (tx, ty) = (f64s(&g["terrain_x"]), f64s(&g["terrain_y"]));
    assert_eq!(plan.terrain_x.len(), tx.len());
    assert_eq!(plan.terrain_y.len(), ty.len());
    for i in 0..tx.len() {
        assert_eq!(plan.terrain_x[i].to_bits(), tx[i].to_bits(), "terrain_x[{i}]");
        assert_eq!(plan.terrain_y[i].to_bits(), ty[i].to_bits(), "terrain_y[{i}]");
    }
    let push = g["push_force_x"].as_f64().unwrap();
    assert_eq!(plan.push.to_bits(), push.to_bits());
    // docs/design.md §2 states the same number.
    assert_eq!(plan.push, -0.7301889094417398);
}

/// The draws come from the seeded stream itself, so a shorter terrain gets its own draws
/// in the same order: re-derive the 25-point reset by hand from the raw generator.
#[test]
fn terrain_length_25_follows_the_same_recipe() {
    let mut plan = ResetPlan::default();
    plan.generate(0, 25).unwrap();
    let mut r = RandomState::from_gym_seed(0);
    let step = 14.0 / 30.0;
    let h = 400.0 / 30.0 / 4.0;
    // Points 0..=20 flat; counter draw at i = 19 (after the 20-point start pad).
    let c1 = r.randint(5, 10).unwrap();
    assert_eq!(plan.draws[0], Draw::RandInt { low: 5, high: 10, value: c1 });
    for i in 0..=20 {
        assert_eq!(plan.terrain_y[i], h, "{i}");
        assert_eq!(plan.terrain_x[i], i as f64 * step);
    }
    // Random walk from i = 21 up to the next counter expiry (point 20 + c1 - 1), one
    // uniform per point.
    let (mut y, mut v) = (h, 0.0f64);
    for (k, i) in (1..).zip(21..25) {
        if (i - 20) as i64 >= c1 {
            break;
        }
        let s = if h - y > 0.0 {
            1.0
        } else if h - y < 0.0 {
            -1.0
        } else {
            0.0
        };
        let u = r.uniform(-1.0, 1.0).unwrap();
        assert_eq!(plan.draws[k], Draw::Uniform { low: -1.0, high: 1.0, value: u });
        v = 0.8 * v + 0.01 * s + u / 30.0;
        y += v;
        assert_eq!(plan.terrain_y[i].to_bits(), y.to_bits(), "terrain_y[{i}]");
    }
    // 25 // 20 = 1 cloud (11 draws), then the push.
    let n = plan.draws.len();
    let Draw::Uniform { low, high, .. } = plan.draws[n - 12] else { panic!("cloud x") };
    assert_eq!((low, high), (0.0, 25.0));
    let Draw::Uniform { low, high, value } = plan.draws[n - 1] else { panic!("push") };
    assert_eq!((low, high), (-5.0, 5.0));
    assert_eq!(value, plan.push);
    // Replay the stream to the push: it is the draw after all the others.
    let mut r = RandomState::from_gym_seed(0);
    let mut last = 0.0;
    for d in &plan.draws {
        last = match *d {
            Draw::RandInt { low, high, .. } => r.randint(low, high).unwrap() as f64,
            Draw::Uniform { low, high, .. } => r.uniform(low, high).unwrap(),
        };
    }
    assert_eq!(last, plan.push);
    assert_ne!(plan.push, -0.7301889094417398);
}

#[test]
fn registry_param_builds_the_shorter_terrain() {
    let cfg = EnvConfig::from_strings("bipedal-walker", &["terrain_length=25".to_string()], None)
        .unwrap();
    let env = BipedalWalker::from_config(&cfg).unwrap();
    assert_eq!(env.reset_plan().terrain_x.len(), 25);
    assert!((env.goal_x() - 15.0 * 14.0 / 30.0).abs() < 1e-12);
    assert_eq!(cfg.label(), "bipedal-walker@terrain_length=25");
    for bad in ["terrain_length=20", "terrain_length=25.5", "terrain_length=201"] {
        assert!(
            EnvConfig::from_strings("bipedal-walker", &[bad.to_string()], None).is_err(),
            "{bad}"
        );
    }
    let spec = mctspo::envs::registry::find("bipedal-walker").unwrap();
    assert_eq!((spec.obs_dim, spec.act_dim, spec.horizon), (24, 4, 100));
    assert!(!spec.accepts_model);
}

#[test]
fn first_observation_within_envelope() {
    let g = golden();
    let want = f64s(&g["reset_obs"]);
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    for i in 0..24 {
        if i == 8 || i == 13 {
            assert_eq!(obs[i], want[i], "contact flag obs[{i}]");
        } else {
            assert!((obs[i] - want[i]).abs() <= 1e-3, "obs[{i}] = {} vs {}", obs[i], want[i]);
        }
    }
    let hull = env.body_state(Part::Hull);
    let hp = f64s(&g["hull_init_position_after_reset_step"]);
    assert!((f64::from(hull.x) - hp[0]).abs() < 1e-3, "{hull:?}");
    assert!((f64::from(hull.y) - hp[1]).abs() < 1e-3, "{hull:?}");
}

/// docs/tasks.md §4.2's mass facts (verified there with pybox2d).
#[test]
fn masses_match_gym() {
    let env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let hull = env.mass(Part::Hull);
    // Polygon area by the shoelace formula, times density 5.
    let mut area2 = 0.0;
    for i in 0..5 {
        let (a, b) = (HULL_POLY[i], HULL_POLY[(i + 1) % 5]);
        area2 += a.0 * b.1 - b.0 * a.1;
    }
    let hull_mass = 5.0 * area2.abs() / 2.0 / (SCALE * SCALE);
    assert!((f64::from(hull.mass) - hull_mass).abs() < 1e-4, "{hull:?}");
    assert!((f64::from(hull.mass) - 5.42222).abs() < 1e-4);
    assert!((f64::from(hull.inertia) - 2.00174).abs() < 1e-4, "{hull:?}");
    assert!((f64::from(hull.center.0) + 0.020036).abs() < 1e-5);
    assert!((f64::from(hull.center.1) + 0.005647).abs() < 1e-5);
    let upper = env.mass(Part::Leg(0));
    let lower = env.mass(Part::Leg(1));
    assert!((f64::from(upper.mass) - LEG_W * LEG_H).abs() < 1e-5, "{upper:?}");
    assert!((f64::from(lower.mass) - 0.8 * LEG_W * LEG_H).abs() < 1e-5, "{lower:?}");
    assert!((f64::from(upper.mass) - 0.302222).abs() < 1e-5);
    assert!((f64::from(lower.mass) - 0.241778).abs() < 1e-5);
}
