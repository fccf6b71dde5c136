//! Safe mutation: the line search's guarantees, its failure path, and that the child the
//! magnitude builds is exactly the parameters that were measured.

use crate::support::common;

use common::normal_rows;
use mctspo::algos::safe_mutation::{
    BACKTRACK_RATIO, CandidateScratch, MAX_TRIES, ParentBatch, PreparedParent,
    SafeMutationWorkspace, candidate_magnitudes_into, divergence, initial_step, jvp_group_of,
    safe_mutation_magnitude_alone, safe_mutation_magnitudes, safe_mutation_magnitudes_into,
};
use mctspo::policy::{
    Activation, MlpShape, Mutation, PolicyError, Workspace, apply_mutation, build_policy,
    forward_batched,
};

struct Parent {
    shape: MlpShape,
    params: Vec<f32>,
    obs: Vec<f32>,
    actions: Vec<f32>,
    rows: usize,
}

fn parent(obs_dim: usize, act_dim: usize, hidden: Activation, rows: usize) -> Parent {
    let shape = MlpShape::paper(obs_dim, act_dim, hidden).unwrap();
    let mut params = vec![0.0f32; shape.num_params()];
    build_policy(&shape, &[Mutation::new(2, 0.0), Mutation::new(3, -0.05)], &mut params).unwrap();
    let obs = normal_rows(rows, obs_dim, 31, 1.0);
    let mut actions = vec![0.0f32; rows * act_dim];
    forward_batched(&shape, &params, &obs, rows, &mut actions, &mut Workspace::new()).unwrap();
    Parent { shape, params, obs, actions, rows }
}

fn d_of(p: &Parent, params: &[f32]) -> f64 {
    let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
    divergence(&p.shape, params, &batch, &mut Workspace::new(), &mut Vec::new()).unwrap()
}

#[test]
fn passing_tries_respect_dmax_and_rebuild_exactly() {
    let seeds: Vec<u32> = (100..124).collect();
    for (o, a, hidden) in
        [(6, 1, Activation::Relu), (28, 8, Activation::Relu), (15, 3, Activation::Tanh)]
    {
        let p = parent(o, a, hidden, 100);
        let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
        // The parent itself is (numerically) at zero divergence.
        assert!(d_of(&p, &p.params) < 1e-10);
        for dmax in [1.0, 0.01] {
            let mut ws = SafeMutationWorkspace::new();
            let out = safe_mutation_magnitudes(&p.shape, &p.params, &batch, &seeds, dmax, &mut ws)
                .unwrap();
            assert_eq!(out.len(), seeds.len());
            for (oc, &seed) in out.iter().zip(&seeds) {
                assert_eq!(oc.seed, seed);
                assert!((1..=MAX_TRIES).contains(&oc.tries));
                assert!(oc.magnitude < 0.0, "the sign is negative");
                assert_eq!(oc.initial_step, initial_step(dmax, oc.curvature));
                // The child is parent + m d, and its divergence is the one reported.
                let mut child = p.params.clone();
                apply_mutation(&p.shape, &mut child, oc.mutation()).unwrap();
                assert_eq!(d_of(&p, &child).to_bits(), oc.divergence.to_bits());
                // The kept magnitude is -0.8^j v for j = tries - 1.
                let mut scale = 1.0f64;
                for _ in 1..oc.tries {
                    scale *= BACKTRACK_RATIO;
                }
                assert_eq!(oc.magnitude, (-(scale * oc.initial_step)) as f32);
                if !oc.failed {
                    assert!(oc.divergence <= dmax, "{} > {dmax}", oc.divergence);
                }
                // The try before the kept one was rejected.
                if oc.tries > 1 {
                    let prev = (-(scale / BACKTRACK_RATIO * oc.initial_step)) as f32;
                    let mut c = p.params.clone();
                    apply_mutation(&p.shape, &mut c, Mutation::new(seed, prev)).unwrap();
                    assert!(d_of(&p, &c) > dmax);
                }
            }
            assert!(out.iter().any(|oc| !oc.failed), "some candidate passes at dmax {dmax}");
        }
    }
}

#[test]
fn a_hopeless_bound_fails_and_keeps_the_last_try() {
    // Recorded actions 0.5 away from the parent's outputs: every try near the parent has
    // D close to 0.25, far above the bound.
    let mut p = parent(6, 1, Activation::Relu, 50);
    for a in &mut p.actions {
        *a += 0.5;
    }
    let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
    let dmax = 0.01;
    let out = safe_mutation_magnitudes(
        &p.shape,
        &p.params,
        &batch,
        &[7, 8],
        dmax,
        &mut SafeMutationWorkspace::new(),
    )
    .unwrap();
    for oc in out {
        assert!(oc.failed);
        assert_eq!(oc.tries, MAX_TRIES);
        let scale = (1..MAX_TRIES).fold(1.0f64, |s, _| s * BACKTRACK_RATIO);
        assert_eq!(oc.magnitude, (-(scale * oc.initial_step)) as f32);
        assert!(oc.divergence > dmax);
    }
}

