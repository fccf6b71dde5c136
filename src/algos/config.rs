//! Each algorithm's hyperparameters as its own checked type (the linfa pattern), declared
//! once per setting with [`algo_settings!`](super::settings) in the algorithm's folder
//! (`deep_ga/config.rs`, `trpo/config.rs`, ...): the line gives the flag, the default
//! per task family, the check, the label rule and the `--help` text, and the parser, the
//! config label and the record's `config` keys follow from it. This file gathers them
//! where callers find them, with the limits they share.

pub use super::deep_ga::config::{DeepGaConfig, MAX_POPULATION};
pub use super::registry::{ALGO_NAMES, Algo, AlgoConfig};
pub use super::trpo::config::{MAX_TRPO_BATCH, TrpoConfig};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algos::settings::RawSettings;
    use crate::envs::Family;

    fn settings(pairs: &[(&str, &str)]) -> RawSettings {
        RawSettings::from_pairs(pairs)
    }

    #[test]
    fn labels_are_the_grid_settings_then_what_differs() {
        let m = AlgoConfig::new(Algo::Mctspo, Family::Classic, &RawSettings::new()).unwrap();
        assert_eq!(m.label(Family::Classic), "k0.5_a0.5_c1.414");
        let m = AlgoConfig::new(Algo::Mctspo, Family::Mujoco, &RawSettings::new()).unwrap();
        assert_eq!(m.label(Family::Mujoco), "k0.5_a0.5_c10");
        let s = settings(&[("q0", "neg-inf"), ("k", "0.3"), ("alpha", "0.3")]);
        let m = AlgoConfig::new(Algo::Mctspo, Family::Classic, &s).unwrap();
        assert_eq!(m.label(Family::Classic), "k0.3_a0.3_c1.414_q0neg-inf");
        let s = settings(&[("n-ca", "8"), ("hidden-activation", "tanh"), ("parallel-leaves", "4")]);
        let m = AlgoConfig::new(Algo::Mctspo, Family::Classic, &s).unwrap();
        assert_eq!(m.label(Family::Classic), "k0.5_a0.5_c1.414_nca8_acttanh_pl4");
        let g = AlgoConfig::new(Algo::DeepGa, Family::Classic, &settings(&[("population", "500")]))
            .unwrap();
        assert_eq!(g.label(Family::Classic), "p500");
        let g = AlgoConfig::new(
            Algo::DeepGa,
            Family::Classic,
            &settings(&[("truncation", "10"), ("episodes-per-eval", "5")]),
        )
        .unwrap();
        assert_eq!(g.label(Family::Classic), "p100_trunc10_epe5");
        let t =
            AlgoConfig::new(Algo::Trpo, Family::Mujoco, &settings(&[("max-kl", "1.0")])).unwrap();
        assert_eq!(t.label(Family::Mujoco), "kl1");
        // The MuJoCo default batch is not a change on MuJoCo, but is one on classic tasks.
        let t =
            AlgoConfig::new(Algo::Trpo, Family::Classic, &settings(&[("batch", "5000")])).unwrap();
        assert_eq!(t.label(Family::Classic), "kl0.1_batch5000");
        let k =
            AlgoConfig::new(Algo::Mctspo, Family::Classic, &settings(&[("k", "1e300")])).unwrap();
        assert_eq!(k.label(Family::Classic), "k1e300_a0.5_c1.414");
    }

    #[test]
    fn out_of_range_values_are_rejected() {
        let bad = |pairs: &[(&str, &str)], algo| {
            AlgoConfig::new(algo, Family::Classic, &settings(pairs)).is_err()
        };
        assert!(bad(&[("k", "0")], Algo::Mctspo));
        assert!(bad(&[("alpha", "1.5")], Algo::Mctspo));
        assert!(bad(&[("dmax", "NaN")], Algo::Mctspo));
        assert!(bad(&[("n-ca", "0")], Algo::Mctspo));
        assert!(bad(&[("n-ca", "100000000000")], Algo::Mctspo));
        assert!(bad(&[("population", "10")], Algo::Mctspo));
        assert!(bad(&[("elites", "30")], Algo::DeepGa));
        assert!(bad(&[("population", "10000000000")], Algo::DeepGa));
        assert!(bad(&[("truncation", "200")], Algo::DeepGa));
        assert!(bad(&[("gae-lambda", "1.5")], Algo::Trpo));
        assert!(!bad(&[("gae-lambda", "0")], Algo::Trpo));
    }

    #[test]
    fn a_flag_of_another_algorithm_is_named() {
        let e = AlgoConfig::new(Algo::Trpo, Family::Classic, &settings(&[("population", "30")]))
            .unwrap_err();
        assert_eq!(e.to_string(), "--population does not apply to --algo trpo");
        let e = AlgoConfig::new(Algo::Mctspo, Family::Classic, &settings(&[("max-kl", "1")]))
            .unwrap_err();
        assert_eq!(e.to_string(), "--max-kl does not apply to --algo mctspo");
    }

    #[test]
    fn a_record_config_reads_back_to_the_same_settings() {
        for (algo, pairs) in [
            (Algo::Mctspo, &[("k", "0.8"), ("alpha", "0.8"), ("q0", "neg-inf")][..]),
            (Algo::DeepGa, &[("population", "500"), ("hidden-activation", "tanh")][..]),
            (Algo::Trpo, &[("max-kl", "1.0"), ("batch", "2000")][..]),
        ] {
            for family in [Family::Classic, Family::Mujoco] {
                let c = AlgoConfig::new(algo, family, &settings(pairs)).unwrap();
                let back = AlgoConfig::from_record(algo, family, &c.to_json()).unwrap();
                assert_eq!(back, c);
            }
        }
    }

    #[test]
    fn json_keys_are_the_flag_names_with_underscores() {
        let m = AlgoConfig::new(Algo::Mctspo, Family::Classic, &RawSettings::new()).unwrap();
        let keys: Vec<String> = m.to_json().keys().cloned().collect();
        for k in ["k", "alpha", "c", "dmax", "n_ca", "q0", "hidden_activation", "parallel_leaves"] {
            assert!(keys.contains(&k.to_string()), "{k} in {keys:?}");
        }
    }
}
