//! The MLP's layer sizes and the flat parameter layout.
//!
//! Parameters are one flat f32 vector `W0, b0, W1, b1, ...`. Layer `l` maps `fan_in`
//! inputs to `fan_out` outputs as `y = f(x·W + b)`, with `W` of shape `(fan_in, fan_out)`
//! stored row-major (garage's layout): `W[i][j]` is at `w_offset + i * fan_out + j`.
//! Hidden layers use the configured activation, the output layer always tanh.

use super::Activation;
use super::error::PolicyError;
use super::noise::NOISE_LEN;

/// The paper's hidden sizes (docs/design.md §2).
pub const PAPER_HIDDEN: [usize; 3] = [128, 64, 32];

/// Where one layer's weights and biases live in the flat vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerSpec {
    /// Inputs.
    pub fan_in: usize,
    /// Outputs.
    pub fan_out: usize,
    /// Offset of `W[0][0]`; the weights span `fan_in * fan_out` entries.
    pub(crate) w_offset: usize,
    /// Offset of `b[0]`, right after the weights; the biases span `fan_out` entries.
    pub b_offset: usize,
}

impl LayerSpec {
    /// The weights' range within the parameters.
    pub fn weights(&self) -> std::ops::Range<usize> {
        self.w_offset..self.w_offset + self.fan_in * self.fan_out
    }
    /// The biases' range within the parameters.
    pub fn biases(&self) -> std::ops::Range<usize> {
        self.b_offset..self.b_offset + self.fan_out
    }
    /// Index of `W[i][j]` in the flat vector.
    pub fn w_index(&self, i: usize, j: usize) -> usize {
        self.w_offset + i * self.fan_out + j
    }
}

/// Layer sizes `[obs, h1, ..., act]` and the hidden activation of a deterministic MLP.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MlpShape {
    sizes: Vec<usize>,
    hidden: Activation,
    layers: Vec<LayerSpec>,
    num_params: usize,
}

impl MlpShape {
    /// `sizes` = `[input, hidden..., output]`, at least two entries, all positive.
    pub fn new(sizes: &[usize], hidden: Activation) -> Result<Self, PolicyError> {
        if sizes.len() < 2 {
            return Err(PolicyError::TooFewLayers { sizes: sizes.to_vec() });
        }
        if sizes.contains(&0) {
            return Err(PolicyError::EmptyLayer { sizes: sizes.to_vec() });
        }
        let mut layers = Vec::with_capacity(sizes.len() - 1);
        let mut offset = 0;
        for pair in sizes.windows(2) {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let w_offset = offset;
            let b_offset = w_offset + fan_in * fan_out;
            offset = b_offset + fan_out;
            layers.push(LayerSpec { fan_in, fan_out, w_offset, b_offset });
        }
        if offset > NOISE_LEN {
            return Err(PolicyError::TooManyParams { got: offset, max: NOISE_LEN });
        }
        Ok(MlpShape { sizes: sizes.to_vec(), hidden, layers, num_params: offset })
    }

    /// The paper's network: `obs -> 128 -> 64 -> 32 -> act`.
    pub fn paper(obs_dim: usize, act_dim: usize, hidden: Activation) -> Result<Self, PolicyError> {
        let mut sizes = vec![obs_dim];
        sizes.extend_from_slice(&PAPER_HIDDEN);
        sizes.push(act_dim);
        Self::new(&sizes, hidden)
    }

    /// Layer sizes, input to output.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }
    /// The hidden layers' activation.
    pub fn hidden(&self) -> Activation {
        self.hidden
    }
    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.sizes[0]
    }
    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }
    pub(crate) fn num_layers(&self) -> usize {
        self.layers.len()
    }
    /// Every layer, input side first.
    pub fn layers(&self) -> &[LayerSpec] {
        &self.layers
    }
    /// Layer `l`.
    pub fn layer(&self, l: usize) -> &LayerSpec {
        &self.layers[l]
    }
    /// Total number of weights and biases.
    pub fn num_params(&self) -> usize {
        self.num_params
    }
    /// The widest layer (input and output included): the scratch width a pass needs.
    pub(crate) fn max_width(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }
    /// Multiply-adds of the matrix products for one input row.
    pub(crate) fn macs_per_row(&self) -> usize {
        self.layers.iter().map(|l| l.fan_in * l.fan_out).sum()
    }
    /// FLOPs of one forward row as docs/design.md §4 counts them: 2 x the multiply-adds.
    pub(crate) fn flops_per_row(&self) -> usize {
        2 * self.macs_per_row()
    }
    /// `"6-128-64-32-1 relu/tanh"`.
    pub fn label(&self) -> String {
        let s: Vec<String> = self.sizes.iter().map(|n| n.to_string()).collect();
        format!("{} {}/tanh", s.join("-"), self.hidden.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_are_contiguous_and_ordered() {
        let s = MlpShape::new(&[3, 4, 2], Activation::Relu).unwrap();
        let l0 = s.layer(0);
        let l1 = s.layer(1);
        assert_eq!((l0.w_offset, l0.b_offset), (0, 12));
        assert_eq!((l1.w_offset, l1.b_offset), (16, 24));
        assert_eq!(s.num_params(), 26);
        assert_eq!(l1.w_index(3, 1), 16 + 3 * 2 + 1);
        assert_eq!(s.macs_per_row(), 12 + 8);
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(matches!(
            MlpShape::new(&[3], Activation::Relu),
            Err(PolicyError::TooFewLayers { .. })
        ));
        assert!(matches!(
            MlpShape::new(&[3, 0, 1], Activation::Relu),
            Err(PolicyError::EmptyLayer { .. })
        ));
    }
}
