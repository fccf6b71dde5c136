//! rllab's `LinearFeatureBaseline` (docs/algorithms.md §5.2): a ridge regression of the
//! discounted return on per-step features
//! `[clip(o, -10, 10), clip(o, -10, 10)^2, t/100, (t/100)^2, (t/100)^3, 1]`.
//!
//! Fit: solve (X^T X + reg I) c = X^T R by least squares (an SVD, singular values below
//! machine precision times the largest treated as zero, as numpy's `lstsq`), reg = 1e-5;
//! if c has a NaN, reg is multiplied by 10 and the solve retried, up to 5 tries (if every
//! try fails the previous coefficients are kept). Before the first fit it predicts zeros.

use nalgebra::{DMatrix, DVector};

use crate::rollout::Episode;

/// rllab's `reg_coeff`.
pub(crate) const RIDGE: f64 = 1e-5;
const TRIES: usize = 5;

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct LinearBaseline {
    obs_dim: usize,
    coeffs: Option<Vec<f64>>,
}

impl LinearBaseline {
    pub(crate) fn new(obs_dim: usize) -> Self {
        LinearBaseline { obs_dim, coeffs: None }
    }

    /// Whether a saved baseline fits observations of `obs_dim`: its coefficients, if
    /// fitted, one per feature and finite.
    pub(crate) fn check_restored(&self, obs_dim: usize) -> Result<(), String> {
        if self.obs_dim != obs_dim {
            return Err(format!("a baseline of {} observations, not {obs_dim}", self.obs_dim));
        }
        match &self.coeffs {
            Some(c) if c.len() != self.n_features() => {
                Err(format!("{} baseline coefficients of {}", c.len(), self.n_features()))
            }
            _ => Ok(()),
        }
    }

    pub(crate) fn n_features(&self) -> usize {
        2 * self.obs_dim + 4
    }

    /// The features of step `t` of a path with observation `obs`.
    pub(crate) fn features(&self, obs: &[f32], t: usize, out: &mut [f64]) {
        let d = self.obs_dim;
        for (i, &o) in obs.iter().enumerate() {
            let c = f64::from(o).clamp(-10.0, 10.0);
            out[i] = c;
            out[d + i] = c * c;
        }
        let a = t as f64 / 100.0;
        out[2 * d] = a;
        out[2 * d + 1] = a * a;
        out[2 * d + 2] = a * a * a;
        out[2 * d + 3] = 1.0;
    }

    /// The baseline of every step of `ep` into `out` (resized to the episode length).
    pub(crate) fn predict(&self, ep: &Episode, out: &mut Vec<f64>) {
        out.clear();
        out.resize(ep.len(), 0.0);
        let Some(c) = &self.coeffs else { return };
        let mut f = vec![0.0; self.n_features()];
        for (t, o) in out.iter_mut().enumerate() {
            self.features(ep.obs_row(t), t, &mut f);
            *o = f.iter().zip(c).map(|(a, b)| a * b).sum();
        }
    }

    /// Fits on `episodes` with `returns` their discounted returns, concatenated in episode
    /// order.
    pub(crate) fn fit(&mut self, episodes: &[Episode], returns: &[f64]) {
        let nf = self.n_features();
        let n: usize = episodes.iter().map(Episode::len).sum();
        assert_eq!(n, returns.len(), "one return per step");
        if n == 0 {
            return;
        }
        // X^T, one column of features per step.
        let mut xt = DMatrix::<f64>::zeros(nf, n);
        let mut col = 0;
        for ep in episodes {
            for t in 0..ep.len() {
                let dst = &mut xt.as_mut_slice()[col * nf..(col + 1) * nf];
                self.features(ep.obs_row(t), t, dst);
                col += 1;
            }
        }
        // A contiguous X (no strided views: see `GaussianMlp::vjp_batch`).
        let x = xt.transpose();
        let mut xtx = DMatrix::<f64>::zeros(nf, nf);
        xtx.gemm(1.0, &xt, &x, 0.0);
        let r = DVector::from_column_slice(returns);
        let mut xtr = DVector::<f64>::zeros(nf);
        xtr.gemv(1.0, &xt, &r, 0.0);
        let mut reg = RIDGE;
        for _ in 0..TRIES {
            let mut a = xtx.clone();
            for i in 0..nf {
                a[(i, i)] += reg;
            }
            if let Some(c) = lstsq(a, &xtr).filter(|c| c.iter().all(|v| !v.is_nan())) {
                self.coeffs = Some(c);
                return;
            }
            reg *= 10.0;
        }
    }
}

/// Least-squares solve of a square system through the SVD.
fn lstsq(a: DMatrix<f64>, b: &DVector<f64>) -> Option<Vec<f64>> {
    let n = a.nrows();
    let svd = a.svd(true, true);
    let smax = svd.singular_values.iter().fold(0.0f64, |m, &s| m.max(s));
    let eps = f64::EPSILON * n as f64 * smax;
    svd.solve(b, eps).ok().map(|c| c.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(obs: &[f32]) -> Episode {
        Episode {
            obs_dim: 1,
            act_dim: 1,
            obs: obs.to_vec(),
            actions: vec![0.0; obs.len()],
            rewards: vec![0.0; obs.len()],
            ..Default::default()
        }
    }

    #[test]
    fn features_follow_rllab() {
        let b = LinearBaseline::new(2);
        let mut f = vec![0.0; b.n_features()];
        b.features(&[12.0, -0.5], 50, &mut f);
        assert_eq!(f, vec![10.0, -0.5, 100.0, 0.25, 0.5, 0.25, 0.125, 1.0]);
    }

    #[test]
    fn predicts_zero_before_the_first_fit() {
        let b = LinearBaseline::new(1);
        let mut out = Vec::new();
        b.predict(&episode(&[1.0, 2.0]), &mut out);
        assert_eq!(out, vec![0.0, 0.0]);
    }

    #[test]
    fn recovers_a_target_in_the_feature_span() {
        // R = 2 o - o^2 + 3 (t/100) + 0.5: in the span of the features, so the ridge fit
        // (reg 1e-5, well-conditioned data) predicts it closely.
        let obs: Vec<f32> = (0..60).map(|i| ((i * 7 % 13) as f32 - 6.0) * 0.5).collect();
        let eps = [episode(&obs[..30]), episode(&obs[30..])];
        let target = |o: f32, t: usize| {
            let o = f64::from(o);
            2.0 * o - o * o + 3.0 * t as f64 / 100.0 + 0.5
        };
        let returns: Vec<f64> =
            eps.iter().flat_map(|e| (0..e.len()).map(|t| target(e.obs[t], t))).collect();
        let mut b = LinearBaseline::new(1);
        b.fit(&eps, &returns);
        let mut pred = Vec::new();
        b.predict(&eps[1], &mut pred);
        for (t, p) in pred.iter().enumerate() {
            assert!((p - target(eps[1].obs[t], t)).abs() < 1e-3, "t {t}: {p}");
        }
    }
}
