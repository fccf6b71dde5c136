//! Conjugate gradient for A x = b with A symmetric positive definite, given only as a
//! product `v -> A v` (rllab's `krylov.cg`, docs/algorithms.md §5.4): p = r = b, x = 0; each
//! iteration z = A p, alpha = r.r / p.z, x += alpha p, r -= alpha z, p = r + (r'.r'/r.r) p;
//! stop after `iters` iterations or once r.r < `residual_tol`. Dot products are summed in
//! index order.

/// rllab's residual tolerance, compared with r.r.
pub const RESIDUAL_TOL: f64 = 1e-10;

/// The dot product of `a` and `b`.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves `A x = b` into `x`; returns the number of products of A taken. A zero `b`, or a
/// direction with p.A p not positive and finite (A not positive definite), stops early.
pub fn conjugate_gradient(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    b: &[f64],
    iters: usize,
    residual_tol: f64,
    x: &mut [f64],
) -> usize {
    let n = b.len();
    assert_eq!(x.len(), n);
    x.fill(0.0);
    let mut r = b.to_vec();
    let mut p = b.to_vec();
    let mut z = vec![0.0; n];
    let mut rdotr = dot(&r, &r);
    let mut products = 0;
    for _ in 0..iters {
        if rdotr == 0.0 {
            break;
        }
        apply(&p, &mut z);
        products += 1;
        let pz = dot(&p, &z);
        if !(pz.is_finite() && pz > 0.0) {
            break;
        }
        let alpha = rdotr / pz;
        for ((xi, ri), (pi, zi)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(&z)) {
            *xi += alpha * pi;
            *ri -= alpha * zi;
        }
        let new_rdotr = dot(&r, &r);
        let mu = new_rdotr / rdotr;
        for (pi, ri) in p.iter_mut().zip(&r) {
            *pi = ri + mu * *pi;
        }
        rdotr = new_rdotr;
        if rdotr < residual_tol {
            break;
        }
    }
    products
}
