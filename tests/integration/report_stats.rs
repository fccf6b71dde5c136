//! The statistics researchers read: `table --stat median|iqm|success [--ci]` against
//! hand-computed cells, the bootstrap's determinism and coverage, `compare` verdicts and
//! exit codes, and each task's goal bonus.

use crate::support::report_common;

use mctspo::envs::Env;
use mctspo::envs::mountain_car::MountainCar;
use mctspo::envs::registry;
use mctspo::report::aggregates::{bootstrap, mean};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use report_common::{Run, assert_bad_input, mctspo, s, stderr, stdout, write_all};

const B: u64 = 5000;
const K5: &str = "k0.5_a0.5_c1.414";

/// Complete runs of one cell with these final best returns, trials 0, 1, ...
fn cell<'a>(env: &'a str, algo: &'a str, config: &'a str, finals: &[f64]) -> Vec<Run<'a>> {
    finals
        .iter()
        .enumerate()
        .map(|(k, f)| Run::complete(env, algo, config, k as u32, B, *f))
        .collect()
}

fn md_rows(md: &str) -> Vec<Vec<String>> {
    md.lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| ---"))
        .map(|l| l.trim_matches('|').split(" | ").map(|c| c.trim().to_string()).collect())
        .collect()
}

fn csv_rows(csv: &str) -> Vec<Vec<String>> {
    csv.lines().map(|l| l.split(',').map(String::from).collect()).collect()
}

/// The hand-computed set of the table tests.
fn table_runs() -> Vec<Run<'static>> {
    let mut v = Vec::new();
    // Goal bonus 1: 0.93 and 0.5 (exactly half) reach it; -0.001 and 0.4999 do not.
    v.extend(cell("mountain-car", "mctspo", K5, &[0.93, -0.001, 0.5]));
    v.extend(cell("mountain-car", "deep-ga", "p100", &[0.4999, -0.002]));
    // IQM of 8: sorted [1, 2, 3, 4, 100, 200, 300, 400], two dropped from each end,
    // mean(3, 4, 100, 200) = 76.75; success (bonus 1) 8/8; median (4 + 100) / 2 = 52.
    v.extend(cell("acrobot", "mctspo", K5, &[400.0, 1.0, 300.0, 2.0, 200.0, 3.0, 100.0, 4.0]));
    // Ties: [0.2, 0.2, 0.2, 0.9] drops one from each end, mean(0.2, 0.2) = 0.2.
    v.extend(cell("acrobot", "deep-ga", "p100", &[0.2, 0.9, 0.2, 0.2]));
    // One trial: every statistic and its interval are the point.
    v.extend(cell("ant", "trpo", "kl0.1", &[998.5]));
    // Goal bonus 1000: 500 reaches it, 499 does not.
    v.extend(cell("hopper", "trpo", "kl0.1", &[499.0, 500.0, -2.5]));
    // Running: listed, never counted (its best would be a success).
    v.push(Run::running("mountain-car", "deep-ga", "p100", 2, B, 0.95, 1200));
    v
}

