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
}
