//! Nothing lost, nothing misleading. Pins what a hostile but realistic user found:
//! concurrent sweeps into one directory never run a run twice and end with the files of
//! an uninterrupted sweep; a damaged run is rerun on resume; a closed pipe ends quietly;
//! sizes that cannot fit and malformed values are refused before anything is written;
//! SIGTERM stops a sweep with one line and leaves records that show their progress, and
//! checkpoints the runs in flight.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use mctspo::run::recorder::{RunRecord, Status};

use crate::support::files_under;
use crate::support::run_support::curve_without_wall;

fn mctspo() -> Command {
    crate::support::mctspo()
}

fn run(args: &[&str]) -> Output {
    mctspo().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every curve under `dir`, relative path -> content without the wall-clock column.
fn curves(dir: &Path) -> Vec<(PathBuf, String)> {
    files_under(dir)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .map(|p| (p.strip_prefix(dir).unwrap().to_path_buf(), curve_without_wall(&p)))
        .collect()
}

/// Claims, temporaries and takeover locks left under `dir`.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    files_under(dir)
        .into_iter()
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.ends_with(".claim") || name.ends_with(".tmp") || name.contains(".takeover")
        })
        .collect()
}

/// One short Deep GA run on MountainCar, as a sweep.
const ONE_DEEP_GA_RUN: [&str; 11] = [
    "sweep",
    "--preset",
    "quick",
    "--envs",
    "mountain-car",
    "--algos",
    "deep-ga",
    "--trials",
    "1",
    "--scale",
    "0.01",
];

const SMALL: [&str; 13] = [
    "sweep",
    "--preset",
    "quick",
    "--envs",
    "mountain-car",
    "--algos",
    "mctspo,deep-ga",
    "--trials",
    "3",
    "--scale",
    "0.01",
    "--jobs",
    "1",
];