#[test]
fn success_table_counts_trials_at_half_the_goal_bonus() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &table_runs());
    let o = mctspo(&["table", s(dir.path()), "--stat", "success"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let md = stdout(&o);
    let rows = md_rows(&md);
    assert_eq!(rows[0], ["Algorithm", "Config", "acrobot", "mountain-car", "hopper", "ant"]);
    assert_eq!(rows[1], ["mctspo", K5, "**1.00** (8/8)", "**0.667** (2/3)", "—", "—"]);
    assert_eq!(rows[2], ["deep-ga", "p100", "**0.250** (1/4)", "**0** (0/2)", "—", "—"]);
    assert_eq!(rows[3], ["trpo", "kl0.1", "—", "—", "**0.333** (1/3)", "**1.00** (1/1)"]);
    assert!(md.contains("reached the goal"), "{md}");
    assert!(md.contains("mountain-car deep-ga-p100 trial-2: running"), "{md}");

    let o = mctspo(&["table", s(dir.path()), "--stat", "success", "--format", "csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = csv_rows(&stdout(&o));
    assert_eq!(
        rows[0][..6],
        ["algo", "config", "acrobot", "acrobot_successes", "acrobot_trials", "mountain-car"]
    );
    assert_eq!(rows[1][..8], ["mctspo", K5, "1", "8", "8", &(2.0f64 / 3.0).to_string(), "2", "3"]);
    assert_eq!(rows[3][8..], ["0.3333333333333333", "1", "3", "1", "1", "1"]);
}

#[test]
fn iqm_and_median_tables_match_hand_computation() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &table_runs());
    let cells = |stat: &str| {
        let o = mctspo(&["table", s(dir.path()), "--stat", stat, "--format", "csv"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        csv_rows(&stdout(&o))
    };
    let iqm = cells("iqm");
    assert_eq!(iqm[0], ["algo", "config", "acrobot", "mountain-car", "hopper", "ant"]);
    assert_eq!(iqm[1][2], "76.75");
    assert_eq!(iqm[2][2], "0.2");
    // n = 3 and n = 2 drop nothing: the mean.
    let mc: f64 = iqm[1][3].parse().unwrap();
    assert!((mc - 1.429 / 3.0).abs() < 1e-12, "{mc}");
    assert_eq!(iqm[3][5], "998.5");
    let median = cells("median");
    assert_eq!(median[1][2], "52");
    assert_eq!(median[2][2], "0.2");
    assert_eq!(median[1][3], "0.5");
    assert_eq!(median[3][4], "499");
    // Markdown marks the bold by the table's statistic.
    let o = mctspo(&["table", s(dir.path()), "--stat", "iqm"]);
    let rows = md_rows(&stdout(&o));
    assert_eq!(rows[1][2], "**76.8** (n=8)");
    assert!(stdout(&o).starts_with("| Algorithm"), "{}", stdout(&o));
    assert!(stdout(&o).contains("Interquartile mean"));
}

#[test]
fn intervals_are_deterministic_and_the_point_for_one_trial() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &table_runs());
    let run = |stat: &str| {
        let o = mctspo(&["table", s(dir.path()), "--stat", stat, "--ci", "--format", "csv"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        o.stdout
    };
    for stat in ["mean", "median", "iqm", "success"] {
        let first = run(stat);
        assert_eq!(first, run(stat), "{stat}: same records, same bytes");
        let rows = csv_rows(std::str::from_utf8(&first).unwrap());
        let col = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
        // ant: one trial, the interval is the point.
        let trpo = &rows[3];
        assert_eq!(trpo[col("ant_ci_low")], trpo[col("ant")], "{stat}");
        assert_eq!(trpo[col("ant_ci_high")], trpo[col("ant")], "{stat}");
        // Every interval holds its cell's value and lies within the data's range.
        for row in &rows[1..] {
            for env in ["acrobot", "mountain-car", "hopper", "ant"] {
                let v = &row[col(env)];
                if v.is_empty() {
                    continue;
                }
                let v: f64 = v.parse().unwrap();
                let lo: f64 = row[col(&format!("{env}_ci_low"))].parse().unwrap();
                let hi: f64 = row[col(&format!("{env}_ci_high"))].parse().unwrap();
                assert!(lo <= v && v <= hi, "{stat} {env} {row:?}");
            }
        }
    }
    let md = stdout(&mctspo(&["table", s(dir.path()), "--stat", "success", "--ci"]));
    assert!(md_rows(&md)[3].contains(&"**1.00 [1.00, 1.00]** (1/1)".to_string()), "{md}");
    // Sample of 8 successes: every resample is 8/8.
    assert!(md_rows(&md)[1].contains(&"**1.00 [1.00, 1.00]** (8/8)".to_string()), "{md}");
    assert!(md.contains("95% percentile bootstrap interval (10000 resamples"), "{md}");
}

#[test]
fn the_default_table_is_the_mean_table() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &table_runs());
    for extra in [&[][..], &["--stderr"][..], &["--format", "csv"][..]] {
        let mut plain = vec!["table", s(dir.path())];
        plain.extend_from_slice(extra);
        let mut mean = plain.clone();
        mean.extend_from_slice(&["--stat", "mean"]);
        let (a, b) = (mctspo(&plain), mctspo(&mean));
        assert_eq!(a.status.code(), Some(0));
        assert_eq!(a.stdout, b.stdout, "{extra:?}");
    }
}

/// The percentile bootstrap's 95% interval for the mean covers the true mean in 93-97% of
/// 1,000 samples of n = 100 from Normal(2, 3): the nominal rate within about three
/// binomial standard deviations (sqrt(0.95 0.05 / 1000) = 0.7%).
#[test]
fn bootstrap_interval_covers_the_true_mean_at_the_nominal_rate() {
    let (mu, sigma, n, sets) = (2.0, 3.0, 100, 1000);
    let normal = Normal::new(mu, sigma).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let mut covered = 0;
    let mut sample = vec![0.0; n];
    for _ in 0..sets {
        for x in sample.iter_mut() {
            *x = normal.sample(&mut rng);
        }
        let i = bootstrap::percentile_interval(
            &sample,
            |v| mean(v).unwrap(),
            bootstrap::RESAMPLES,
            0.05,
            bootstrap::SEED,
        )
        .unwrap();
        if i.contains(mu) {
            covered += 1;
        }
    }
    let rate = f64::from(covered) / f64::from(sets);
    eprintln!("coverage {covered}/{sets} = {rate}");
    assert!((0.93..=0.97).contains(&rate), "coverage {rate}");
}

#[test]
fn bootstrap_is_deterministic_bit_for_bit() {
    let v: Vec<f64> = (0..30).map(|i| (f64::from(i) * 0.37).sin()).collect();
    let m = |x: &[f64]| mean(x).unwrap();
    let a = bootstrap::percentile_interval(&v, m, bootstrap::RESAMPLES, 0.05, bootstrap::SEED);
    let b = bootstrap::percentile_interval(&v, m, bootstrap::RESAMPLES, 0.05, bootstrap::SEED);
    let (a, b) = (a.unwrap(), b.unwrap());
    assert_eq!((a.low.to_bits(), a.high.to_bits()), (b.low.to_bits(), b.high.to_bits()));
    let d1 = bootstrap::difference_interval(&v, &v[..20], m, 1000, 0.1, 3).unwrap();
    let d2 = bootstrap::difference_interval(&v, &v[..20], m, 1000, 0.1, 3).unwrap();
    assert_eq!(d1, d2);
}

/// A small sweep: success and failure cells on a classic and a MuJoCo task, 3 trials each.
fn sweep_runs(degrade: bool) -> Vec<Run<'static>> {
    // The degraded copy loses every goal: a success 0.93 becomes a miss -0.01.
    let f = |x: f64| if degrade && x > 0.5 { -0.01 } else { x };
    let g = |x: f64| if degrade && x > 500.0 { -3.0 } else { x };
    let mut v = Vec::new();
    v.extend(cell("mountain-car", "mctspo", K5, &[f(0.93), f(0.94), f(0.935)]));
    v.extend(cell("mountain-car", "trpo", "kl0.1", &[-0.002, -0.0018, -0.0021]));
    v.extend(cell("hopper", "mctspo", "k0.5_a0.5_c10", &[g(998.1), g(997.5), g(998.9)]));
    v
}

