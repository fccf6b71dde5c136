//! The policy fold: incremental and from-root rebuilds are bit-identical; directions are
//! deterministic windows of the shared table.

use mctspo::policy::{
    Activation, MlpShape, Mutation, NOISE_LEN, apply_mutation, build_policy, direction,
    glorot_init, mutate_into, noise_identity,
};
use proptest::prelude::*;

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn shape() -> MlpShape {
    MlpShape::paper(6, 1, Activation::Relu).unwrap()
}

#[test]
fn empty_chain_is_the_zero_network_and_first_is_init() {
    let s = shape();
    let mut p = vec![1.0f32; s.num_params()];
    build_policy(&s, &[], &mut p).unwrap();
    assert!(p.iter().all(|&x| x == 0.0));
    let mut init = vec![0.0f32; s.num_params()];
    glorot_init(&s, 77, &mut init).unwrap();
    // The first element's magnitude is ignored.
    build_policy(&s, &[Mutation::new(77, 123.0)], &mut p).unwrap();
    assert_eq!(bits(&p), bits(&init));
}

#[test]
fn one_step_is_theta_plus_m_d() {
    let s = shape();
    let chain = [Mutation::new(5, 0.0), Mutation::new(9, -0.37)];
    let mut p = vec![0.0f32; s.num_params()];
    build_policy(&s, &chain, &mut p).unwrap();
    let mut init = vec![0.0f32; s.num_params()];
    glorot_init(&s, 5, &mut init).unwrap();
    let d = direction(s.num_params(), 9);
    for i in 0..p.len() {
        assert_eq!(p[i].to_bits(), (init[i] + -0.37f32 * d[i]).to_bits());
    }
}

#[test]
fn directions_are_standard_normal_windows_and_deterministic() {
    let p = 14_312;
    let a = direction(p, 1234);
    let b = direction(p, 1234);
    assert_eq!(a.as_ptr(), b.as_ptr());
    assert_ne!(direction(p, 1235).as_ptr(), a.as_ptr());
    let n = p as f64;
    let mean = a.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
    let var = a.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / n - mean * mean;
    assert!(mean.abs() < 5.0 / n.sqrt(), "mean {mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "var {var}");
    let id = noise_identity();
    assert_eq!(id["len"], NOISE_LEN);
    assert_eq!(id, noise_identity());
    assert!(id["fingerprint"].as_str().unwrap().len() > 64);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn incremental_and_root_rebuilds_are_bit_identical(
        seeds in proptest::collection::vec(any::<u32>(), 1..9),
        mags in proptest::collection::vec(-2.0f32..2.0, 9),
        split in 0usize..9,
        sizes in prop_oneof![Just(vec![6usize, 128, 64, 32, 1]), Just(vec![28, 128, 64, 32, 8]), Just(vec![3, 5, 2])],
    ) {
        let s = MlpShape::new(&sizes, Activation::Relu).unwrap();
        let chain: Vec<Mutation> = seeds.iter().zip(&mags).map(|(&sd, &m)| Mutation::new(sd, m)).collect();
        let split = split.min(chain.len());
        let mut root = vec![0.0f32; s.num_params()];
        build_policy(&s, &chain, &mut root).unwrap();
        // A cached prefix, then the rest applied one by one.
        let mut inc = vec![0.0f32; s.num_params()];
        build_policy(&s, &chain[..split.max(1)], &mut inc).unwrap();
        for &m in &chain[split.max(1)..] {
            apply_mutation(&s, &mut inc, m).unwrap();
        }
        prop_assert_eq!(bits(&inc), bits(&root));
        // A child written beside its parent agrees too.
        if chain.len() >= 2 {
            let mut parent = vec![0.0f32; s.num_params()];
            build_policy(&s, &chain[..chain.len() - 1], &mut parent).unwrap();
            let mut child = vec![0.0f32; s.num_params()];
            mutate_into(&s, &parent, *chain.last().unwrap(), &mut child).unwrap();
            prop_assert_eq!(bits(&child), bits(&root));
        }
    }
}