#[test]
fn concurrent_sweeps_into_one_directory_run_each_run_once() {
    let reference = tempfile::tempdir().unwrap();
    let o = mctspo().args(SMALL).args(["--out", s(reference.path())]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let want = curves(reference.path());
    assert_eq!(want.len(), 6);
    for _round in 0..4 {
        let dir = tempfile::tempdir().unwrap();
        let children: Vec<_> = (0..3)
            .map(|_| {
                mctspo()
                    .args(SMALL)
                    .args(["--out", s(dir.path())])
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let mut ran = 0;
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", stderr(&o));
            let line = String::from_utf8(o.stdout).unwrap();
            let n: usize = line
                .split_whitespace()
                .find_map(|kv| kv.strip_prefix("ran="))
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("no ran= in {line}"));
            ran += n;
        }
        assert_eq!(ran, 6, "every run ran exactly once across the three sweeps");
        assert_eq!(curves(dir.path()), want);
        assert!(leftovers(dir.path()).is_empty(), "{:?}", leftovers(dir.path()));
        let o = run(&["plot", s(dir.path()), "--out", s(&dir.path().join("p.svg"))]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
}

#[test]
fn a_complete_record_beside_a_damaged_curve_is_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let args = ONE_DEEP_GA_RUN;
    let o = mctspo().args(args).args(["--out", s(dir.path())]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = dir.path().join("mountain-car/deep-ga-p100/trial-0.csv");
    let whole = curve_without_wall(&csv);
    std::fs::write(&csv, "env,algo,config,trial,env_steps,episodes,best_return,wall_s\n").unwrap();
    let o = mctspo().args(args).args(["--out", s(dir.path())]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("damaged"), "says why it reruns: {}", stderr(&o));
    // The summary line's first keys are a contract (Slurm's checks read them).
    let summary = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(summary.starts_with("sweep ran=1 skipped_complete=0 failed=0 env_steps="), "{summary}");
    assert_eq!(curve_without_wall(&csv), whole);
}

#[test]
fn a_complete_run_of_another_plan_is_kept_unless_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let one = |count: &str, scale: &str, extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--preset",
            "quick",
            "--envs",
            "acrobot",
            "--algos",
            "trpo",
            "--trials",
            "1",
            "--scale",
            scale,
            "--count",
            count,
            "--out",
            s(&out),
        ];
        args.extend_from_slice(extra);
        run(&args)
    };
    assert!(one("nominal", "0.002", &[]).status.success());
    // A record at the planned path, complete, but written with another count.
    let json = out.join("acrobot/trpo-kl0.1/trial-0.json");
    let mut r = RunRecord::read(&json).unwrap();
    r.count = mctspo::run::recorder::Count::Real;
    std::fs::write(&json, r.to_json_pretty()).unwrap();
    let o = one("nominal", "0.002", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("recorded with --count real, planned --count nominal"), "{e}");
    assert!(e.contains("not overwritten") && e.contains("--rerun-mismatched"), "{e}");
    assert_eq!(RunRecord::read(&json).unwrap().count, mctspo::run::recorder::Count::Real, "kept");
    let o = one("nominal", "0.002", &["--rerun-mismatched"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(RunRecord::read(&json).unwrap().count, mctspo::run::recorder::Count::Nominal);
    // Another budget (a sweep with another --scale into the same directory): kept too,
    // and a `run` of another budget at the same place is refused as well.
    let budget = RunRecord::read(&json).unwrap().setup.budget;
    let o = one("nominal", "0.004", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("recorded budget {budget} seed 0, planned budget")));
    assert_eq!(RunRecord::read(&json).unwrap().setup.budget, budget);
    let o = run(&[
        "run",
        "--env",
        "acrobot",
        "--algo",
        "trpo",
        "--steps",
        "50000",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a complete run of another plan"), "{}", stderr(&o));
    assert_eq!(RunRecord::read(&json).unwrap().setup.budget, budget);
}

/// What resume keeps is what the reports accept: a curve damaged in the middle (the last
/// row still right) and a side file that is gone or points out of the run's directory
/// make the run rerun, and the directory ends whole (`table` and `replay` accept it).
#[test]
fn resume_reruns_a_run_the_reports_would_refuse() {
    let dir = tempfile::tempdir().unwrap();
    // The Deep GA run's sweep with TRPO, whose best policy is a side file.
    let args: Vec<&str> = ONE_DEEP_GA_RUN
        .iter()
        .map(|&a| if a == "deep-ga" { "trpo" } else { a })
        .chain(["--out"])
        .collect();
    let o = mctspo().args(&args).arg(dir.path()).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let cell = dir.path().join("mountain-car/trpo-kl0.1");
    let (csv, json, side) =
        (cell.join("trial-0.csv"), cell.join("trial-0.json"), cell.join("trial-0.params.bin"));
    let whole = curve_without_wall(&csv);
    let original_json = std::fs::read_to_string(&json).unwrap();
    type Damage<'a> = (&'static str, Box<dyn Fn() + 'a>);
    let damages: [Damage<'_>; 4] = [
        (
            "a garbage row in the middle",
            Box::new(|| {
                let text = std::fs::read_to_string(&csv).unwrap();
                let (head, rest) = text.split_once('\n').unwrap();
                std::fs::write(&csv, format!("{head}\ngarbage,line\n{rest}")).unwrap();
            }),
        ),
        ("the side file removed", Box::new(|| std::fs::remove_file(&side).unwrap())),
        (
            "the side file named outside the run",
            Box::new(|| {
                let moved = original_json.replace("trial-0.params.bin", "../../../etc/passwd");
                assert_ne!(moved, original_json);
                std::fs::write(&json, moved).unwrap();
            }),
        ),
        (
            "a directory where the side file was",
            Box::new(|| {
                std::fs::remove_file(&side).unwrap();
                std::fs::create_dir(&side).unwrap();
            }),
        ),
    ];
    for (what, damage) in &damages {
        damage();
        let o = mctspo().args(&args).arg(dir.path()).output().unwrap();
        let err = stderr(&o);
        assert!(err.contains("damaged"), "{what}: says why it reruns: {err}");
        if side.is_dir() {
            // The run cannot write its side file: it fails, saying so, and is not complete.
            assert_eq!(o.status.code(), Some(1), "{what}: {err}");
            assert!(err.contains("Is a directory"), "{what}: {err}");
            std::fs::remove_dir(&side).unwrap();
            continue;
        }
        assert!(o.status.success(), "{what}: {err}");
        assert_eq!(curve_without_wall(&csv), whole, "{what}");
        let t = run(&["table", s(dir.path())]);
        assert!(t.status.success(), "{what}: {}", stderr(&t));
        let r = run(&["replay", s(&json)]);
        assert!(r.status.success(), "{what}: {}", stderr(&r));
    }
}

/// Where clap itself would end the program: no command is one `error:` line, and help
/// that cannot be written is an error, not a silent exit 0.
#[test]
fn no_command_and_unwritable_help_say_so() {
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: a command is required"), "{err}");
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = mctspo().args(["run", "--help"]).stdout(full).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).starts_with("error: cannot write to stdout"), "{}", stderr(&o));
    let o = run(&["--version"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("mctspo "));
}

#[test]
fn a_closed_pipe_ends_the_listing_quietly() {
    let mut child = mctspo()
        .args(["sweep", "--preset", "table1", "--list", "--out", "/nonexistent"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    // The reader is gone (as with `| head -1`).
    let o = child.wait_with_output().unwrap();
    assert!(first.starts_with("0 env=acrobot"));
    assert_ne!(o.status.code(), Some(101), "no panic");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

/// Bad input: exit 2, one `error:` line naming the problem, and nothing written.
#[test]
fn sizes_and_values_that_make_no_sense_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let o = s(&out);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "run",
                "--env",
                "acrobot",
                "--algo",
                "mctspo",
                "--n-ca",
                "100000000000",
                "--out",
                o,
            ],
            "[1, 1024]",
        ),
        (
            vec![
                "run",
                "--env",
                "acrobot",
                "--algo",
                "deep-ga",
                "--population",
                "10000000000",
                "--out",
                o,
            ],
            "[2, 1000000]",
        ),
        (
            vec!["run", "--env", "acrobot", "--algo", "mctspo", "--threads", "10000", "--out", o],
            "from 1 to 1024",
        ),
        (
            vec!["run", "--env", "acrobot", "--algo", "mctspo", "--threads", "0", "--out", o],
            "from 1 to 1024",
        ),
        (vec!["sweep", "--preset", "quick", "--jobs", "0", "--out", o], "from 1 to 1024"),
        (
            vec!["sweep", "--preset", "quick", "--scale", "1e30", "--dry-run", "--out", o],
            "more than the largest budget",
        ),
        (
            vec!["run", "--env", "acrobot", "--algo", "mctspo", "--steps", "1e16", "--out", o],
            "--steps 1e16",
        ),
        (
            vec![
                "run",
                "--env",
                "mountain-car",
                "--algo",
                "mctspo",
                "--param",
                "y_goal",
                "--out",
                o,
            ],
            "--param y_goal: expected KEY=VALUE",
        ),
        (
            vec![
                "run",
                "--env",
                "mountain-car",
                "--algo",
                "mctspo",
                "--param",
                "power=abc",
                "--out",
                o,
            ],
            "`abc` is not a number",
        ),
        (
            vec![
                "run",
                "--env",
                "mountain-car",
                "--algo",
                "mctspo",
                "--param",
                "power=0.002",
                "--param",
                "power=0.003",
                "--out",
                o,
            ],
            "given twice",
        ),
        (
            vec![
                "sweep",
                "--preset",
                "quick",
                "--param",
                "power=0.002",
                "--param",
                "power=0.003",
                "--dry-run",
                "--out",
                o,
            ],
            "given twice",
        ),
        (
            vec!["sweep", "--preset", "quick", "--shard", "3/2", "--dry-run", "--out", o],
            "--shard 3/2",
        ),
        (
            vec!["sweep", "--preset", "quick", "--only", "0", "--shard", "1/2", "--out", o],
            "select no run together",
        ),
        (
            vec!["run", "--env", "acrobot", "--algo", "mctspo", "--count", "sometimes", "--out", o],
            "[possible values: nominal, real]",
        ),
    ];
    for (args, says) in cases {
        let r = run(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        let err = stderr(&r);
        assert!(err.starts_with("error:"), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?} should say {says}: {err}");
        assert!(!out.exists(), "{args:?} wrote into --out");
    }
}

#[test]
fn a_huge_setting_gives_a_short_label() {
    let dir = tempfile::tempdir().unwrap();
    let r = run(&[
        "run",
        "--env",
        "acrobot",
        "--algo",
        "mctspo",
        "--k",
        "1e300",
        "--c",
        "1e308",
        "--steps",
        "300",
        "--quiet",
        "--out",
        s(dir.path()),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(dir.path().join("acrobot/mctspo-k1e300_a0.5_c1e308/trial-0.json").exists());
}

#[test]
fn sigterm_stops_a_sweep_with_one_line_and_progress_in_its_records() {
    let dir = tempfile::tempdir().unwrap();
    let child = mctspo()
        .args([
            "sweep",
            "--preset",
            "quick",
            "--envs",
            "acrobot",
            "--algos",
            "mctspo",
            "--trials",
            "2",
            "--jobs",
            "1",
            "--out",
            s(dir.path()),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let json = dir.path().join("acrobot/mctspo-k0.5_a0.5_c1.414/trial-0.json");
    // Wait until the first run has recorded progress (its files are refreshed every 1%
    // of the budget).
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Ok(r) = RunRecord::read(&json)
            && r.env_steps > 0
        {
            break;
        }
        assert!(Instant::now() < deadline, "no progress recorded");
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    let err = stderr(&o);
    let line = err.lines().find(|l| l.contains("stopped by SIGTERM")).expect(&err);
    assert!(line.contains("0 run(s) finished") && line.contains("rerun on resume: 0"), "{line}");
    let r = RunRecord::read(&json).unwrap();
    assert_eq!(r.status, Status::Running);
    assert!(r.env_steps > 0 && r.env_steps < r.setup.budget);
    let csv = std::fs::read_to_string(json.with_extension("csv")).unwrap();
    assert!(csv.lines().count() > 1, "the curve so far is in the file");
    assert!(line.ends_with("(from their checkpoints)"), "{line}");
    assert!(json.with_extension("ckpt").exists(), "the run in flight wrote its checkpoint");
}

#[test]
fn a_run_whose_every_episode_diverges_is_failed_and_never_averaged() {
    let dir = tempfile::tempdir().unwrap();
    // Gravity NaN: the state is NaN after the first step of every episode.
    let xml = std::fs::read_to_string(crate::support::repo_file("models/hopper.xml"))
        .unwrap()
        .replace("gravity=\"0 0 -9.8\"", "gravity=\"0 0 nan\"");
    assert!(xml.contains("nan"));
    let model = dir.path().join("nan_hopper.xml");
    std::fs::write(&model, xml).unwrap();
    let out = dir.path().join("o");
    let r = run(&[
        "run",
        "--env",
        "hopper",
        "--algo",
        "mctspo",
        "--model",
        s(&model),
        "--steps",
        "5000",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert_ne!(r.status.code(), Some(0));
    assert!(stderr(&r).contains("recorded as failed"), "{}", stderr(&r));
    let digest = mctspo::envs::registry::model_digest(&std::fs::read(&model).unwrap());
    let record = RunRecord::read(
        &out.join(format!("hopper@model={digest}/mctspo-k0.5_a0.5_c10/trial-0.json")),
    )
    .unwrap();
    assert_eq!(record.status, Status::Failed);
    assert_eq!(record.nan_resets, record.episodes);
    // Each diverged episode scored as a fall: 0 so far, then the fall's -1.
    assert_eq!(record.best_return, None, "a failed run states no result");
    let t = run(&["table", s(&out)]);
    assert!(t.status.success(), "{}", stderr(&t));
    let text = String::from_utf8_lossy(&t.stdout);
    assert!(text.contains("failed"), "{text}");
    assert!(!text.contains("| -1 |") && !text.contains("**-1**"), "{text}");
}

#[test]
fn resume_lists_a_failed_run_and_reruns_it_only_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let args = ONE_DEEP_GA_RUN;
    let o = mctspo().args(args).args(["--out", s(dir.path())]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let json = dir.path().join("mountain-car/deep-ga-p100/trial-0.json");
    let mut r = RunRecord::read(&json).unwrap();
    r.status = Status::Failed;
    std::fs::write(&json, r.to_json_pretty()).unwrap();
    // Not rerun: listed, and the sweep is not whole, so it exits 1.
    let o = mctspo().args(args).args(["--out", s(dir.path())]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("failed before, not rerun"), "{}", stderr(&o));
    assert_eq!(RunRecord::read(&json).unwrap().status, Status::Failed);
    let o = mctspo().args(args).args(["--retry-failed", "--out", s(dir.path())]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(RunRecord::read(&json).unwrap().status, Status::Complete);
}

#[test]
fn table_check_and_plot_refuse_the_same_damaged_curve() {
    let dir = tempfile::tempdir().unwrap();
    let o = mctspo().args(ONE_DEEP_GA_RUN).args(["--out", s(dir.path())]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = dir.path().join("mountain-car/deep-ga-p100/trial-0.csv");
    std::fs::write(&csv, "env,algo,config,trial,env_steps,episodes,best_return,wall_s\n").unwrap();
    let thresholds = dir.path().join("t.csv");
    std::fs::write(
        &thresholds,
        "env,algo,config,min_mean_best_return\nmountain-car,deep-ga,*,-1\n",
    )
    .unwrap();
    for args in [
        vec!["table", s(dir.path())],
        vec!["check", s(dir.path()), "--thresholds", s(&thresholds)],
        vec!["plot", s(dir.path()), "--out", s(&dir.path().join("p.svg"))],
    ] {
        let r = run(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains("trial-0.csv"), "{args:?}: {}", stderr(&r));
    }
}

#[test]
fn a_sweep_whose_stderr_reader_leaves_stops_quietly_instead_of_hanging() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = mctspo()
        .args(["sweep", "--preset", "quick", "--envs", "mountain-car", "--algos", "mctspo"])
        .args(["--trials", "3", "--scale", "0.3", "--jobs", "1", "--out", s(dir.path())])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read the first `done` line, then close the pipe as `2>&1 | head -1` does.
    let mut first = String::new();
    BufReader::new(child.stderr.take().unwrap()).read_line(&mut first).unwrap();
    assert!(first.starts_with("done 0 "), "{first}");
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(120) {
            child.kill().unwrap();
            panic!("the sweep kept running after its stderr closed");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    // SIGPIPE's status, or 0 if every run was done before a write failed.
    assert!(matches!(status.code(), Some(141) | Some(0)), "{status:?}");
    // What it left is whole: every record is complete or resumable, none torn.
    for entry in std::fs::read_dir(dir.path().join("mountain-car/mctspo-k0.5_a0.5_c1.414")).unwrap()
    {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let status = RunRecord::read(&path).unwrap().status;
            assert!(matches!(status, Status::Complete | Status::Running), "{path:?}");
        }
    }
}

/// The second round's bad-input cases: each a clear one-line error (exit 2) that names its
/// limit in the number's shortest form, checked before anything is written.
#[test]
fn limits_are_named_and_numbers_are_short() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["run", "--env", "acrobot", "--algo", "mctspo", "--alpha", "1e300"], "--alpha 1e300 is"),
        (&["run", "--env", "acrobot", "--algo", "mctspo", "--steps", "1e16"], "from 1 to 1e15"),
        (
            &["bench", "--seconds", "1e300"],
            "--seconds 1e300: expected a number of seconds in (0, 3600]",
        ),
        (
            &["sweep", "--preset", "quick", "--trials", "4294967295", "--list"],
            "expected 1 to 10000",
        ),
        (
            &["sweep", "--preset", "quick", "--param", "power=0.001,0.001"],
            "value 0.001 is listed twice",
        ),
        (
            &["run", "--env", "mountain-car", "--param", "power=2e300", "--algo", "mctspo"],
            "power=2e300 of env",
        ),
        (
            &["sweep", "--preset", "quick", "--scale", "1e300"],
            "--scale 1e300: acrobot's budget would be",
        ),
        (
            &["sweep", "--preset", "quick", "--scale", "1e300", "--dry-run"],
            "--scale 1e300: acrobot's budget would be",
        ),
        (&["sweep", "--preset", "quick", "--scale=-1e300"], "--scale -1e300: expected"),
        (&["compare", "a", "b", "--alpha", "1e300"], "--alpha 1e300: expected a number"),
    ];
    for (args, needle) in cases {
        let mut all: Vec<&str> = args.to_vec();
        if args[0] != "bench" && args[0] != "compare" {
            all.extend_from_slice(&["--out", s(&out)]);
        }
        let o = run(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = stderr(&o);
        assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
        assert!(e.starts_with("error: ") && e.contains(needle), "{args:?}: {e}");
        assert!(e.len() < 200, "{args:?}: a short line: {e}");
    }
    assert!(!out.exists(), "nothing written for bad input");
    // `--out` naming a file: that is the one error, before any checkpoint is looked for.
    let o =
        run(&["run", "--env", "acrobot", "--algo", "mctspo", "--steps", "100", "--out", s(&file)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o), format!("error: --out {}: not a directory\n", s(&file)));
    // A legal extreme parameter makes a short label, not a 300-digit file name.
    let o = run(&[
        "run",
        "--env",
        "mountain-car",
        "--param",
        "power=1e-300",
        "--algo",
        "deep-ga",
        "--steps",
        "200",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("mountain-car@power=1e-300/deep-ga-p100/trial-0.json").exists());
}

/// A second `run` of a run that one is running exits 2 naming the holder; it writes
/// nothing.
#[test]
fn a_second_writer_of_a_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args = [
        "run",
        "--env",
        "acrobot",
        "--algo",
        "deep-ga",
        "--steps",
        "3e6",
        "--threads",
        "1",
        "--quiet",
        "--checkpoint-every",
        "0",
        "--out",
        s(&out),
    ];
    let mut first =
        mctspo().args(args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let claim = out.join("acrobot/deep-ga-p100/trial-0.claim");
    let t0 = Instant::now();
    while !claim.exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(claim.exists(), "the first run holds a claim");
    let second = run(&args);
    let _ = first.kill();
    let _ = first.wait();
    assert_eq!(second.status.code(), Some(2));
    let e = stderr(&second);
    assert!(e.contains("is being run by another process (pid=") && e.contains("host="), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

/// Every command with both standard streams closed ends quietly: 0 or 141, never a panic
/// (101) or an abort.
#[test]
fn every_command_ends_quietly_with_both_streams_closed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let bin = env!("CARGO_BIN_EXE_mctspo");
    let made = run(&[
        "sweep",
        "--preset",
        "quick",
        "--envs",
        "acrobot",
        "--algos",
        "deep-ga",
        "--scale",
        "0.01",
        "--trials",
        "1",
        "--out",
        s(&out),
    ]);
    assert!(made.status.success(), "{}", stderr(&made));
    let record = out.join("acrobot/deep-ga-p100/trial-0.json");
    let o = s(&out);
    let commands: Vec<String> = vec![
        "envs".into(),
        format!("table {o}"),
        format!("table {o} --stat success --format csv"),
        format!("export {o} --out {o}/x"),
        format!("plot {o} --out {o}/f.svg"),
        format!("sweep --preset quick --list --out {o}"),
        format!(
            "sweep --preset quick --envs acrobot --algos deep-ga --scale 0.01 --trials 2 --out {o}"
        ),
        format!("replay {}", s(&record)),
        "bench --what env --env acrobot --seconds 0.1".into(),
        format!("run --env acrobot --algo deep-ga --steps 2000 --out {o}/r"),
        format!("compare {o} {o}"),
    ];
    for c in &commands {
        let status =
            Command::new("sh").arg("-c").arg(format!("exec {bin} {c} >&- 2>&-")).status().unwrap();
        let code = status.code();
        assert!(code == Some(0) || code == Some(141), "{c}: {status:?}");
    }
}

/// An evaluation that cannot fit the budget even once is refused (it would run the whole
/// evaluation, 50 times the budget here); the record says `failed` with the reason.
#[test]
fn an_evaluation_longer_than_the_budget_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "run",
        "--env",
        "acrobot",
        "--algo",
        "deep-ga",
        "--episodes-per-eval",
        "100",
        "--steps",
        "200",
        "--quiet",
        "--out",
        s(dir.path()),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("--episodes-per-eval 100") && e.contains("more than the budget 200"), "{e}");
    let found = walk_records(dir.path());
    assert_eq!(found.len(), 1, "{found:?}");
    let r = RunRecord::read(&found[0]).unwrap();
    assert_eq!((r.status, r.env_steps), (Status::Failed, 0));
}

fn walk_records(dir: &Path) -> Vec<PathBuf> {
    files_under(dir).into_iter().filter(|p| p.extension().is_some_and(|x| x == "json")).collect()
}

/// The documented largest population is refused up front with the memory it would need,
/// never an abort in the allocator (two generations of 1e6 policies are about 90 GB).
#[test]
fn a_population_beyond_memory_is_refused_with_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "run",
        "--env",
        "acrobot",
        "--algo",
        "deep-ga",
        "--population",
        "1000000",
        "--steps",
        "1000",
        "--quiet",
        "--out",
        s(dir.path()),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--population 1000000 is out of range") && e.contains("90.1 GB"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

/// A seed chain whose folded parameters overflow (magnitudes of 1e308) is no policy a run
/// kept: replay refuses it, naming the first link that makes them non-finite, instead of
/// scoring its NaN actions' cut episode as the record's own return.
#[test]
fn replay_refuses_a_chain_whose_parameters_are_not_finite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = run(&[
        "run",
        "--env",
        "acrobot",
        "--algo",
        "deep-ga",
        "--steps",
        "3000",
        "--threads",
        "1",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = out.join("acrobot/deep-ga-p100/trial-0.json");
    let o = run(&["replay", s(&json)]);
    assert!(o.status.success(), "the intact record replays: {}", stderr(&o));
    let mut record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let chain = record["best_policy"]["chain"].as_array_mut().unwrap();
    // A chain of one link is an initialisation, whose magnitude the fold ignores: make
    // it two links long.
    if chain.len() < 2 {
        chain.push(serde_json::json!([7, 0.5]));
    }
    for link in chain.iter_mut() {
        link[1] = serde_json::json!(1e308);
    }
    std::fs::write(&json, serde_json::to_string_pretty(&record).unwrap()).unwrap();
    let o = run(&["replay", s(&json)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.starts_with("error: cannot replay ")
            && e.contains("best_policy.chain[1] (seed ")
            && e.contains("magnitude 1e308) makes the folded parameters non-finite"),
        "{e}"
    );
    assert!(o.stdout.is_empty(), "no return printed");
}

/// A dead claimant's claim plus an empty takeover lock (a crash between creating the lock
/// and writing it): the run is held only while the lock is young, the note names the
/// lock rather than the dead claimant, and a sweep that leaves the run undone says so in
/// its summary (`undone=1`) and exits 1; once the lock is old, the sweep takes the run.
#[test]
fn an_empty_takeover_lock_leaves_the_run_undone_and_the_sweep_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args = [&ONE_DEEP_GA_RUN[..], &["--out", s(&out)]].concat();
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(summary.trim_end().ends_with(" mismatched=0 undone=0"), "{summary}");
    let cell = out.join("mountain-car/deep-ga-p100");
    let json = cell.join("trial-0.json");
    let mut r = RunRecord::read(&json).unwrap();
    r.status = Status::Running;
    std::fs::write(&json, r.to_json_pretty()).unwrap();
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default().trim().to_string();
    let host = if host.is_empty() { "?".to_string() } else { host };
    std::fs::write(cell.join("trial-0.claim"), format!("pid={dead} host={host}\n")).unwrap();
    let lock = cell.join("trial-0.claim.takeover");
    std::fs::write(&lock, "").unwrap();
    let o = run(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    let summary = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(summary.contains(" held_elsewhere=1 ") && summary.contains(" undone=1"), "{summary}");
    assert!(
        e.contains("held elsewhere (takeover lock trial-0.claim.takeover with no holder"),
        "{e}"
    );
    assert!(!e.contains(&format!("pid={dead}")), "the dead claimant is not the holder: {e}");
    assert_eq!(e.lines().filter(|l| l.starts_with("error:")).count(), 1, "{e}");
    assert!(e.lines().last().unwrap().starts_with("error: 1 planned run(s) left undone"), "{e}");
    // Old enough, the lock is abandoned like any other, and the run is done.
    let old = std::time::SystemTime::now() - Duration::from_secs(3600);
    std::fs::File::options().write(true).open(&lock).unwrap().set_modified(old).unwrap();
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(summary.starts_with("sweep ran=1 ") && summary.contains(" undone=0"), "{summary}");
    assert_eq!(RunRecord::read(&json).unwrap().status, Status::Complete);
    assert!(leftovers(&out).is_empty(), "{:?}", leftovers(&out));
}

/// A complete record whose fields no run writes (a budget of 0, a setting that is not a
/// value of its flag) is damaged, not of another plan: resume says which file and field,
/// sets it aside as `.damaged` (an earlier one is never replaced) and reruns the run
/// without `--rerun-mismatched`; a `run` of it does the same. A record with another
/// valid setting is still of another plan, kept.
#[test]
fn a_damaged_record_is_named_set_aside_and_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args = [&ONE_DEEP_GA_RUN[..], &["--out", s(&out)]].concat();
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let cell = out.join("mountain-car/deep-ga-p100");
    let (json, csv) = (cell.join("trial-0.json"), cell.join("trial-0.csv"));
    let whole = curve_without_wall(&csv);
    let original = std::fs::read_to_string(&json).unwrap();
    let budget = RunRecord::read(&json).unwrap().setup.budget;
    let damages: [(&str, String, &str); 3] = [
        (
            "budget 0",
            original.replace(&format!("\"budget\": {budget},"), "\"budget\": 0,"),
            "budget is 0: expected 1 to 1e15 env steps",
        ),
        (
            "a word for a number",
            original.replace("\"population\": 100,", "\"population\": \"big\","),
            "config.population is \"big\": not a value --population takes",
        ),
        (
            "out of range",
            original.replace("\"population\": 100,", "\"population\": 0,"),
            "config.population is 0: expected a whole number in [2, 1000000]",
        ),
    ];
    for (n, (what, damaged, why)) in damages.iter().enumerate() {
        assert_ne!(damaged, &original, "{what}");
        std::fs::write(&json, damaged).unwrap();
        let o = run(&args);
        let e = stderr(&o);
        assert!(o.status.success(), "{what}: {e}");
        assert!(
            e.contains(&format!("damaged record {}: {why}", json.display())),
            "{what}: names the file, the field and what is wrong: {e}"
        );
        assert!(!e.contains("another plan"), "{what}: {e}");
        let kept = if n == 0 {
            "trial-0.json.damaged".into()
        } else {
            format!("trial-0.json.damaged.{}", n + 1)
        };
        assert!(
            e.contains(&format!("set aside the damaged record {} as {kept}", json.display())),
            "{what}: {e}"
        );
        assert_eq!(&std::fs::read_to_string(cell.join(&kept)).unwrap(), damaged, "{what}: kept");
        assert_eq!(curve_without_wall(&csv), whole, "{what}: rerun to the same curve");
        let r = RunRecord::read(&json).unwrap();
        assert!(r.status == Status::Complete && r.setup.budget == budget, "{what}: a new record");
    }
    // `run` of the same run.
    std::fs::write(&json, &damages[0].1).unwrap();
    let o = run(&[
        "run",
        "--env",
        "mountain-car",
        "--algo",
        "deep-ga",
        "--steps",
        &budget.to_string(),
        "--threads",
        "1",
        "--quiet",
        "--out",
        s(&out),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("damaged record") && e.contains("set aside as trial-0.json.damaged.4"),
        "{e}"
    );
    assert_eq!(curve_without_wall(&csv), whole);
    // Another valid setting: a record of another plan, kept, as before.
    let other = original.replace("\"elites\": 3,", "\"elites\": 2,");
    assert_ne!(other, original);
    std::fs::write(&json, other).unwrap();
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("recorded with other settings (elites)"), "{}", stderr(&o));
}
