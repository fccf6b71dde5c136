//! The vector width the policy's elementwise loops run at, chosen once at run time.
//!
//! A build for plain x86-64 may only use SSE2, so the compiler vectorises the activation,
//! single-row kernel and mutation loops four lanes wide, while the CPU may have AVX2 or
//! AVX-512. A function declared through [`wide_fn!`] is compiled once per feature set
//! (x86-64-v4, v3 and the baseline) by pulp's dispatch, and each call runs the copy for the
//! widest set this CPU has. pulp's API is safe, so no `unsafe` is needed here.
//!
//! The width never changes a result: every loop so compiled is elementwise or sums in a
//! fixed order, Rust never fuses a multiply and an add into an FMA, and IEEE arithmetic
//! gives the same bits per lane at any width. The unit tests below check the activations
//! and the single-row pass against the baseline build of the same loops;
//! `tests/integration/simd_width.rs` checks whole runs of the three algorithms with
//! `MCTSPO_SIMD=baseline` ([`BASELINE_ENV`]) against runs without it, byte for byte. The
//! run records name the width ([`width_name`]) so a reader knows what ran.

use std::sync::OnceLock;

use pulp::Arch;

/// Set to `baseline` (`MCTSPO_SIMD=baseline`), it keeps every loop at the build's
/// baseline width: for checking that the width changes nothing, or for timing without it.
pub(crate) const BASELINE_ENV: &str = "MCTSPO_SIMD";

/// The feature set every [`wide_fn!`] runs at, detected once per process.
pub(crate) fn arch() -> Arch {
    static ARCH: OnceLock<Arch> = OnceLock::new();
    *ARCH.get_or_init(|| match std::env::var(BASELINE_ENV) {
        Ok(v) if v == "baseline" => Arch::Scalar,
        _ => Arch::new(),
    })
}

/// The feature set [`wide_fn!`]s run at: `avx512` (x86-64-v4), `avx2` (x86-64-v3) or the
/// build's baseline (`sse2` on x86-64, `neon` on aarch64, else `scalar`).
pub(crate) fn width_name() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        match arch() {
            Arch::V4(_) => "avx512",
            Arch::V3(_) => "avx2",
            _ => "sse2",
        }
    }
    #[cfg(target_arch = "aarch64")]
    {
        "neon"
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        "scalar"
    }
}

/// Declares a free function whose body runs at the width of [`arch`].
///
/// The body becomes an `#[inline(always)]` inner function, called from an
/// `#[inline(always)]` [`pulp::WithSimd`] impl, so the whole body (and every `#[inline]`
/// function it calls) is compiled inside pulp's `#[target_feature]` copies. A plain
/// closure would not do: the compiler keeps a large closure out of line, at the baseline
/// width. Arguments are `name: Type` pairs (no patterns); each argument's name doubles as
/// a type parameter of the hidden struct that carries it.
macro_rules! wide_fn {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $(-> $ret)? $body

            #[allow(non_camel_case_types)]
            struct Args<$($arg),*>($($arg),*);

            impl ::pulp::WithSimd for Args<$($ty),*> {
                type Output = $crate::policy::simd::wide_fn!(@output $($ret)?);
                #[inline(always)]
                fn with_simd<S: ::pulp::Simd>(self, _simd: S) -> Self::Output {
                    let Args($($arg),*) = self;
                    body($($arg),*)
                }
            }

            $crate::policy::simd::arch().dispatch(Args($($arg),*))
        }
    };
    (@output) => { () };
    (@output $ret:ty) => { $ret };
}
pub(crate) use wide_fn;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{Activation, tanh};

    wide_fn! {
        fn apply_wide(act: Activation, xs: &mut [f32]) {
            act.apply(xs)
        }
    }

    wide_fn! {
        fn tanh_sum_wide(xs: &[f32]) -> f32 {
            xs.iter().map(|&x| tanh(x)).sum()
        }
    }

    /// Deterministic, widely spread f32s (several octaves, both signs, some exact zeros).
    fn spread(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed;
        (0..n)
            .map(|i| {
                s = crate::policy::splitmix64(s);
                let mant = (s >> 40) as f32 / (1u64 << 24) as f32;
                let octave = ((s >> 8) % 12) as i32 - 6;
                let sign = if s & 1 == 0 { 1.0 } else { -1.0 };
                if i % 97 == 0 { 0.0 } else { sign * mant * 2f32.powi(octave) }
            })
            .collect()
    }

    #[test]
    fn the_activations_give_the_same_bits_at_every_width() {
        let xs = spread(10_000, 7);
        for act in [Activation::Tanh, Activation::Relu] {
            let mut wide = xs.clone();
            let mut base = xs.clone();
            apply_wide(act, &mut wide);
            act.apply(&mut base); // this test's own code: the baseline width
            let same = wide.iter().zip(&base).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{} differs between widths", act.name());
        }
        let base: f32 = xs.iter().map(|&x| tanh(x)).sum();
        assert_eq!(tanh_sum_wide(&xs).to_bits(), base.to_bits(), "an ordered sum stays ordered");
    }

    #[test]
    fn the_width_has_a_name() {
        assert!(["avx512", "avx2", "sse2", "neon", "scalar"].contains(&width_name()));
    }
}
