//! How a walker episode ends: hull contact, x < 0, or the goal; no fall penalty.

use mctspo::envs::Env;
use mctspo::envs::bipedal_walker::{
    BipedalWalker, HULL_POLY, Part, SCALE, TERRAIN_HEIGHT, WalkerOptions,
};

/// Lowest point of the hull polygon in world coordinates.
fn hull_bottom(env: &BipedalWalker) -> f64 {
    let s = env.body_state(Part::Hull);
    let (c, sn) = (f64::from(s.angle).cos(), f64::from(s.angle).sin());
    HULL_POLY
        .iter()
        .map(|&(x, y)| f64::from(s.y) + sn * x / SCALE + c * y / SCALE)
        .fold(f64::INFINITY, f64::min)
}

fn pushed(push: f64) -> BipedalWalker {
    BipedalWalker::new(WalkerOptions { push_override: Some(push), ..WalkerOptions::default() })
        .unwrap()
}

#[test]
fn ends_when_the_hull_touches_the_ground() {
    // Hips back, knees forward: the walker tips forward onto its hull.
    let a = [-1.0, 1.0, -1.0, 1.0];
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    let mut ended = None;
    for t in 0..100 {
        assert!(!env.hull_contact());
        // Still clear of the ground before the end.
        assert!(hull_bottom(&env) > TERRAIN_HEIGHT, "t={t}");
        let s = env.step(&a, &mut obs).unwrap();
        // No fall penalty: the reward is the action cost alone, on every step.
        assert!((s.reward + 4.0 / 1000.0).abs() < 1e-15);
        if s.done {
            ended = Some(t);
            break;
        }
    }
    assert!(ended.is_some(), "the walker should fall within 100 steps");
    assert!(env.hull_contact());
    let x = f64::from(env.body_state(Part::Hull).x);
    assert!(x > 0.0 && x < env.goal_x(), "x = {x}: neither other end rule applies");
    // The flat start pad is at TERRAIN_HEIGHT: the hull's lowest corner is on it.
    let gap = hull_bottom(&env) - TERRAIN_HEIGHT;
    assert!(gap.abs() < 0.05, "hull bottom {gap} m from the ground");
}

#[test]
fn ends_when_x_goes_below_zero() {
    // An injected 5 kN push to the left throws the walker off the start of the terrain.
    let mut env = pushed(-5000.0);
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    let mut last_x = f64::from(env.body_state(Part::Hull).x);
    assert!(last_x > 0.0);
    for t in 0..100 {
        let s = env.step(&[0.0; 4], &mut obs).unwrap();
        let x = f64::from(env.body_state(Part::Hull).x);
        assert_eq!(s.done, x < 0.0, "t={t} x={x}");
        if s.done {
            assert!(last_x >= 0.0);
            assert!(!env.hull_contact());
            assert_eq!(s.reward, 0.0); // no -100
            return;
        }
        last_x = x;
    }
    panic!("never crossed x = 0");
}

#[test]
fn goal_step_pays_one_minus_the_action_cost() {
    let mut env = pushed(5000.0);
    let mut obs = [0.0; 24];
    env.reset(&mut obs);
    let a = [0.3, -0.2, 0.0, 1.5];
    for t in 0..100 {
        let s = env.step(&a, &mut obs).unwrap();
        let x = f64::from(env.body_state(Part::Hull).x);
        let cost = (0.3 + 0.2 + 0.0 + 1.0) / 1000.0;
        if x > env.goal_x() {
            assert!(s.done);
            assert!((s.reward - (1.0 - cost)).abs() < 1e-12, "t={t} reward {}", s.reward);
            assert!(!env.hull_contact());
            return;
        }
        assert!(!s.done, "t={t}");
        assert!((s.reward + cost).abs() < 1e-15);
    }
    panic!("never reached the goal at {} m", env.goal_x());
}

#[test]
fn goal_is_at_twenty_terrain_steps() {
    let env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    assert!((env.goal_x() - 9.333333333333334).abs() < 1e-12);
    let env = BipedalWalker::new(WalkerOptions { terrain_length: 25, ..WalkerOptions::default() })
        .unwrap();
    assert!((env.goal_x() - 7.0).abs() < 1e-12);
}
