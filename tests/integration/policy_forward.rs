//! Single-step, batched and reference forward passes agree; the actor is the forward.

use crate::support::common;

use common::{TASKS, normal_rows, reference_rows};
use mctspo::policy::{
    Activation, MlpActor, MlpShape, Mutation, Workspace, build_policy, forward, forward_batched,
};
use mctspo::rollout::Actor;

fn params_for(shape: &MlpShape) -> Vec<f32> {
    let mut p = vec![0.0f32; shape.num_params()];
    // An init plus two mutations, so biases are non-zero too.
    let chain = [Mutation::new(3, 0.0), Mutation::new(8, 0.05), Mutation::new(21, -0.03)];
    build_policy(shape, &chain, &mut p).unwrap();
    p
}

#[test]
fn single_step_batched_and_reference_agree() {
    let mut ws = Workspace::new();
    for (name, o, a, _) in TASKS {
        for hidden in [Activation::Relu, Activation::Tanh] {
            let shape = MlpShape::paper(o, a, hidden).unwrap();
            let p = params_for(&shape);
            for rows in [1usize, 3, 6, 100] {
                let obs = normal_rows(rows, o, rows as u64, 1.5);
                let mut batched = vec![0.0f32; rows * a];
                forward_batched(&shape, &p, &obs, rows, &mut batched, &mut ws).unwrap();
                let zeros = vec![0.0f32; p.len()];
                let reference = reference_rows(&shape, &p, &zeros, 0.0, &obs);
                for t in 0..rows {
                    let mut single = vec![0.0f32; a];
                    forward(&shape, &p, &obs[t * o..(t + 1) * o], &mut single, &mut ws).unwrap();
                    for k in 0..a {
                        let r = reference[t * a + k];
                        let (s, b) = (f64::from(single[k]), f64::from(batched[t * a + k]));
                        assert!(
                            (s - r).abs() < 2e-5,
                            "{name} {hidden:?} rows {rows}: single {s} vs {r}"
                        );
                        assert!(
                            (b - r).abs() < 2e-5,
                            "{name} {hidden:?} rows {rows}: batched {b} vs {r}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn odd_shapes_agree_with_the_reference() {
    let mut ws = Workspace::new();
    for sizes in [vec![1usize, 1], vec![3, 5, 2], vec![7, 33, 9, 40, 6], vec![2, 70, 1]] {
        let shape = MlpShape::new(&sizes, Activation::Relu).unwrap();
        let p = params_for(&shape);
        let rows = 9;
        let obs = normal_rows(rows, sizes[0], 5, 1.0);
        let a = shape.act_dim();
        let mut y = vec![0.0f32; rows * a];
        forward_batched(&shape, &p, &obs, rows, &mut y, &mut ws).unwrap();
        let r = reference_rows(&shape, &p, &vec![0.0; p.len()], 0.0, &obs);
        for (got, want) in y.iter().zip(&r) {
            assert!((f64::from(*got) - want).abs() < 2e-5, "{sizes:?}: {got} vs {want}");
        }
    }
}

#[test]
fn the_actor_is_the_single_step_forward() {
    let shape = MlpShape::paper(15, 3, Activation::Relu).unwrap();
    let p = params_for(&shape);
    let mut actor = MlpActor::new(shape.clone(), p.clone()).unwrap();
    let obs = normal_rows(4, 15, 9, 1.0);
    let mut ws = Workspace::new();
    for row in obs.chunks(15) {
        let (mut a1, mut a2) = ([0.0f32; 3], [0.0f32; 3]);
        actor.act(row, &mut a1);
        forward(&shape, &p, row, &mut a2, &mut ws).unwrap();
        assert_eq!(a1, a2);
        assert!(a1.iter().all(|x| x.abs() <= 1.0));
    }
    let chained = MlpActor::from_chain(
        shape.clone(),
        &[Mutation::new(3, 0.0), Mutation::new(8, 0.05), Mutation::new(21, -0.03)],
    );
    assert_eq!(chained.params(), &p[..]);
    let zero = MlpActor::zeros(shape);
    assert!(zero.params().iter().all(|&x| x == 0.0));
}

#[test]
fn a_workspace_serves_several_shapes() {
    let mut ws = Workspace::new();
    let big = MlpShape::paper(28, 8, Activation::Relu).unwrap();
    let small = MlpShape::new(&[2, 3, 1], Activation::Relu).unwrap();
    for shape in [&big, &small, &big] {
        let p = params_for(shape);
        let obs = normal_rows(10, shape.obs_dim(), 1, 1.0);
        let mut y = vec![0.0f32; 10 * shape.act_dim()];
        forward_batched(shape, &p, &obs, 10, &mut y, &mut ws).unwrap();
        let r = reference_rows(shape, &p, &vec![0.0; p.len()], 0.0, &obs);
        for (got, want) in y.iter().zip(&r) {
            assert!((f64::from(*got) - want).abs() < 2e-5);
        }
    }
}
