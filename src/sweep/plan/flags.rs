//! The sweep flags with a grammar of their own: `--param KEY=V1,V2`, `--set
//! ALGO.KEY=V1,V2|ENV.steps=N` and `--shard I/N`.

use crate::algos::{Algo, RawSettings};
use crate::envs::registry::{self, parse_param};
use crate::sweep::*;

/// Parses `KEY=V1,V2` into the key and its values.
pub(super) fn parse_param_grid(kv: &str) -> Result<(String, Vec<f64>), SweepError> {
    let (k, vs) = kv
        .split_once('=')
        .ok_or_else(|| SweepError::Bad(format!("--param {kv}: expected KEY=V1,V2")))?;
    let mut values: Vec<f64> = Vec::new();
    for v in vs.split(',') {
        let (_, x) = parse_param("sweep", &format!("{k}={v}"))?;
        if values.contains(&x) {
            return Err(SweepError::Bad(format!(
                "--param {kv}: value {} is listed twice",
                crate::number_text::shortest(x)
            )));
        }
        values.push(x);
    }
    Ok((k.trim().to_string(), values))
}

/// One `--set ALGO.KEY=V1,V2`: a grid over an algorithm flag.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct AlgoSet {
    pub(super) algo: Algo,
    pub(super) flag: &'static str,
    pub(super) values: Vec<String>,
}

/// What `--set` entries say: algorithm-flag grids, and task budgets (`ENV.steps=N`).
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Sets {
    pub(super) algo: Vec<AlgoSet>,
    pub(super) steps: Vec<(&'static str, u64)>,
}

/// Parses the `--set` entries: `ALGO.KEY=V1,V2` (KEY a flag of ALGO, `_` or `-`) or
/// `ENV.steps=N` (N as `--steps` takes it).
pub(super) fn parse_sets(entries: &[String]) -> Result<Sets, SweepError> {
    let mut sets = Sets::default();
    for entry in entries {
        let bad = |why: String| SweepError::Bad(format!("--set {entry}: {why}"));
        let (target, values) = entry
            .split_once('=')
            .ok_or_else(|| bad("expected ALGO.KEY=V1,V2 or ENV.steps=N".into()))?;
        let (owner, key) = target
            .split_once('.')
            .ok_or_else(|| bad("expected ALGO.KEY=V1,V2 or ENV.steps=N".into()))?;
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(|v| v.is_empty()) {
            return Err(bad("an empty value".into()));
        }
        for (i, v) in values.iter().enumerate() {
            if values[..i].contains(v) {
                return Err(bad(format!("value {v} is listed twice")));
            }
        }
        if let Some(algo) = Algo::parse(owner) {
            let flag_name = key.replace('_', "-");
            let Some((def, _)) = crate::algos::registry::all_flags()
                .into_iter()
                .find(|(d, algos)| d.flag == flag_name && algos.contains(&algo.name()))
            else {
                return Err(bad(format!("`{key}` is not a flag of {}", algo.name())));
            };
            if sets.algo.iter().any(|s| s.algo == algo && s.flag == def.flag) {
                return Err(bad(format!("{}.{} is set twice", algo.name(), def.flag)));
            }
            sets.algo.push(AlgoSet { algo, flag: def.flag, values });
        } else if let Ok(spec) = registry::find(owner) {
            if key != "steps" {
                return Err(bad("a task takes only `steps` here (its parameters: --param)".into()));
            }
            let [value] = &values[..] else {
                return Err(bad("a task has one budget".into()));
            };
            let steps = parse_budget(value).map_err(|e| bad(e.to_string()))?;
            if sets.steps.iter().any(|(e, _)| *e == spec.name) {
                return Err(bad(format!("{}.steps is set twice", spec.name)));
            }
            sets.steps.push((spec.name, steps));
        } else {
            return Err(bad(format!("`{owner}` is neither an algorithm nor a task")));
        }
    }
    Ok(sets)
}

/// The preset setting `g` under the `--set` grids of its algorithm: the cartesian product,
/// in the order the grids were given (a grid's value replaces the preset's).
pub(super) fn expand_sets(g: &GridSetting, sets: &[AlgoSet]) -> Vec<RawSettings> {
    let mut out = vec![g.settings.clone()];
    for set in sets.iter().filter(|s| s.algo == g.algo) {
        out = out
            .into_iter()
            .flat_map(|base| {
                set.values.iter().map(move |v| {
                    let mut s = base.clone();
                    s.set(set.flag, v);
                    s
                })
            })
            .collect();
    }
    out
}

/// Parses `I/N` for `--shard`: the runs whose index is congruent to I mod N.
pub(crate) fn parse_shard(s: &str) -> Result<(usize, usize), SweepError> {
    let bad = || SweepError::Bad(format!("--shard {s}: expected I/N with 0 <= I < N"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("x").is_err());
        assert!(parse_shard("0/0").is_err());
    }

    #[test]
    fn param_grids_parse() {
        assert_eq!(
            parse_param_grid("power=0.0015,0.002").unwrap(),
            ("power".into(), vec![0.0015, 0.002])
        );
        assert!(parse_param_grid("power").is_err());
        assert!(parse_param_grid("power=a,b").is_err());
    }
}
