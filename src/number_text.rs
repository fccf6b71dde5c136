//! Numbers as labels and messages show them: Rust's shortest round-trip form (`0.002`,
//! `1.5`), or its exponent form (`1e-300`, `1e300`) when the plain form would be longer
//! than 12 characters. Either parses back to the same value, and no accepted value gives a
//! file name or an error line hundreds of digits long.

/// The text of `v` in labels and messages.
pub(crate) fn shortest(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 12 { format!("{v:e}") } else { plain }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_values_stay_plain_and_extreme_ones_take_the_exponent() {
        for (v, text) in [
            (0.002, "0.002"),
            (0.0025, "0.0025"),
            (1.5, "1.5"),
            (1000.0, "1000"),
            (1e-300, "1e-300"),
            (1e300, "1e300"),
            (-2.5e-20, "-2.5e-20"),
        ] {
            assert_eq!(shortest(v), text);
            assert_eq!(shortest(v).parse::<f64>().unwrap(), v, "round trip of {text}");
        }
    }
}
