//! The flat layout, parameter counts and Glorot bounds of the deterministic MLP.

use crate::support::common;

use common::TASKS;
use mctspo::policy::{
    Activation, MlpShape, PolicyError, Workspace, forward, glorot_init, glorot_limit,
};

#[test]
fn parameter_counts_match_the_authors_networks() {
    for (name, o, a, expected) in TASKS {
        let s = MlpShape::paper(o, a, Activation::Relu).unwrap();
        assert_eq!(s.num_params(), expected, "{name}");
        assert_eq!(s.sizes(), &[o, 128, 64, 32, a]);
    }
}

#[test]
fn a_hand_computed_network() {
    // sizes [2, 3, 2]: W0 (2x3) row-major, b0 (3), W1 (3x2) row-major, b1 (2).
    let shape = MlpShape::new(&[2, 3, 2], Activation::Relu).unwrap();
    #[rustfmt::skip]
    let params: Vec<f32> = vec![
        // W0 rows: input 0 -> (h0, h1, h2), input 1 -> (h0, h1, h2)
        0.5, -1.0, 0.25,
        1.0, 0.5, -0.5,
        // b0
        0.1, 0.0, -0.2,
        // W1 rows: h0 -> (y0, y1), h1 -> ..., h2 -> ...
        0.3, -0.6,
        0.7, 0.2,
        -0.4, 0.9,
        // b1
        0.05, -0.05,
    ];
    let x = [2.0f32, -1.0];
    // h = relu(x·W0 + b0) = relu(1 - 1 + 0.1, -2 - 0.5 + 0, 0.5 + 0.5 - 0.2) = (0.1, 0, 0.8)
    // z = h·W1 + b1 = (0.03 - 0.32 + 0.05, -0.06 + 0.72 - 0.05) = (-0.24, 0.61)
    let expected = [(-0.24f64).tanh(), 0.61f64.tanh()];
    let mut y = [0.0f32; 2];
    forward(&shape, &params, &x, &mut y, &mut Workspace::new()).unwrap();
    for (got, want) in y.iter().zip(expected) {
        assert!((f64::from(*got) - want).abs() < 1e-6, "{got} vs {want}");
    }
}

#[test]
fn a_known_parameter_moves_the_known_output() {
    let shape = MlpShape::paper(6, 3, Activation::Relu).unwrap();
    let mut params = vec![0.0f32; shape.num_params()];
    glorot_init(&shape, 11, &mut params).unwrap();
    let x = [0.3f32, 0.0, -0.7, 1.1, 0.2, -0.4];
    let mut ws = Workspace::new();
    let mut base = [0.0f32; 3];
    forward(&shape, &params, &x, &mut base, &mut ws).unwrap();
    let out = *shape.layers().last().unwrap();
    let run = |p: &[f32], ws: &mut Workspace| {
        let mut y = [0.0f32; 3];
        forward(&shape, p, &x, &mut y, ws).unwrap();
        y
    };

    // Output bias k moves output k only, by tanh'(z_k) * delta.
    for k in 0..3 {
        let mut p = params.clone();
        p[out.b_offset + k] += 1e-2;
        let y = run(&p, &mut ws);
        for j in 0..3 {
            if j == k {
                let slope = 1.0 - base[k] * base[k];
                assert!((y[j] - base[j] - 1e-2 * slope).abs() < 1e-4, "bias {k}");
            } else {
                assert_eq!(y[j], base[j], "bias {k} moved output {j}");
            }
        }
    }

    // W_out[i][k] (row i = hidden unit, column k = output) moves output k only.
    for k in 0..3 {
        let mut p = params.clone();
        for i in 0..out.fan_in {
            p[out.w_index(i, k)] += 0.5;
        }
        let y = run(&p, &mut ws);
        for j in 0..3 {
            assert_eq!(y[j] != base[j], j == k, "column {k}, output {j}");
        }
    }

    // W0[i][j] is read with input i: a zero input's row changes nothing.
    let l0 = shape.layer(0);
    let mut p = params.clone();
    for j in 0..l0.fan_out {
        p[l0.w_index(1, j)] += 3.0; // x[1] = 0
    }
    assert_eq!(run(&p, &mut ws), base);
    let mut p = params.clone();
    for j in 0..l0.fan_out {
        p[l0.w_index(3, j)] += 3.0; // x[3] != 0
    }
    assert_ne!(run(&p, &mut ws), base);
}

#[test]
fn glorot_bounds_per_layer_and_zero_biases() {
    // The authors' Acrobot ranges (docs/algorithms.md §1.1).
    let acrobot = MlpShape::paper(6, 1, Activation::Relu).unwrap();
    let limits: Vec<f32> =
        acrobot.layers().iter().map(|l| glorot_limit(l.fan_in, l.fan_out)).collect();
    for (got, want) in limits.iter().zip([0.2116f32, 0.1768, 0.25, 0.4264]) {
        assert!((got - want).abs() < 1e-4, "{got} vs {want}");
    }
    for (_, o, a, _) in TASKS {
        let shape = MlpShape::paper(o, a, Activation::Relu).unwrap();
        for seed in [0u32, 1, 12345, u32::MAX] {
            let mut p = vec![f32::NAN; shape.num_params()];
            glorot_init(&shape, seed, &mut p).unwrap();
            for layer in shape.layers() {
                let limit = glorot_limit(layer.fan_in, layer.fan_out);
                let w = &p[layer.weights()];
                assert!(w.iter().all(|&x| x >= -limit && x <= limit));
                assert!(p[layer.biases()].iter().all(|&b| b == 0.0));
                // Uniform on [-limit, limit]: mean 0, variance limit^2 / 3.
                let n = w.len() as f64;
                let mean = w.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
                let var = w.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / n;
                let l2 = f64::from(limit).powi(2);
                assert!(mean.abs() < 5.0 * (l2 / 3.0 / n).sqrt() + 1e-12, "mean {mean}");
                assert!((var / (l2 / 3.0) - 1.0).abs() < 6.0 * (0.8 / n).sqrt(), "var {var}");
                let max = w.iter().fold(0.0f32, |m, &x| m.max(x.abs()));
                if w.len() >= 32 {
                    assert!(max > 0.9 * limit, "max {max} of limit {limit}");
                }
            }
        }
    }
}

#[test]
fn same_seed_same_bytes_and_seeds_differ() {
    let shape = MlpShape::paper(24, 4, Activation::Relu).unwrap();
    let mut a = vec![0.0f32; shape.num_params()];
    let mut b = vec![1.0f32; shape.num_params()];
    glorot_init(&shape, 42, &mut a).unwrap();
    glorot_init(&shape, 42, &mut b).unwrap();
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    glorot_init(&shape, 43, &mut b).unwrap();
    assert_ne!(a, b);
}

#[test]
fn bad_lengths_are_errors_not_panics() {
    let shape = MlpShape::paper(2, 1, Activation::Relu).unwrap();
    let mut short = vec![0.0f32; 10];
    assert!(matches!(glorot_init(&shape, 1, &mut short), Err(PolicyError::Length { got: 10, .. })));
    let p = vec![0.0f32; shape.num_params()];
    let mut y = [0.0f32; 1];
    let r = forward(&shape, &p, &[1.0, 2.0, 3.0], &mut y, &mut Workspace::new());
    assert!(matches!(r, Err(PolicyError::Length { got: 3, expected: 2, .. })));
}
