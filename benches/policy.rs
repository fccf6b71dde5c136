//! Criterion benches of the policy network: single-step and batched forward, the batched
//! JVP, one mutation (fresh seed each time) and one safe-mutation call (4 candidates).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mctspo::algos::safe_mutation::{
    ParentBatch, SafeMutationWorkspace, safe_mutation_magnitudes_into,
};
use mctspo::policy::{
    Activation, Jvp, MlpShape, Mutation, Workspace, apply_mutation, direction, forward,
    forward_batched, glorot_init, warm_up,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const ROWS: usize = 100;

fn bench_net(c: &mut Criterion, name: &str, obs_dim: usize, act_dim: usize) {
    warm_up();
    let shape = MlpShape::paper(obs_dim, act_dim, Activation::Relu).unwrap();
    let p = shape.num_params();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut params = vec![0.0f32; p];
    glorot_init(&shape, 1, &mut params).unwrap();
    let obs: Vec<f32> = (0..ROWS * obs_dim).map(|_| StandardNormal.sample(&mut rng)).collect();
    let mut ws = Workspace::new();
    let mut actions = vec![0.0f32; ROWS * act_dim];
    forward_batched(&shape, &params, &obs, ROWS, &mut actions, &mut ws).unwrap();

    let mut g = c.benchmark_group(name);
    let mut out = vec![0.0f32; act_dim];
    g.bench_function("forward_single", |b| {
        b.iter(|| forward(&shape, &params, black_box(&obs[..obs_dim]), &mut out, &mut ws).unwrap())
    });
    let mut y = vec![0.0f32; ROWS * act_dim];
    g.bench_function("forward_batched_100", |b| {
        b.iter(|| forward_batched(&shape, &params, black_box(&obs), ROWS, &mut y, &mut ws).unwrap())
    });
    let mut jvp = Jvp::new();
    jvp.prepare(&shape, &params, &obs, ROWS).unwrap();
    let dir = direction(p, 3);
    let mut jd = vec![0.0f32; ROWS * act_dim];
    g.bench_function("jvp_apply_100", |b| {
        b.iter(|| jvp.apply(&shape, &params, &obs, black_box(dir), &mut jd).unwrap())
    });
    let mut theta = params.clone();
    g.bench_function("mutation_fresh_seed", |b| {
        b.iter(|| {
            let seed: u32 = rng.random();
            apply_mutation(&shape, &mut theta, Mutation::new(seed, 1e-3)).unwrap()
        })
    });
    let batch = ParentBatch::new(&obs, &actions, ROWS);
    let mut sws = SafeMutationWorkspace::new();
    let mut outcomes = Vec::new();
    g.bench_function("safe_mutation_4_candidates", |b| {
        b.iter(|| {
            let seeds: [u32; 4] = std::array::from_fn(|_| rng.random());
            outcomes.clear();
            safe_mutation_magnitudes_into(
                &shape,
                &params,
                &batch,
                &seeds,
                1.0,
                &mut sws,
                &mut outcomes,
            )
            .unwrap()
        })
    });
    g.finish();
}

fn policy(c: &mut Criterion) {
    bench_net(c, "acrobot", 6, 1);
    bench_net(c, "ant", 28, 8);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = policy
}
criterion_main!(benches);