#[test]
fn a_nan_step_falls_back_to_one() {
    assert_eq!(initial_step(1.0, f64::NAN), 1.0);
    let v = initial_step(1.0, 3.0);
    assert!((v - (2.0f64 / (3.0 + 1e-8)).sqrt()).abs() < 1e-15);
    // A NaN parent: v = 1 and every try fails.
    let mut p = parent(2, 1, Activation::Relu, 10);
    p.params[0] = f32::NAN;
    let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
    let out = safe_mutation_magnitudes(
        &p.shape,
        &p.params,
        &batch,
        &[1],
        1.0,
        &mut SafeMutationWorkspace::new(),
    )
    .unwrap();
    assert_eq!(out[0].initial_step, 1.0);
    assert!(out[0].failed);
}

#[test]
fn candidates_are_independent_of_their_company() {
    // All candidates are computed at the parent: one seed alone gives the same outcome.
    let p = parent(24, 4, Activation::Relu, 100);
    let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
    let mut ws = SafeMutationWorkspace::new();
    let all =
        safe_mutation_magnitudes(&p.shape, &p.params, &batch, &[5, 6, 7, 8], 1.0, &mut ws).unwrap();
    let mut again = Vec::new();
    for s in [8u32, 7, 6, 5] {
        safe_mutation_magnitudes_into(&p.shape, &p.params, &batch, &[s], 1.0, &mut ws, &mut again)
            .unwrap();
    }
    again.reverse();
    assert_eq!(all, again);
    // A shared parent pass read by per-candidate calls (as parallel leaves do, each with
    // its own scratch) gives the same outcomes too.
    let mut prepared = PreparedParent::new();
    prepared.prepare(&p.shape, &p.params, &batch).unwrap();
    let mut shared = Vec::new();
    for s in [5u32, 6, 7, 8] {
        let mut scratch = CandidateScratch::new();
        candidate_magnitudes_into(
            &p.shape,
            &p.params,
            &batch,
            &prepared,
            &[s],
            1.0,
            &mut scratch,
            &mut shared,
        )
        .unwrap();
    }
    assert_eq!(all, shared);
}

#[test]
fn a_candidate_alone_has_the_bits_it_has_among_its_siblings_on_any_episode_length() {
    // Episodes of 1 to 7 rows: up to 5 the stacked JVP product changes method with its
    // height (Hopper's early episodes are that short), past 5 it does not.
    assert_eq!(
        (0..10).map(|i| jvp_group_of(i, 10)).collect::<Vec<_>>(),
        [8, 8, 8, 8, 8, 8, 8, 8, 2, 2]
    );
    for rows in 1..=7 {
        let p = parent(15, 3, Activation::Relu, rows);
        let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
        let mut ws = SafeMutationWorkspace::new();
        for count in [1usize, 2, 4, 10] {
            let seeds: Vec<u32> = (0..count as u32).map(|i| 40 + 7 * i).collect();
            let all = safe_mutation_magnitudes(&p.shape, &p.params, &batch, &seeds, 1.0, &mut ws)
                .unwrap();
            for (index, want) in all.iter().enumerate().rev() {
                let got = safe_mutation_magnitude_alone(
                    &p.shape,
                    &p.params,
                    &batch,
                    seeds[index],
                    index,
                    count,
                    1.0,
                    &mut ws,
                )
                .unwrap();
                assert_eq!(&got, want, "{rows} rows, seed {index} of {count}");
            }
        }
    }
}

#[test]
fn bad_input_is_an_error() {
    let p = parent(6, 1, Activation::Relu, 10);
    let mut ws = SafeMutationWorkspace::new();
    let batch = ParentBatch::new(&p.obs, &p.actions, p.rows);
    for dmax in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = safe_mutation_magnitudes(&p.shape, &p.params, &batch, &[1], dmax, &mut ws);
        assert!(matches!(r, Err(PolicyError::BadDmax(_))));
    }
    let empty = ParentBatch::new(&[], &[], 0);
    assert!(matches!(
        safe_mutation_magnitudes(&p.shape, &p.params, &empty, &[1], 1.0, &mut ws),
        Err(PolicyError::EmptyBatch(_))
    ));
    let short = ParentBatch::new(&p.obs[..6], &p.actions, p.rows);
    assert!(matches!(
        safe_mutation_magnitudes(&p.shape, &p.params, &short, &[1], 1.0, &mut ws),
        Err(PolicyError::Length { .. })
    ));
}