/// `compare` lines as maps of their key=value fields, checking the exact key order.
fn compare_lines(out: &str) -> Vec<std::collections::BTreeMap<String, String>> {
    const KEYS: [&str; 12] = [
        "env",
        "algo",
        "config",
        "n_base",
        "n_new",
        "base",
        "new",
        "diff",
        "ci_low",
        "ci_high",
        "p_improve",
        "verdict",
    ];
    out.lines()
        .map(|l| {
            let mut words = l.split(' ');
            assert_eq!(words.next(), Some("compare"), "{l}");
            let fields: Vec<(String, String)> = words
                .map(|w| {
                    let (k, v) = w.split_once('=').unwrap();
                    (k.to_string(), v.to_string())
                })
                .collect();
            assert_eq!(fields.iter().map(|f| f.0.as_str()).collect::<Vec<_>>(), KEYS, "{l}");
            fields.into_iter().collect()
        })
        .collect()
}

fn verdicts(out: &str) -> Vec<String> {
    compare_lines(out).iter().map(|m| m["verdict"].clone()).collect()
}

#[test]
fn compare_a_directory_with_itself_is_same_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &sweep_runs(false));
    for stat in ["mean", "success"] {
        let o = mctspo(&["compare", s(dir.path()), s(dir.path()), "--stat", stat]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let lines = compare_lines(&stdout(&o));
        assert_eq!(lines.len(), 3);
        for m in &lines {
            assert_eq!(m["verdict"], "same", "{stat} {m:?}");
            assert_eq!(m["diff"], "0");
            assert_eq!(m["p_improve"], "0.5", "every trial ties with its own copy once");
            assert_eq!((m["n_base"].as_str(), m["n_new"].as_str()), ("3", "3"));
        }
        let mc = &lines[0];
        assert_eq!(
            (mc["env"].as_str(), mc["algo"].as_str(), mc["config"].as_str()),
            ("mountain-car", "mctspo", K5)
        );
    }
    let o = mctspo(&["compare", s(dir.path()), s(dir.path()), "--stat", "success"]);
    let mc = &compare_lines(&stdout(&o))[0];
    assert_eq!((mc["base"].as_str(), mc["new"].as_str()), ("1", "1"));
    assert_eq!((mc["ci_low"].as_str(), mc["ci_high"].as_str()), ("0", "0"));
}

