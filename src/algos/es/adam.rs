//! Adam (Kingma and Ba 2015) as the starter's `optimizers.Adam`: the bias correction
//! folded into the step size, a = lr sqrt(1 - beta2^t) / (1 - beta1^t), and
//! step = -a m / (sqrt(v) + eps). Moments in f64; the parameters stay f32.

use serde::{Deserialize, Serialize};

pub(crate) const BETA1: f64 = 0.9;
pub(crate) const BETA2: f64 = 0.999;
pub(crate) const EPSILON: f64 = 1e-8;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Adam {
    learning_rate: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: u64,
}

impl Adam {
    /// Whether saved moments fit parameters of `dim`.
    pub(crate) fn check_dim(&self, dim: usize) -> Result<(), String> {
        if self.m.len() != dim || self.v.len() != dim {
            return Err(format!(
                "Adam moments of {} and {} for {dim} parameters",
                self.m.len(),
                self.v.len()
            ));
        }
        Ok(())
    }

    pub(crate) fn new(dim: usize, learning_rate: f64) -> Self {
        Adam { learning_rate, m: vec![0.0; dim], v: vec![0.0; dim], t: 0 }
    }

    /// Steps taken so far.
    pub(crate) fn steps(&self) -> u64 {
        self.t
    }

    /// One descent step of `theta` along the gradient `g`.
    pub(crate) fn step(&mut self, theta: &mut [f32], g: &[f64]) {
        self.t += 1;
        let t = self.t as i32;
        let a = self.learning_rate * (1.0 - BETA2.powi(t)).sqrt() / (1.0 - BETA1.powi(t));
        for (((th, &gj), m), v) in theta.iter_mut().zip(g).zip(&mut self.m).zip(&mut self.v) {
            *m = BETA1 * *m + (1.0 - BETA1) * gj;
            *v = BETA2 * *v + (1.0 - BETA2) * gj * gj;
            *th = (f64::from(*th) - a * *m / (v.sqrt() + EPSILON)) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_step_moves_each_coordinate_by_the_step_size_against_the_sign() {
        // t = 1: m = 0.1 g, v = 0.001 g^2, a = lr sqrt(0.001) / 0.1, so the step is
        // lr g / (|g| + eps / sqrt(0.001)) ~ lr sign(g).
        let mut adam = Adam::new(3, 0.01);
        let mut theta = [1.0f32, -2.0, 0.5];
        adam.step(&mut theta, &[4.0, -0.25, 0.0]);
        let expect = |t0: f64, g: f64| {
            let a = 0.01 * (1.0f64 - 0.999).sqrt() / (1.0 - 0.9);
            (t0 - a * (0.1 * g) / ((0.001 * g * g).sqrt() + 1e-8)) as f32
        };
        assert_eq!(theta, [expect(1.0, 4.0), expect(-2.0, -0.25), 0.5]);
        assert!((theta[0] - 0.99).abs() < 1e-6 && (theta[1] + 1.99).abs() < 1e-6);
        assert_eq!(adam.steps(), 1);
    }

    #[test]
    fn a_constant_gradient_keeps_the_step_at_the_step_size() {
        // With g constant the bias-corrected m / sqrt(v) is exactly sign(g) each step.
        let mut adam = Adam::new(1, 0.05);
        let mut theta = [0.0f32];
        for _ in 0..10 {
            adam.step(&mut theta, &[2.0]);
        }
        assert!((f64::from(theta[0]) + 0.5).abs() < 1e-5, "{}", theta[0]);
    }
}
