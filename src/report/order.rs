//! The one ordering every report uses: envs, algorithms and config labels.
//!
//! Envs follow the registry's canonical order (acrobot, mountain-car, bipedal-walker,
//! hopper, half-cheetah, ant), a parameterised label `env@k=v` right after its base;
//! algorithms go mctspo, deep-ga, trpo; config labels sort "naturally", numbers by value
//! (`p100` < `p500` < `p1000`, `kl0.1` < `kl1`). Names outside these lists come after the
//! known ones, alphabetically, so a report never depends on the order files were found.

use std::cmp::Ordering;

/// The task names in the registry's canonical order. Fixed here rather than read from
/// the registry so the reports do not depend on which tasks a build links in.
pub(crate) const ENV_ORDER: [&str; 6] =
    ["acrobot", "mountain-car", "bipedal-walker", "hopper", "half-cheetah", "ant"];

/// The algorithm families in report order: the order the algorithm configs list them.
pub(crate) use crate::algos::config::ALGO_NAMES as ALGO_ORDER;

fn rank(list: &[&str], name: &str) -> usize {
    list.iter().position(|n| *n == name).unwrap_or(list.len())
}

/// Orders env labels: base task by canonical rank (unknown bases after, by name), the bare
/// task before its parameterised labels, those by their parameter text.
pub(crate) fn cmp_env(a: &str, b: &str) -> Ordering {
    let (base_a, params_a) = a.split_once('@').map_or((a, None), |(b, p)| (b, Some(p)));
    let (base_b, params_b) = b.split_once('@').map_or((b, None), |(b, p)| (b, Some(p)));
    rank(&ENV_ORDER, base_a)
        .cmp(&rank(&ENV_ORDER, base_b))
        .then_with(|| base_a.cmp(base_b))
        .then_with(|| match (params_a, params_b) {
            (None, None) => Ordering::Equal,
            (None, Some(_)) => Ordering::Less,
            (Some(_), None) => Ordering::Greater,
            (Some(x), Some(y)) => cmp_natural(x, y),
        })
}

/// Orders algorithm names: mctspo, deep-ga, trpo, then anything else by name.
pub(crate) fn cmp_algo(a: &str, b: &str) -> Ordering {
    rank(&ALGO_ORDER, a).cmp(&rank(&ALGO_ORDER, b)).then_with(|| a.cmp(b))
}

/// Orders config labels naturally; see [`cmp_natural`].
pub(crate) fn cmp_config(a: &str, b: &str) -> Ordering {
    cmp_natural(a, b)
}

#[derive(Debug, PartialEq)]
enum Token<'a> {
    Text(&'a str),
    Number(&'a str),
}

/// Splits into runs of text and decimal numbers (`0.3`, `1000`; a dot only belongs to a
/// number when a digit follows it).
fn tokens(s: &str) -> Vec<Token<'_>> {
    let bytes = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let start = i;
        if bytes[i].is_ascii_digit() {
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            if i + 1 < bytes.len() && bytes[i] == b'.' && bytes[i + 1].is_ascii_digit() {
                i += 1;
                while i < bytes.len() && bytes[i].is_ascii_digit() {
                    i += 1;
                }
            }
            out.push(Token::Number(&s[start..i]));
        } else {
            while i < bytes.len() && !bytes[i].is_ascii_digit() {
                i += 1;
            }
            out.push(Token::Text(&s[start..i]));
        }
    }
    out
}

/// Natural order: token by token, numbers by value, text by bytes, a number before text,
/// a prefix first; equal-valued spellings (`1` and `1.0`) fall back to plain string order
/// so the order is total and consistent with string equality.
pub(crate) fn cmp_natural(a: &str, b: &str) -> Ordering {
    let (ta, tb) = (tokens(a), tokens(b));
    for (x, y) in ta.iter().zip(tb.iter()) {
        let o = match (x, y) {
            (Token::Number(p), Token::Number(q)) => {
                // Digit runs always parse; compare by value.
                let (p, q): (f64, f64) = (p.parse().unwrap_or(0.0), q.parse().unwrap_or(0.0));
                p.total_cmp(&q)
            }
            (Token::Text(p), Token::Text(q)) => p.cmp(q),
            (Token::Number(_), Token::Text(_)) => Ordering::Less,
            (Token::Text(_), Token::Number(_)) => Ordering::Greater,
        };
        if o != Ordering::Equal {
            return o;
        }
    }
    ta.len().cmp(&tb.len()).then_with(|| a.cmp(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(mut v: Vec<&str>, f: fn(&str, &str) -> Ordering) -> Vec<&str> {
        v.sort_by(|a, b| f(a, b));
        v
    }

    #[test]
    fn envs_follow_the_canonical_order_with_params_after_their_base() {
        let got = sorted(
            vec![
                "ant",
                "zebra",
                "mountain-car@power=0.002",
                "acrobot",
                "mountain-car",
                "mountain-car@power=0.0015",
                "hopper",
                "half-cheetah",
                "bipedal-walker",
            ],
            cmp_env,
        );
        assert_eq!(
            got,
            [
                "acrobot",
                "mountain-car",
                "mountain-car@power=0.0015",
                "mountain-car@power=0.002",
                "bipedal-walker",
                "hopper",
                "half-cheetah",
                "ant",
                "zebra"
            ]
        );
    }

    #[test]
    fn algos_and_configs() {
        assert_eq!(
            sorted(vec!["trpo", "ppo", "deep-ga", "mctspo"], cmp_algo),
            ["mctspo", "deep-ga", "trpo", "ppo"]
        );
        assert_eq!(sorted(vec!["p1000", "p100", "p500"], cmp_config), ["p100", "p500", "p1000"]);
        assert_eq!(sorted(vec!["kl1", "kl0.1"], cmp_config), ["kl0.1", "kl1"]);
        assert_eq!(
            sorted(
                vec![
                    "k0.8_a0.8_c1.414",
                    "k0.5_a0.5_c1.414_q0neg-inf",
                    "k0.3_a0.3_c1.414",
                    "k0.5_a0.5_c1.414",
                ],
                cmp_config
            ),
            [
                "k0.3_a0.3_c1.414",
                "k0.5_a0.5_c1.414",
                "k0.5_a0.5_c1.414_q0neg-inf",
                "k0.8_a0.8_c1.414"
            ]
        );
        // Total order: equal values spelled differently are still ordered, never equal.
        assert_ne!(cmp_natural("kl1", "kl1.0"), Ordering::Equal);
        assert_eq!(cmp_natural("kl1", "kl1"), Ordering::Equal);
    }
}
