//! Hidden-layer activations.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// The authors' code (garage's DeterministicMLPPolicy default).
    Relu,
    /// The paper's text, and TRPO's Gaussian MLP.
    Tanh,
}

impl Activation {
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
        }
    }

    /// Applies the activation in place. ReLU keeps a NaN a NaN (it is not hidden as 0).
    #[inline]
    pub fn apply(self, xs: &mut [f32]) {
        match self {
            Activation::Relu => {
                for x in xs.iter_mut() {
                    // A select, not a branch: vectorises; NaN stays NaN.
                    *x = if *x < 0.0 { 0.0 } else { *x };
                }
            }
            Activation::Tanh => {
                for x in xs.iter_mut() {
                    *x = x.tanh();
                }
            }
        }
    }

    /// The derivative f'(z) written through the output a = f(z): ReLU 1 if a > 0 else 0,
    /// tanh 1 - a^2. Multiplies `dz` by it in place (the forward-mode chain rule).
    #[inline]
    pub fn chain(self, a: &[f32], dz: &mut [f32]) {
        match self {
            Activation::Relu => {
                for (d, &y) in dz.iter_mut().zip(a) {
                    *d = if y > 0.0 { *d } else { 0.0 };
                }
            }
            Activation::Tanh => {
                for (d, &y) in dz.iter_mut().zip(a) {
                    *d *= 1.0 - y * y;
                }
            }
        }
    }
}

/// The output layer's activation (always tanh: actions lie in [-1, 1]).
pub const OUTPUT_ACTIVATION: Activation = Activation::Tanh;
