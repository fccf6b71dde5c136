//! MCTSPO and Deep GA give exactly the curves and results of commit 2f83b43, the commit
//! before their hot spots (Deep GA's per-child parent pass, the UCB scan) were reworked:
//! `tests/data/parent-curves/` holds runs made by that commit's binary, rerun here with the
//! same flags. Wall times aside, every curve value and result must be the same bytes (but
//! MCTSPO's safe-mutation counts, which count work: it now computes fewer).

use std::path::{Path, PathBuf};

use serde_json::Value;

/// (directory under tests/data/parent-curves, flags after `run`).
const CASES: &[(&str, &[&str])] = &[
    (
        "ga-acrobot",
        &[
            "--env",
            "acrobot",
            "--algo",
            "deep-ga",
            "--population",
            "50",
            "--steps",
            "20000",
            "--seed",
            "1",
            "--threads",
            "2",
        ],
    ),
    (
        "ga-mountain-car",
        &[
            "--env",
            "mountain-car",
            "--algo",
            "deep-ga",
            "--population",
            "20",
            "--steps",
            "8000",
            "--seed",
            "3",
            "--threads",
            "1",
        ],
    ),
    (
        "mctspo-acrobot",
        &[
            "--env",
            "acrobot",
            "--param",
            "y_goal=1.0",
            "--algo",
            "mctspo",
            "--k",
            "0.8",
            "--alpha",
            "0.8",
            "--steps",
            "30000",
            "--seed",
            "2",
            "--threads",
            "1",
        ],
    ),
    (
        "mctspo-mountain-car",
        &[
            "--env",
            "mountain-car",
            "--param",
            "power=0.004",
            "--algo",
            "mctspo",
            "--parallel-leaves",
            "4",
            "--steps",
            "20000",
            "--seed",
            "0",
            "--threads",
            "2",
        ],
    ),
];

/// The record's fields that must match (those present in both records).
const RESULT_KEYS: &[&str] = &[
    "best_return",
    "best_policy",
    "env_steps",
    "episodes",
    "generations",
    "safe_mutations",
    "safe_mutation_failures",
    "safe_mutation_tries",
    "tree_nodes",
    "iterations",
    "param_cache_entries",
    "rebuild_fold_steps",
];

/// Result keys that count MCTSPO's safe mutations: work, which may only shrink, not what
/// the work gave.
const WORK_KEYS: &[&str] = &["safe_mutations", "safe_mutation_failures", "safe_mutation_tries"];

/// The one file under `dir` (recursively) whose name ends with `suffix`.
fn find(dir: &Path, suffix: &str) -> PathBuf {
    let mut stack = vec![dir.to_path_buf()];
    let mut found = Vec::new();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(suffix) {
                found.push(p);
            }
        }
    }
    assert_eq!(found.len(), 1, "one {suffix} under {}: {found:?}", dir.display());
    found.pop().unwrap()
}

/// The curve's columns other than the wall time, as text, row by row.
fn curve(csv: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = ["env_steps", "episodes", "best_return"]
        .iter()
        .map(|k| header.iter().position(|h| h == k).unwrap_or_else(|| panic!("{k} in {header:?}")))
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn mctspo_and_deep_ga_match_the_parent_commit() {
    let data = crate::support::repo_file("tests/data/parent-curves");
    for (name, flags) in CASES {
        let dir = tempfile::tempdir().unwrap();
        // The parent charged the env steps that ran: today's `--count real`.
        let out = crate::support::mctspo()
            .arg("run")
            .args(*flags)
            .args(["--count", "real"])
            .arg("--quiet")
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let reference = data.join(name);
        let (want_csv, got_csv) = (find(&reference, ".csv"), find(dir.path(), ".csv"));
        let want_csv_text = std::fs::read_to_string(&want_csv).unwrap();
        let got_csv_text = std::fs::read_to_string(&got_csv).unwrap().replace("_countreal", "");
        let label = |t: &str| t.lines().nth(1).map(|l| l.split(',').nth(2).unwrap().to_string());
        assert_eq!(label(&want_csv_text), label(&got_csv_text), "{name}: config label");
        let (mut want, got) = (curve(&want_csv), curve(&got_csv));
        // The parent repeated its final row; today's recorder writes it once.
        if want.len() >= 2 && want[want.len() - 1] == want[want.len() - 2] {
            want.pop();
        }
        assert_eq!(want.len(), got.len(), "{name}: curve rows");
        for (i, (w, g)) in want.iter().zip(&got).enumerate() {
            assert_eq!(w, g, "{name}: curve row {i}");
        }
        let read = |p: PathBuf| -> Value {
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
        };
        let (want, got) = (read(find(&reference, ".json")), read(find(dir.path(), ".json")));
        let mut compared = 0;
        for key in RESULT_KEYS {
            if let (Some(w), Some(g)) = (want.get(key), got.get(key)) {
                if name.starts_with("mctspo") && WORK_KEYS.contains(key) {
                    // MCTSPO computes only the candidates it uses (issue 37).
                    assert!(g.as_u64() <= w.as_u64(), "{name}: {key} {g} above {w}");
                } else {
                    assert_eq!(w, g, "{name}: {key}");
                }
                compared += 1;
            }
        }
        assert!(compared >= 5, "{name}: only {compared} result fields compared");
    }
}
