//! Returns and advantages of a path as rllab's `process_samples` computes them
//! (docs/algorithms.md §5.2): delta_t = r_t + gamma b_(t+1) - b_t with b = 0 after the last step
//! (truncated paths too), A_t = sum_l (gamma lambda)^l delta_(t+l), R_t = sum_l gamma^l
//! r_(t+l); advantages standardised over the whole batch.

/// `out[t] = x[t] + gamma * out[t + 1]`, summed from the end.
pub(crate) fn discount_cumsum(x: &[f64], gamma: f64, out: &mut [f64]) {
    assert_eq!(x.len(), out.len());
    let mut acc = 0.0;
    for (o, v) in out.iter_mut().zip(x).rev() {
        acc = v + gamma * acc;
        *o = acc;
    }
}

/// Generalised advantage estimates of one path; `baseline[t]` is b(s_t).
pub(crate) fn gae_advantages(
    rewards: &[f64],
    baseline: &[f64],
    gamma: f64,
    lambda: f64,
    out: &mut [f64],
) {
    assert_eq!(rewards.len(), baseline.len());
    let n = rewards.len();
    for t in 0..n {
        let next = if t + 1 < n { baseline[t + 1] } else { 0.0 };
        out[t] = rewards[t] + gamma * next - baseline[t];
    }
    let mut acc = 0.0;
    for o in out[..n].iter_mut().rev() {
        acc = *o + gamma * lambda * acc;
        *o = acc;
    }
}

/// `(x - mean) / (std + 1e-8)` with the population standard deviation (numpy's default),
/// summed in index order.
pub(crate) fn standardize(x: &mut [f64]) {
    if x.is_empty() {
        return;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    let scale = 1.0 / (var.sqrt() + 1e-8);
    for v in x {
        *v = (*v - mean) * scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discounted_sums_match_the_definition() {
        let r = [1.0, -2.0, 0.5, 3.0];
        let mut out = [0.0; 4];
        discount_cumsum(&r, 0.9, &mut out);
        for (t, o) in out.iter().enumerate() {
            let direct: f64 = (t..4).map(|k| 0.9f64.powi((k - t) as i32) * r[k]).sum();
            assert!((o - direct).abs() < 1e-12);
        }
    }

    #[test]
    fn lambda_one_gives_return_minus_baseline() {
        // With lambda = 1 the deltas telescope: A_t = R_t - b_t (b = 0 after the end).
        let r = [0.3, -1.0, 2.0, 0.0, 1.5];
        let b = [0.7, 0.1, -0.4, 2.0, 0.9];
        let (mut a, mut ret) = ([0.0; 5], [0.0; 5]);
        gae_advantages(&r, &b, 0.99, 1.0, &mut a);
        discount_cumsum(&r, 0.99, &mut ret);
        for t in 0..5 {
            assert!((a[t] - (ret[t] - b[t])).abs() < 1e-12);
        }
        // lambda = 0 leaves the one-step deltas.
        gae_advantages(&r, &b, 0.99, 0.0, &mut a);
        assert!((a[1] - (r[1] + 0.99 * b[2] - b[1])).abs() < 1e-12);
        assert!((a[4] - (r[4] - b[4])).abs() < 1e-12);
    }

    #[test]
    fn standardised_values_have_zero_mean_unit_std() {
        let mut x = [1.0, 2.0, 4.0, 8.0, -3.0];
        standardize(&mut x);
        let m: f64 = x.iter().sum::<f64>() / 5.0;
        let v: f64 = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / 5.0;
        assert!(m.abs() < 1e-12 && (v - 1.0).abs() < 1e-6);
    }
}
