//! `mctspo check` through the binary: pass (exit 0), shortfalls (exit 1), malformed files
//! and rows that match no complete run (exit 2, `error: ...` first on stderr).

use crate::support::report_common;

use std::path::{Path, PathBuf};

use report_common::{Run, assert_bad_input, mctspo, s, stderr, stdout, write_all};

const B: u64 = 5000;
const K3: &str = "k0.3_a0.3_c1.414";
const K5: &str = "k0.5_a0.5_c1.414";
const HEADER: &str = "env,algo,config,min_mean_best_return\n";

/// Means: acrobot mctspo k0.3 0.5, k0.5 0.2; acrobot trpo kl0.1 0; mountain-car deep-ga
/// p100 0.75; acrobot deep-ga p500 only running.
fn sweep() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (k, f) in [0.2, 0.4, 0.9].into_iter().enumerate() {
        runs.push(Run::complete("acrobot", "mctspo", K3, k as u32, B, f));
    }
    for (k, f) in [0.1, 0.3].into_iter().enumerate() {
        runs.push(Run::complete("acrobot", "mctspo", K5, k as u32, B, f));
    }
    runs.push(Run::complete("acrobot", "trpo", "kl0.1", 0, B, 0.0));
    runs.push(Run::complete("mountain-car", "deep-ga", "p100", 0, B, 0.5));
    runs.push(Run::complete("mountain-car", "deep-ga", "p100", 1, B, 1.0));
    runs.push(Run::running("acrobot", "deep-ga", "p500", 0, B, 0.9, 100));
    write_all(dir.path(), &runs);
    dir
}

fn thresholds(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("thresholds.csv");
    std::fs::write(&p, body).unwrap();
    p
}

fn check(dir: &Path, t: &Path) -> std::process::Output {
    mctspo(&["check", s(dir), "--thresholds", s(t)])
}

#[test]
fn met_thresholds_pass_with_one_ok_line() {
    let dir = sweep();
    let t = thresholds(
        dir.path(),
        &format!(
            "# CI minimums\n{HEADER}acrobot,mctspo,*,0.2\nacrobot,trpo,kl0.1,0\nmountain-car,deep-ga,p100,0.75\n"
        ),
    );
    let o = check(dir.path(), &t);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    // `*` expands to the two acrobot MCTSPO configs: four comparisons from three rows.
    assert_eq!(stdout(&o), "OK: 4 configs met the minimums of 3 threshold rows\n");
}

#[test]
fn shortfalls_exit_1_and_are_each_listed() {
    let dir = sweep();
    let t = thresholds(
        dir.path(),
        &format!(
            "{HEADER}acrobot,mctspo,*,0.3\nacrobot,trpo,kl0.1,0.01\nmountain-car,deep-ga,p100,0.7\n"
        ),
    );
    let o = check(dir.path(), &t);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3, "{out}");
    // k0.3 (0.5) meets 0.3; k0.5 (0.2) does not; kl0.1 (0) misses 0.01.
    assert!(lines[0].starts_with("FAIL env=acrobot algo=mctspo config=k0.5_a0.5_c1.414:"), "{out}");
    assert!(lines[0].contains("mean best return 0.2") && lines[0].contains("below 0.3"), "{out}");
    assert!(lines[0].contains("over 2 trials") && lines[0].contains("line 2"), "{out}");
    assert!(lines[1].starts_with("FAIL env=acrobot algo=trpo config=kl0.1:"), "{out}");
    assert_eq!(lines[2], "check failed: 2 of 4 configs below their minimum");
}

#[test]
fn a_config_checked_by_two_rows_counts_once() {
    let dir = sweep();
    // k0.3 is checked by its own row and by the `*` row: 2 configs, 3 comparisons.
    let t =
        thresholds(dir.path(), &format!("{HEADER}acrobot,mctspo,{K3},0.1\nacrobot,mctspo,*,0.3\n"));
    let o = check(dir.path(), &t);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().last(), Some("check failed: 1 of 2 configs below their minimum"));
    let t =
        thresholds(dir.path(), &format!("{HEADER}acrobot,mctspo,{K3},0.1\nacrobot,mctspo,*,0.2\n"));
    let o = check(dir.path(), &t);
    assert_eq!(stdout(&o), "OK: 2 configs met the minimums of 2 threshold rows\n");
}

#[test]
fn malformed_files_exit_2() {
    let dir = sweep();
    let cases = [
        ("", "line 1"),
        ("env,algo,config,min\nacrobot,mctspo,*,0\n", "header"),
        (&format!("{HEADER}acrobot,mctspo,*,lots\n") as &str, "line 2"),
        (&format!("{HEADER}\n\nacrobot,mctspo,*\n"), "line 4"),
        (&format!("{HEADER}acrobot,mctspo,*,inf\n"), "finite"),
        (&format!("{HEADER},mctspo,*,0\n"), "empty env"),
        (HEADER, "no threshold rows"),
    ];
    for (body, needle) in cases {
        let t = thresholds(dir.path(), body);
        let line = assert_bad_input(&check(dir.path(), &t));
        assert!(line.contains("thresholds.csv") && line.contains(needle), "{body:?}: {line}");
    }
    let line = assert_bad_input(&check(dir.path(), &dir.path().join("nope.csv")));
    assert!(line.contains("nope.csv"), "{line}");
}

#[test]
fn rows_matching_no_complete_run_exit_2() {
    let dir = sweep();
    for row in [
        "hopper,mctspo,*,0",                 // no such env in the sweep
        "acrobot,mctspo,k0.8_a0.8_c1.414,0", // no such config
        "acrobot,deep-ga,*,0",               // only a running run
        "acrobot,deep-ga,p500,0",
    ] {
        let t = thresholds(dir.path(), &format!("{HEADER}acrobot,trpo,kl0.1,-1\n{row}\n"));
        let line = assert_bad_input(&check(dir.path(), &t));
        assert!(line.contains("line 3") && line.contains("matches no complete run"), "{line}");
    }
}

#[test]
fn incomplete_runs_of_checked_groups_are_noted_not_averaged() {
    let dir = sweep();
    // A running p100 trial at 9.0 would lift the mean over 0.8 if it were averaged.
    Run::running("mountain-car", "deep-ga", "p100", 2, B, 9.0, 200).write(dir.path());
    let t = thresholds(dir.path(), &format!("{HEADER}mountain-car,deep-ga,*,0.8\n"));
    let o = check(dir.path(), &t);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("mean best return 0.75 over 2 trials"), "{}", stdout(&o));
    assert!(stderr(&o).contains("mountain-car deep-ga-p100 trial-2"), "{}", stderr(&o));
}
