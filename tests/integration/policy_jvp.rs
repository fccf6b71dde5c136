//! The batched forward-mode JVP against central differences of an f64 reference, and
//! safe mutation's curvature dT U d against a finite-difference second derivative of D.

use crate::support::common;

use common::{normal_rows, reference_rows};
use mctspo::algos::safe_mutation::{DAMPING, curvature_from_tangents, sum_of_squares};
use mctspo::policy::{
    Activation, Jvp, MlpShape, Mutation, Workspace, build_policy, direction, forward_batched,
};

fn setup(sizes: &[usize], hidden: Activation) -> (MlpShape, Vec<f32>) {
    let shape = MlpShape::new(sizes, hidden).unwrap();
    let mut p = vec![0.0f32; shape.num_params()];
    build_policy(&shape, &[Mutation::new(12, 0.0), Mutation::new(40, 0.02)], &mut p).unwrap();
    (shape, p)
}

fn jvp_rows(shape: &MlpShape, p: &[f32], obs: &[f32], rows: usize, dir: &[f32]) -> Vec<f32> {
    let mut jvp = Jvp::new();
    jvp.prepare(shape, p, obs, rows).unwrap();
    let mut jd = vec![0.0f32; rows * shape.act_dim()];
    jvp.apply(shape, p, obs, dir, &mut jd).unwrap();
    jd
}

#[test]
fn jvp_matches_central_differences() {
    let cases: [(&[usize], Activation); 5] = [
        (&[6, 128, 64, 32, 1], Activation::Relu),
        (&[28, 128, 64, 32, 8], Activation::Relu),
        (&[2, 128, 64, 32, 1], Activation::Tanh),
        (&[15, 128, 64, 32, 3], Activation::Tanh),
        (&[3, 4, 2], Activation::Relu),
    ];
    for (sizes, hidden) in cases {
        let (shape, p) = setup(sizes, hidden);
        for rows in [1usize, 4, 50] {
            let obs = normal_rows(rows, sizes[0], 17, 1.0);
            for seed in [1u32, 99] {
                let dir = direction(shape.num_params(), seed);
                let jd = jvp_rows(&shape, &p, &obs, rows, dir);
                let eps = 1e-6;
                let plus = reference_rows(&shape, &p, dir, eps, &obs);
                let minus = reference_rows(&shape, &p, dir, -eps, &obs);
                let fd: Vec<f64> =
                    plus.iter().zip(&minus).map(|(a, b)| (a - b) / (2.0 * eps)).collect();
                let scale = fd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(scale > 1e-3, "degenerate case {sizes:?}");
                let mut bad = 0;
                for (got, want) in jd.iter().zip(&fd) {
                    if (f64::from(*got) - want).abs() > 1e-3 * (want.abs() + 0.1 * scale) {
                        bad += 1;
                    }
                }
                // A ReLU kink inside +-eps may spoil a rare entry's difference quotient.
                assert!(
                    bad * 50 <= jd.len(),
                    "{sizes:?} {hidden:?} rows {rows}: {bad} of {}",
                    jd.len()
                );
            }
        }
    }
}

#[test]
fn jvp_outputs_are_the_forward_pass() {
    let (shape, p) = setup(&[24, 128, 64, 32, 4], Activation::Relu);
    let obs = normal_rows(30, 24, 3, 1.0);
    let mut jvp = Jvp::new();
    jvp.prepare(&shape, &p, &obs, 30).unwrap();
    let mut y = vec![0.0f32; 30 * 4];
    forward_batched(&shape, &p, &obs, 30, &mut y, &mut Workspace::new()).unwrap();
    assert_eq!(jvp.outputs(), &y[..]);
    // A zero direction has a zero tangent.
    let zero = vec![0.0f32; shape.num_params()];
    let mut jd = vec![1.0f32; 30 * 4];
    jvp.apply(&shape, &p, &obs, &zero, &mut jd).unwrap();
    assert!(jd.iter().all(|&x| x == 0.0));
}

#[test]
fn curvature_matches_second_derivative_of_divergence() {
    for (sizes, hidden) in [
        (&[6usize, 128, 64, 32, 1][..], Activation::Relu),
        (&[26, 128, 64, 32, 6][..], Activation::Tanh),
    ] {
        let (shape, p) = setup(sizes, hidden);
        let rows = 40;
        let obs = normal_rows(rows, sizes[0], 23, 1.0);
        let dir = direction(shape.num_params(), 5);
        let jd = jvp_rows(&shape, &p, &obs, rows, dir);
        let u = curvature_from_tangents(&jd, dir, rows);
        let gauss_newton = u - DAMPING * sum_of_squares(dir);
        // D(s) = (1/T) sum_t |mu(theta + s d)(o_t) - mu(theta)(o_t)|^2, D(0) = 0, so
        // D''(0) ~ (D(s) + D(-s)) / s^2.
        let zero = vec![0.0f32; p.len()];
        let base = reference_rows(&shape, &p, &zero, 0.0, &obs);
        let d_of = |s: f64| {
            let y = reference_rows(&shape, &p, dir, s, &obs);
            y.iter().zip(&base).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / rows as f64
        };
        let s = 1e-6; // small enough that no ReLU kink is crossed
        let second = (d_of(s) + d_of(-s)) / (s * s);
        assert!(
            (gauss_newton - second).abs() < 2e-3 * second,
            "{sizes:?}: {gauss_newton} vs {second}"
        );
        // The damping term is there too.
        assert!(u > gauss_newton);
    }
}

#[test]
fn stacked_directions_match_one_at_a_time() {
    let (shape, p) = setup(&[15, 128, 64, 32, 3], Activation::Relu);
    let rows = 64;
    let obs = normal_rows(rows, 15, 8, 1.0);
    let dirs: Vec<&[f32]> =
        [4u32, 5, 6].iter().map(|&s| direction(shape.num_params(), s)).collect();
    let mut jvp = Jvp::new();
    jvp.prepare(&shape, &p, &obs, rows).unwrap();
    let n = rows * 3;
    let mut stacked = vec![0.0f32; 3 * n];
    jvp.apply_many(&shape, &p, &obs, &dirs, &mut stacked).unwrap();
    for (k, dir) in dirs.iter().enumerate() {
        let mut one = vec![0.0f32; n];
        jvp.apply(&shape, &p, &obs, dir, &mut one).unwrap();
        for (a, b) in one.iter().zip(&stacked[k * n..(k + 1) * n]) {
            assert!((a - b).abs() <= 1e-6 * (1.0 + a.abs()), "{a} vs {b}");
        }
    }
}