#[test]
fn compare_flags_a_degraded_copy_worse_and_the_reverse_better() {
    let (base, worse) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write_all(base.path(), &sweep_runs(false));
    write_all(worse.path(), &sweep_runs(true));
    for stat in ["mean", "success"] {
        let o = mctspo(&["compare", s(base.path()), s(worse.path()), "--stat", stat]);
        assert_eq!(o.status.code(), Some(1), "{stat}: a worse cell exits 1; {}", stderr(&o));
        assert_eq!(verdicts(&stdout(&o)), ["worse", "same", "worse"], "{stat}");
        let lines = compare_lines(&stdout(&o));
        assert_eq!(lines[0]["p_improve"], "0", "{stat}: every degraded trial loses");
        let o = mctspo(&["compare", s(worse.path()), s(base.path()), "--stat", stat]);
        assert_eq!(o.status.code(), Some(0), "{stat}: better exits 0; {}", stderr(&o));
        assert_eq!(verdicts(&stdout(&o)), ["better", "same", "better"], "{stat}");
        assert_eq!(compare_lines(&stdout(&o))[0]["p_improve"], "1");
    }
    let o = mctspo(&["compare", s(base.path()), s(worse.path()), "--stat", "success"]);
    let mc = &compare_lines(&stdout(&o))[0];
    assert_eq!(
        [&mc["base"], &mc["new"], &mc["diff"], &mc["ci_low"], &mc["ci_high"]],
        ["1", "0", "-1", "-1", "-1"]
    );
}

