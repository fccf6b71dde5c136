//! `mctspo table` end to end on synthetic sweep directories: means and standard errors
//! against hand computation, bold on the best config, incomplete runs named and excluded,
//! ordering, purity (no path, same output for the same records).

use crate::support::report_common;

use report_common::{Run, assert_bad_input, mctspo, s, stderr, stdout, write_all};

const B: u64 = 5000;

/// Hand-computed facts about this set are in the tests below.
fn runs() -> Vec<Run<'static>> {
    let mut v = Vec::new();
    let mut add = |env, algo, config, finals: &[f64]| {
        for (k, f) in finals.iter().enumerate() {
            v.push(Run::complete(env, algo, config, k as u32, B, *f));
        }
    };
    let (k3, k5) = ("k0.3_a0.3_c1.414", "k0.5_a0.5_c1.414");
    add("acrobot", "mctspo", k3, &[0.2, 0.4, 0.9]);
    add("acrobot", "mctspo", k5, &[0.1, 0.2, 0.3]);
    add("acrobot", "deep-ga", "p100", &[0.25, 0.25, 0.25]);
    add("acrobot", "deep-ga", "p500", &[0.0, 0.1, 0.2]);
    add("acrobot", "deep-ga", "p1000", &[0.3, 0.5, 0.7]);
    add("acrobot", "trpo", "kl0.1", &[0.0, 0.0, 0.0]);
    add("acrobot", "trpo", "kl1", &[-0.03, -0.01, -0.02]);
    add("mountain-car", "mctspo", k3, &[0.5, 0.5, 0.5]);
    add("mountain-car", "mctspo", k5, &[0.75, 0.95, 0.85]);
    add("mountain-car@power=0.002", "mctspo", k3, &[0.9, 0.9, 0.9]);
    add("ant", "trpo", "kl0.1", &[-14.0, -15.0, -16.0]);
    // Still running with a best that would top every other acrobot cell if averaged.
    v.push(Run::running("acrobot", "mctspo", k5, 3, B, 5.0, 1200));
    v
}

fn md_rows(md: &str) -> Vec<Vec<String>> {
    md.lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| ---"))
        .map(|l| l.trim_matches('|').split(" | ").map(|c| c.trim().to_string()).collect())
        .collect()
}

#[test]
fn markdown_table_has_hand_computed_means_bold_best_and_names_incomplete_runs() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let o = mctspo(&["table", s(dir.path())]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let md = stdout(&o);
    let rows = md_rows(&md);
    assert_eq!(
        rows[0],
        ["Algorithm", "Config", "acrobot", "mountain-car", "mountain-car@power=0.002", "ant"]
    );
    let expected = [
        ["mctspo", "k0.3_a0.3_c1.414", "**0.500**", "0.500", "**0.900**", "—"],
        ["mctspo", "k0.5_a0.5_c1.414", "0.200", "**0.850**", "—", "—"],
        ["deep-ga", "p100", "0.250", "—", "—", "—"],
        ["deep-ga", "p500", "0.100", "—", "—", "—"],
        ["deep-ga", "p1000", "**0.500**", "—", "—", "—"],
        ["trpo", "kl0.1", "**0**", "—", "—", "**-15.0**"],
        ["trpo", "kl1", "-0.0200", "—", "—", "—"],
    ];
    assert_eq!(rows.len(), 1 + expected.len(), "{md}");
    for (got, want) in rows[1..].iter().zip(expected) {
        assert_eq!(got, &want, "{md}");
    }
    assert!(md.contains("n = 3 trials per cell"), "{md}");
    // The running run is named in the notes and not averaged (0.200 above, not 1.4).
    let notes = md.split_once("Incomplete runs").expect("notes section").1;
    assert!(
        notes.contains("acrobot mctspo-k0.5_a0.5_c1.414 trial-3: running, 1200 of 5000 env steps"),
        "{md}"
    );
    // Pure function of the records: no path, no wall-clock figure.
    assert!(!md.contains(s(dir.path())), "{md}");
    assert!(!md.contains("12.5"), "{md}");
}

