//! Hidden-layer activations.

/// A hidden layer's activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// The authors' code (garage's DeterministicMLPPolicy default).
    Relu,
    /// The paper's text, and TRPO's Gaussian MLP.
    Tanh,
}

impl Activation {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
        }
    }

    /// Applies the activation in place. ReLU keeps a NaN a NaN (it is not hidden as 0).
    #[inline]
    pub(crate) fn apply(self, xs: &mut [f32]) {
        match self {
            Activation::Relu => {
                for x in xs.iter_mut() {
                    // A select, not a branch: vectorises; NaN stays NaN.
                    *x = if *x < 0.0 { 0.0 } else { *x };
                }
            }
            Activation::Tanh => {
                for x in xs.iter_mut() {
                    *x = tanh(*x);
                }
            }
        }
    }

    /// f'(z) at one output a = f(z): ReLU 1 if a > 0 else 0, tanh 1 - a^2 (the same
    /// arithmetic as [`Activation::chain`]).
    #[inline(always)]
    pub(crate) fn derivative_at(self, a: f32) -> f32 {
        match self {
            Activation::Relu => {
                if a > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Activation::Tanh => 1.0 - a * a,
        }
    }

    /// The derivative f'(z) written through the output a = f(z): ReLU 1 if a > 0 else 0,
    /// tanh 1 - a^2. Multiplies `dz` by it in place (the forward-mode chain rule).
    #[inline]
    pub(crate) fn chain(self, a: &[f32], dz: &mut [f32]) {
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

/// `tanh` in plain f32 arithmetic (no libm call, no branch), so the compiler vectorises it
/// and it gives the same bits on every machine. Accurate to a few ulp (tested against f64).
///
/// `tanh|x| = -e / (2 + e)` with `e = expm1(-2|x|)`; `expm1(y) = 2^k (expm1(r) + 1) - 1`
/// with `y = k ln2 + r`, `|r| <= ln2/2`, and `expm1(r)` from its Taylor series to r^8
/// (truncation below 1e-9 relative). `|x|` is capped at 9, where tanh is 1 in f32.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_145_75; // few mantissa bits: k * LN2_HI is exact
    const LN2_LO: f32 = 1.428_606_8e-6;
    const INV_LN2: f32 = std::f32::consts::LOG2_E;
    const ROUND: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer
    let a = x.abs();
    let a = if a > 9.0 { 9.0 } else { a }; // a NaN stays NaN
    let y = -2.0 * a;
    let shifted = y * INV_LN2 + ROUND; // = ROUND + k exactly, k = round(y / ln2)
    let kf = shifted - ROUND;
    let r = (y - kf * LN2_HI) - kf * LN2_LO;
    let p = r + r
        * r
        * (0.5
            + r * (1.0 / 6.0
                + r * (1.0 / 24.0
                    + r * (1.0 / 120.0
                        + r * (1.0 / 720.0 + r * (1.0 / 5040.0 + r * (1.0 / 40320.0)))))));
    // 2^k from k's bits (integer ops only, so the loop vectorises): k = bits - bits(ROUND).
    let k = shifted.to_bits().wrapping_sub(ROUND.to_bits());
    let two_k = f32::from_bits(k.wrapping_add(127) << 23);
    let e = two_k * p + (two_k - 1.0);
    let t = -e / (2.0 + e);
    t.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f32, b: f32) -> u32 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
    }

    #[test]
    fn tanh_is_accurate_to_a_few_ulp() {
        let mut worst = 0u32;
        let mut worst_abs = 0.0f64;
        let n = 400_000;
        for i in 0..=n {
            let x = -12.0 + 24.0 * i as f32 / n as f32;
            let want = f64::from(x).tanh();
            let got = tanh(x);
            worst_abs = worst_abs.max((f64::from(got) - want).abs());
            worst = worst.max(ulps(got, want as f32));
        }
        // Tiny arguments, where tanh x ~ x.
        for e in -40..0 {
            for m in [1.0f32, 1.37, 1.99] {
                let x = m * 2f32.powi(e);
                for x in [x, -x] {
                    worst = worst.max(ulps(tanh(x), f64::from(x).tanh() as f32));
                }
            }
        }
        assert!(worst <= 4, "worst {worst} ulp");
        assert!(worst_abs <= 2e-7, "worst abs {worst_abs}");
        assert_eq!(tanh(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
        assert!(tanh(f32::NAN).is_nan());
        assert!((-1.0..=1.0).contains(&tanh(8.5)));
        println!("worst {worst} ulp, abs {worst_abs:e}");
    }
}
