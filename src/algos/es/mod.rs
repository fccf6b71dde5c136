//! What the ES family (OpenAI-ES, novelty search) shares: the antithetic perturbations
//! and their episodes ([`perturbation`]), centred ranks, Adam, the one update step both
//! take ([`antithetic_step`]), the search loop around it ([`search`]) and their common
//! limits. Each algorithm's folder keeps what is its own: how it weights a perturbation,
//! its state and what it does between generations.

mod adam;
pub(crate) mod perturbation;
mod ranks;
pub(crate) mod search;

pub(crate) use adam::Adam;
pub(crate) use ranks::centred_ranks;

use crate::policy::direction;

/// The most antithetic pairs a generation may have (`--pairs`).
pub(crate) const MAX_PAIRS: usize = 500_000;

/// `shared es_step_settings;`: the settings of the update both ES algorithms take
/// (pairs, Adam's step size, weight decay), declared once.
macro_rules! es_step_settings {
    (@append $head:tt [$($done:tt)*] $($rest:tt)*) => {
        $crate::algos::settings::algo_settings! {
            @munch $head [$($done)*
                pairs: usize = |_| 50, flag "pairs",
                    label $crate::algos::settings::Label::IfChanged("pairs"),
                    check $crate::algos::settings::Check::Count {
                        min: 1,
                        max: $crate::algos::es::MAX_PAIRS,
                    },
                    default_help "50 (100 episodes a generation)",
                    help "ES antithetic pairs per generation.";
                learning_rate: f64 = |_| 0.01, flag "learning-rate",
                    label $crate::algos::settings::Label::IfChanged("lr"),
                    check $crate::algos::settings::Check::Positive, default_help "0.01",
                    help "ES Adam step size.";
                weight_decay: f64 = |_| 0.005, flag "weight-decay",
                    label $crate::algos::settings::Label::IfChanged("wd"),
                    check $crate::algos::settings::Check::NonNegative,
                    default_help "0.005 (the starter's l2coeff)",
                    help "ES weight decay: the coefficient of theta added to the negated estimate.";
            ] $($rest)*
        }
    };
}
pub(crate) use es_step_settings;

/// One Adam step of `theta` (`np` parameters) along -g + weight_decay theta, where
/// g = sum_i (w+_i - w-_i) eps_i / (2n): `weights` holds each pair's two episodes'
/// weights in seed order (centred ranks of the returns for OpenAI-ES, of novelty and
/// reward for novelty search), eps_i the direction of `seeds[i]`.
pub(crate) fn antithetic_step(
    theta: &mut [f32],
    adam: &mut Adam,
    seeds: &[u32],
    weights: &[f64],
    weight_decay: f64,
    np: usize,
) {
    let mut g = vec![0.0f64; np];
    for (i, &seed) in seeds.iter().enumerate() {
        let w = weights[2 * i] - weights[2 * i + 1];
        for (gj, &d) in g.iter_mut().zip(direction(np, seed)) {
            *gj += w * f64::from(d);
        }
    }
    let n = weights.len() as f64;
    for (gj, &t) in g.iter_mut().zip(theta.iter()) {
        // The starter's `-g + l2coeff * theta`: Adam descends it.
        *gj = -*gj / n + weight_decay * f64::from(t);
    }
    adam.step(theta, &g);
}