#[test]
fn stderr_flag_adds_standard_errors() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let o = mctspo(&["table", s(dir.path()), "--stderr"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = md_rows(&stdout(&o));
    // k0.3 acrobot: 0.2, 0.4, 0.9: deviations -0.3, -0.1, 0.4, s^2 = 0.26 / 2, se = s / sqrt 3
    // = 0.20817; k0.5 acrobot: 0.1, 0.2, 0.3: s = 0.1, se = 0.057735; p100: all equal, se 0.
    assert_eq!(rows[1][2], "**0.500 ± 0.208**");
    assert_eq!(rows[2][2], "0.200 ± 0.0577");
    assert_eq!(rows[3][2], "0.250 ± 0");
}

#[test]
fn csv_table_has_full_precision_values_and_notes_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let o = mctspo(&["table", s(dir.path()), "--format", "csv", "--stderr"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "algo",
            "config",
            "acrobot",
            "acrobot_stderr",
            "mountain-car",
            "mountain-car_stderr",
            "mountain-car@power=0.002",
            "mountain-car@power=0.002_stderr",
            "ant",
            "ant_stderr"
        ]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let num = |row: usize, col: usize| -> f64 { rows[row][col].parse().unwrap() };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert_eq!((&rows[0][0], &rows[0][1]), ("mctspo", "k0.3_a0.3_c1.414"));
    assert!(close(num(0, 2), 0.5));
    assert!(close(num(0, 3), (0.13f64 / 3.0).sqrt()));
    assert!(close(num(1, 4), 0.85));
    assert!(close(num(1, 5), (0.01f64 / 3.0).sqrt()));
    assert_eq!(&rows[1][6], "", "no k0.5 run on the parameterised task");
    assert!(close(num(4, 2), 0.5), "p1000");
    assert!(close(num(4, 3), 0.2 / 3f64.sqrt()), "p1000 stderr");
    assert!(close(num(6, 2), -0.02), "kl1");
    assert!(close(num(5, 8), -15.0), "ant kl0.1");
    assert!(close(num(5, 9), 1.0 / 3f64.sqrt()), "ant kl0.1 stderr");
    assert_eq!(rows.len(), 7);
    let err = stderr(&o);
    assert!(err.contains("acrobot mctspo-k0.5_a0.5_c1.414 trial-3"), "{err}");
}

#[test]
fn output_depends_only_on_the_records() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut runs_b = runs();
    runs_b.reverse();
    write_all(a.path(), &runs());
    write_all(b.path(), &runs_b);
    // Things the scan must skip: sweep state and temporary files.
    std::fs::create_dir_all(b.path().join(".sweep")).unwrap();
    std::fs::write(b.path().join(".sweep/done.json"), "not json").unwrap();
    std::fs::write(b.path().join("acrobot/trpo-kl1/trial-7.json.tmp"), "{").unwrap();
    for args in [vec![], vec!["--stderr"], vec!["--format", "csv"]] {
        let run = |d: &std::path::Path| {
            let mut v = vec!["table", s(d)];
            v.extend(args.iter());
            stdout(&mctspo(&v))
        };
        assert_eq!(run(a.path()), run(b.path()), "args {args:?}");
    }
}