/// Why CI compares success rates: a cost-only change (here every final best 0.01 lower,
/// as another CPU's floats might give) is `worse` by the mean with three tight trials but
/// cannot move a success count; and with three trials a side, success is `worse` only
/// when every goal is lost (3/3 -> 0/3): losing one or two stays inside the interval.
#[test]
fn success_with_three_trials_flags_only_a_total_loss_of_the_goal() {
    let base = tempfile::tempdir().unwrap();
    write_all(base.path(), &cell("mountain-car", "mctspo", K5, &[0.935, 0.936, 0.934]));
    let shifted = tempfile::tempdir().unwrap();
    write_all(shifted.path(), &cell("mountain-car", "mctspo", K5, &[0.925, 0.926, 0.924]));
    let o = mctspo(&["compare", s(base.path()), s(shifted.path()), "--stat", "mean"]);
    assert_eq!(verdicts(&stdout(&o)), ["worse"]);
    let o = mctspo(&["compare", s(base.path()), s(shifted.path()), "--stat", "success"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(verdicts(&stdout(&o)), ["same"]);
    for (kept, verdict) in [(3, "same"), (2, "same"), (1, "same"), (0, "worse")] {
        let finals: Vec<f64> = (0..3).map(|k| if k < kept { 0.93 } else { -0.003 }).collect();
        let new = tempfile::tempdir().unwrap();
        write_all(new.path(), &cell("mountain-car", "mctspo", K5, &finals));
        let o = mctspo(&["compare", s(base.path()), s(new.path()), "--stat", "success"]);
        assert_eq!(verdicts(&stdout(&o)), [verdict], "{kept}/3 kept");
    }
}

#[test]
fn cells_in_one_directory_and_running_runs_are_listed_not_judged() {
    let (base, new) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut b = sweep_runs(false);
    b.extend(cell("acrobot", "deep-ga", "p100", &[0.1, 0.2]));
    // Running in base: would make the cell look degraded if counted.
    b.push(Run::running("mountain-car", "mctspo", K5, 3, B, -0.5, 100));
    write_all(base.path(), &b);
    let mut n = sweep_runs(false);
    n.extend(cell("ant", "trpo", "kl0.1", &[-3.0]));
    // A cell whose only run is still running.
    n.push(Run::running("acrobot", "deep-ga", "p100", 0, B, 0.9, 100));
    // The same cell at another budget: compared, and the budgets noted.
    n.retain(|r| !(r.env == "mountain-car" && r.algo == "trpo"));
    n.extend(
        [-0.002, -0.0018, -0.0021]
            .iter()
            .enumerate()
            .map(|(k, f)| Run::complete("mountain-car", "trpo", "kl0.1", k as u32, 2 * B, *f)),
    );
    write_all(new.path(), &n);
    let o = mctspo(&["compare", s(base.path()), s(new.path())]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lines = compare_lines(&stdout(&o));
    let cells: Vec<(&str, &str)> =
        lines.iter().map(|m| (m["env"].as_str(), m["algo"].as_str())).collect();
    assert_eq!(cells, [("mountain-car", "mctspo"), ("mountain-car", "trpo"), ("hopper", "mctspo")]);
    assert_eq!(lines[0]["n_base"], "3", "the running trial is not counted");
    let err = stderr(&o);
    let notes: Vec<&str> = err.lines().collect();
    assert!(notes.iter().all(|l| l.starts_with("note: ")), "{err}");
    let has = |needle: &str| notes.iter().any(|l| l.contains(needle));
    assert!(has("base: mountain-car mctspo-k0.5_a0.5_c1.414 trial-3 is running"), "{err}");
    assert!(has("new: acrobot deep-ga-p100 trial-0 is running"), "{err}");
    assert!(
        has("no complete trial in new, not judged: env=acrobot algo=deep-ga config=p100"),
        "{err}"
    );
    assert!(has("only in new, not judged: env=ant algo=trpo config=kl0.1 (n=1)"), "{err}");
    assert!(
        has(
            "budget differs, compared anyway: env=mountain-car algo=trpo config=kl0.1 base=5000 new=10000"
        ),
        "{err}"
    );
}

#[test]
fn compare_bad_input_exits_2_with_one_error_line() {
    let (base, new) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write_all(base.path(), &sweep_runs(false));
    write_all(new.path(), &cell("acrobot", "trpo", "kl0.1", &[0.0]));
    let (b, n) = (s(base.path()), s(new.path()));
    let line = assert_bad_input(&mctspo(&["compare", b, n]));
    assert!(line.contains("no (env, algo, config) cell has complete trials in both"), "{line}");
    for alpha in ["0", "1", "-0.1", "1.5", "nan"] {
        let line = assert_bad_input(&mctspo(&["compare", b, b, "--alpha", alpha]));
        assert!(line.contains("--alpha"), "{alpha}: {line}");
    }
    assert_bad_input(&mctspo(&["compare", b, b, "--alpha", "small"]));
    // compare takes mean or success only; table takes four.
    assert_bad_input(&mctspo(&["compare", b, b, "--stat", "iqm"]));
    assert_bad_input(&mctspo(&["table", b, "--stat", "mode"]));
    let o = mctspo(&["compare", b, b, "--alpha", "0.2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    let empty = tempfile::tempdir().unwrap();
    let line = assert_bad_input(&mctspo(&["compare", b, s(empty.path())]));
    assert!(line.contains("no run records"), "{line}");
    let missing = empty.path().join("nowhere");
    assert_bad_input(&mctspo(&["compare", s(&missing), b]));

    // Only running runs on one side: nothing to compute.
    let running = tempfile::tempdir().unwrap();
    write_all(running.path(), &[Run::running("mountain-car", "mctspo", K5, 0, B, 0.9, 100)]);
    let o = mctspo(&["compare", b, s(running.path())]);
    assert_bad_input(&o);
    assert!(stderr(&o).contains("trial-0 is running"), "{}", stderr(&o));

    // A malformed record.
    let bad = tempfile::tempdir().unwrap();
    write_all(bad.path(), &sweep_runs(false));
    let path = bad.path().join("hopper/mctspo-k0.5_a0.5_c10/trial-1.json");
    std::fs::write(&path, "{\"env\": ").unwrap();
    let line = assert_bad_input(&mctspo(&["compare", b, s(bad.path())]));
    assert!(line.contains("trial-1.json"), "{line}");
}

#[test]
fn table_bad_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &sweep_runs(false));
    let d = s(dir.path());
    let line = assert_bad_input(&mctspo(&["table", d, "--stat", "iqm", "--stderr"]));
    assert!(line.contains("--stderr"), "{line}");
    // Success needs a registered task's goal bonus.
    let odd = tempfile::tempdir().unwrap();
    write_all(odd.path(), &cell("pendulum", "trpo", "kl0.1", &[0.5]));
    let line = assert_bad_input(&mctspo(&["table", s(odd.path()), "--stat", "success"]));
    assert!(line.contains("pendulum"), "{line}");
    let o = mctspo(&["table", s(odd.path()), "--stat", "median"]);
    assert_eq!(o.status.code(), Some(0), "other statistics need no goal");
    let empty = tempfile::tempdir().unwrap();
    assert_bad_input(&mctspo(&["table", s(empty.path()), "--stat", "success"]));
}

/// The registry's goal bonus is the reward's jump on the goal step: MountainCar pushed
/// over the goal gets the bonus minus the action cost |a|/1000.
#[test]
fn goal_bonus_is_the_rewards_goal_step() {
    let bonus = |name: &str| registry::find(name).unwrap().goal_bonus.unwrap();
    let mut env = MountainCar::new(0.0015);
    let mut obs = [0.0; 2];
    env.set_state([0.449, 0.0069], &mut obs);
    let step = env.step(&[0.5], &mut obs).unwrap();
    assert!(step.done);
    assert!((step.reward + 0.5 / 1000.0 - bonus("mountain-car")).abs() < 1e-12, "{}", step.reward);
    env.set_state([-0.5, 0.0], &mut obs);
    let step = env.step(&[0.5], &mut obs).unwrap();
    assert!(!step.done && (step.reward + 0.5 / 1000.0).abs() < 1e-12, "no bonus off the goal");
    assert_eq!(bonus("ant"), mctspo::envs::mujoco::locomotion::GOAL_BONUS);

    // `mctspo envs` shows every task's bonus in a last column.
    let out = stdout(&mctspo(&["envs"]));
    let mut lines = out.lines();
    assert_eq!(lines.next().unwrap().split('\t').next_back(), Some("goal_bonus"));
    for (line, spec) in lines.zip(registry::all()) {
        let shown = line.split('\t').next_back().unwrap();
        let want = spec.goal_bonus.map_or("-".to_string(), |b| b.to_string());
        assert_eq!(shown, want, "{}", spec.name);
    }
    assert!(out.contains("\t1\n") && out.contains("\t1000\n"), "{out}");
}

#[test]
fn compare_by_env_judges_another_method_against_the_one_base_cell_of_its_task() {
    let (base, new) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let published: Vec<Run> = (0..4)
        .map(|k| Run::complete("hopper", "mctspo", "k0.3_a0.3_c10", k, 2_000_000, 900.0))
        .collect();
    write_all(base.path(), &published);
    let mine: Vec<Run> =
        (0..4).map(|k| Run::complete("hopper", "cma-es", "linear", k, 2_000_000, -3.0)).collect();
    write_all(new.path(), &mine);
    let o = mctspo(&["compare", s(base.path()), s(new.path()), "--by-env"]);
    assert_eq!(o.status.code(), Some(1), "a worse method exits 1; {}", stderr(&o));
    let line = stdout(&o);
    assert!(
        line.starts_with("compare env=hopper algo=cma-es config=linear n_base=4 n_new=4"),
        "{line}"
    );
    assert!(line.contains("diff=-903") && line.contains("verdict=worse"), "{line}");
    assert!(line.trim_end().ends_with("base_cell=mctspo-k0.3_a0.3_c10"), "{line}");
    // Without --by-env the two cells share nothing.
    assert_bad_input(&mctspo(&["compare", s(base.path()), s(new.path())]));
    // A base with two cells of the task is not a reference: not judged.
    write_all(base.path(), &[Run::complete("hopper", "deep-ga", "p100", 0, 2_000_000, 1.0)]);
    let o = mctspo(&["compare", s(base.path()), s(new.path()), "--by-env"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("base has 2 cells of hopper"), "{}", stderr(&o));
}