#[test]
fn runs_of_different_budgets_never_share_a_cell() {
    // Two sweeps with other --scale into one directory: trials 0 and 2 at 3000 steps,
    // trial 1 at 6000.
    let dir = tempfile::tempdir().unwrap();
    write_all(
        dir.path(),
        &[
            Run::complete("acrobot", "deep-ga", "p100", 0, 3000, 0.1),
            Run::complete("acrobot", "deep-ga", "p100", 1, 6000, 0.7),
            Run::complete("acrobot", "deep-ga", "p100", 2, 3000, 0.3),
        ],
    );
    let rows = md_rows(&stdout(&mctspo(&["table", s(dir.path())])));
    assert_eq!(rows[1], ["deep-ga", "p100 (budget 3000)", "0.200 (n=2)"]);
    // Bold on one trial beside a cell of two: marked.
    assert_eq!(rows[2], ["deep-ga", "p100 (budget 6000)", "**0.700** (n=1)†"]);
    // The figure draws the two as two series.
    let svg = dir.path().join("f.svg");
    let o = mctspo(&[
        "plot",
        s(dir.path()),
        "--configs",
        "p100 (budget 3000),p100 (budget 6000)",
        "--out",
        s(&svg),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("deep-ga p100 (budget 3000) (n=2), deep-ga p100 (budget 6000) (n=1)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn uneven_trial_counts_are_shown_per_cell() {
    let dir = tempfile::tempdir().unwrap();
    write_all(
        dir.path(),
        &[
            Run::complete("hopper", "mctspo", "k0.3_a0.3_c10", 0, B, 500.0),
            Run::complete("hopper", "mctspo", "k0.3_a0.3_c10", 1, B, 300.0),
            Run::complete("hopper", "deep-ga", "p100", 0, B, -2.5),
        ],
    );
    let rows = md_rows(&stdout(&mctspo(&["table", s(dir.path()), "--stderr"])));
    // 500, 300: mean 400, s = 141.42, se = 100.
    assert_eq!(rows[1], ["mctspo", "k0.3_a0.3_c10", "**400 ± 100** (n=2)"]);
    assert_eq!(rows[2], ["deep-ga", "p100", "**-2.50** (n=1)"]);
}

#[test]
fn a_bold_cell_on_fewer_trials_is_marked_and_min_trials_sets_a_floor() {
    let dir = tempfile::tempdir().unwrap();
    // Ant TRPO: max KL 1's one trial (-12.4) tops max KL 0.1's three (mean -13); MCTSPO's
    // best cell has the most trials, so it is bold unmarked.
    let mut v = vec![Run::complete("ant", "trpo", "kl1", 0, B, -12.4)];
    v.extend(
        [-14.0, -13.0, -12.0]
            .iter()
            .enumerate()
            .map(|(k, f)| Run::complete("ant", "trpo", "kl0.1", k as u32, B, *f)),
    );
    v.push(Run::complete("ant", "mctspo", "k0.3_a0.3_c10", 0, B, 500.0));
    v.push(Run::complete("ant", "mctspo", "k0.3_a0.3_c10", 1, B, 700.0));
    v.push(Run::complete("ant", "mctspo", "k0.5_a0.5_c10", 0, B, 900.0));
    write_all(dir.path(), &v);
    let md = stdout(&mctspo(&["table", s(dir.path())]));
    let rows = md_rows(&md);
    let cell = |algo: &str, config: &str| {
        rows.iter().find(|r| r[0] == algo && r[1] == config).map(|r| r[2].clone()).unwrap()
    };
    assert_eq!(cell("trpo", "kl1"), "**-12.4** (n=1)†");
    assert_eq!(cell("trpo", "kl0.1"), "-13.0 (n=3)");
    assert_eq!(cell("mctspo", "k0.5_a0.5_c10"), "**900** (n=1)†");
    assert!(md.contains("†: bold with fewer trials than the algorithm's largest cell"), "{md}");
    // At least 2 trials: max KL 0.1 and k = 0.3 take the bold, and nothing is marked.
    let md = stdout(&mctspo(&["table", s(dir.path()), "--min-trials", "2"]));
    let rows = md_rows(&md);
    let cell = |algo: &str, config: &str| {
        rows.iter().find(|r| r[0] == algo && r[1] == config).map(|r| r[2].clone()).unwrap()
    };
    assert_eq!(cell("trpo", "kl1"), "-12.4 (n=1)");
    assert_eq!(cell("trpo", "kl0.1"), "**-13.0** (n=3)");
    assert_eq!(cell("mctspo", "k0.3_a0.3_c10"), "**600** (n=2)");
    assert!(md.contains("among its cells of at least 2 trials") && !md.contains('†'), "{md}");
    // A floor no cell of a family reaches leaves that family without bold.
    let md = stdout(&mctspo(&["table", s(dir.path()), "--min-trials", "3"]));
    assert!(!md_rows(&md).iter().any(|r| r[0] == "mctspo" && r[2].starts_with("**")), "{md}");
    // Equal cells: no mark and the legend of before.
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let md = stdout(&mctspo(&["table", s(dir.path())]));
    assert!(!md.contains('†'), "{md}");
    // Bad floors are one error line.
    assert_bad_input(&mctspo(&["table", s(dir.path()), "--min-trials", "0"]));
    let o = mctspo(&["table", s(dir.path()), "--min-trials", "2", "--by-param", "power"]);
    assert!(assert_bad_input(&o).contains("--min-trials"));
}

#[test]
fn bad_directories_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let line = assert_bad_input(&mctspo(&["table", s(dir.path())]));
    assert!(line.contains("no run records"), "{line}");

    let run = Run::complete("acrobot", "trpo", "kl1", 0, B, 0.0);
    run.write(dir.path());
    let json = run.dir(dir.path()).join("trial-0.json");
    // A record whose keys disagree with its place.
    let moved = dir.path().join("acrobot/trpo-kl0.1");
    std::fs::create_dir_all(&moved).unwrap();
    std::fs::copy(&json, moved.join("trial-0.json")).unwrap();
    let line = assert_bad_input(&mctspo(&["table", s(dir.path())]));
    assert!(line.contains("trpo-kl0.1/trial-0.json") && line.contains("belongs at"), "{line}");
    std::fs::remove_dir_all(&moved).unwrap();

    // A record without the budget key.
    let text = std::fs::read_to_string(&json).unwrap().replace("\"budget\"", "\"budget_x\"");
    std::fs::write(&json, text).unwrap();
    let line = assert_bad_input(&mctspo(&["table", s(dir.path())]));
    assert!(line.contains("trial-0.json") && line.contains("budget"), "{line}");

    assert_bad_input(&mctspo(&["table", s(dir.path()), "--format", "tsv"]));
}

#[test]
fn export_writes_one_row_per_run_and_a_curve_grid_unique_per_run_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let sweep = crate::support::mctspo()
        .args(["sweep", "--preset", "quick", "--envs", "mountain-car", "--algos", "mctspo,trpo"])
        .args(["--trials", "2", "--scale", "0.02", "--jobs", "2", "--param", "power=0.0015,0.003"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(sweep.status.success(), "{}", String::from_utf8_lossy(&sweep.stderr));
    let prefix = dir.path().join("tidy/quick");
    let e = crate::support::mctspo()
        .args(["export", out.to_str().unwrap(), "--out", prefix.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let runs = std::fs::read_to_string(dir.path().join("tidy/quick-runs.csv")).unwrap();
    let mut lines = runs.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 2 powers x 2 algorithms x 2 trials.
    assert_eq!(rows.len(), 8, "{runs}");
    let col =
        |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name}"));
    for name in ["param.power", "setting.k", "setting.max_kl", "status", "budget", "success"] {
        col(name);
    }
    assert!(!header.contains(&"setting.power"), "task parameters are params");
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[col("status")], "complete");
        let power = r[col("param.power")];
        assert!(power == "0.0015" || power == "0.003", "{power}");
        // An algorithm's settings are empty in the other algorithm's rows.
        assert_eq!(r[col("setting.k")].is_empty(), r[col("algo")] == "trpo");
    }
    let curves = std::fs::read_to_string(dir.path().join("tidy/quick-curves.csv")).unwrap();
    let mut keys = std::collections::BTreeSet::new();
    let mut per_run = std::collections::BTreeMap::new();
    for l in curves.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        assert!(keys.insert(f[..5].join(",")), "duplicate (run, env_steps): {l}");
        *per_run.entry(f[..4].join(",")).or_insert(0) += 1;
    }
    assert_eq!(per_run.len(), 8);
    assert!(per_run.values().all(|&n| n == 100), "{per_run:?}");
}

/// A sweep directory can hold runs of an algorithm this build does not have (a newer
/// build's, a fork's): every report shows them under their own name, and only `replay`
/// refuses them, in one error line.
#[test]
fn an_algorithm_this_build_lacks_is_reported_and_only_replay_refuses_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let mut runs = vec![
        Run::complete("acrobot", "mctspo", "k0.5_a0.5_c1.414", 0, B, 0.25),
        Run::complete("acrobot", "mctspo", "k0.5_a0.5_c1.414", 1, B, 0.5),
    ];
    runs.push(Run::complete("acrobot", "cma-es-fork", "s0.1", 0, B, 0.75));
    runs.push(Run::complete("acrobot", "cma-es-fork", "s0.1", 1, B, 0.25));
    write_all(out, &runs);

    let t = mctspo(&["table", s(out), "--format", "csv"]);
    assert!(t.status.success(), "{}", stderr(&t));
    let csv = stdout(&t);
    let fork_row = csv.lines().find(|l| l.starts_with("cma-es-fork,s0.1,")).unwrap_or_else(|| {
        panic!("no row for the unknown algorithm in\n{csv}");
    });
    assert!(fork_row.contains("0.5"), "mean of 0.75 and 0.25 in {fork_row}");
    // Known algorithms first, in registry order; an unknown one after them.
    let first = csv.lines().position(|l| l.starts_with("mctspo,")).unwrap();
    let fork = csv.lines().position(|l| l.starts_with("cma-es-fork,")).unwrap();
    assert!(first < fork, "{csv}");

    let svg = out.join("figure.svg");
    let p = mctspo(&["plot", s(out), "--out", s(&svg)]);
    assert!(p.status.success(), "{}", stderr(&p));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("cma-es-fork"));

    let prefix = out.join("export");
    let e = mctspo(&["export", s(out), "--out", s(&prefix)]);
    assert!(e.status.success(), "{}", stderr(&e));
    let runs_csv = std::fs::read_to_string(out.join("export-runs.csv")).unwrap();
    assert_eq!(runs_csv.lines().filter(|l| l.contains(",cma-es-fork,")).count(), 2, "{runs_csv}");

    let record = out.join("acrobot/cma-es-fork-s0.1/trial-0.json");
    let r = mctspo(&["replay", s(&record)]);
    assert_ne!(r.status.code(), Some(0));
    let err = stderr(&r);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("`cma-es-fork` is not in this build"),
        "{err}"
    );
}
