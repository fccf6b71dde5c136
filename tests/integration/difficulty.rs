//! The researcher's workflow of issue 26 end to end: the `difficulty` preset, the
//! `--by-param` table and figure over a real (tiny) sweep, `sweep --model` runs under
//! their own env label, and a selection that selects nothing saying why.

use std::path::Path;
use std::process::Output;

use sha2::Digest;

use crate::support::files_under;

fn mctspo(args: &[&str]) -> Output {
    crate::support::mctspo().args(args).output().unwrap()
}

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// Exit 2 with one `error:` line on stderr.
fn refused(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8(out.stderr.clone()).unwrap();
    assert!(err.starts_with("error: ") && err.lines().count() == 1, "{err}");
    err
}

#[test]
fn the_difficulty_preset_is_the_papers_study() {
    let text = ok(&mctspo(&["sweep", "--preset", "difficulty", "--list", "--out", "/x"]));
    let lines: Vec<&str> = text.lines().collect();
    // MountainCar: 5 powers x 3 families x 5 trials; Hopper: 4 targets x 3 x 5.
    assert_eq!(*lines.last().unwrap(), "total runs=135 env_steps=1575000000");
    for power in ["", "@power=0.002", "@power=0.0025", "@power=0.003", "@power=0.004"] {
        for cell in ["algo=mctspo config=k0.5_a0.5_c1.414", "algo=deep-ga config=p1000"] {
            let n = lines
                .iter()
                .filter(|l| l.contains(&format!(" env=mountain-car{power} {cell} ")))
                .filter(|l| l.ends_with("steps=5000000"))
                .count();
            assert_eq!(n, 5, "mountain-car{power} {cell}");
        }
    }
    // Hopper's default target (3, the paper's 2 m walk) carries no label part.
    for target in ["@target_x=1.5", "@target_x=2", "@target_x=2.5", ""] {
        let n = lines
            .iter()
            .filter(|l| l.contains(&format!(" env=hopper{target} algo=trpo config=kl1 ")))
            .count();
        assert_eq!(n, 5, "hopper{target}");
    }
    // A --param grid of the same parameter replaces the preset's.
    let text = ok(&mctspo(&[
        "sweep",
        "--preset",
        "difficulty",
        "--envs",
        "mountain-car",
        "--param",
        "power=0.003",
        "--list",
        "--out",
        "/x",
    ]));
    assert!(text.lines().filter(|l| l.contains(" env=")).all(|l| l.contains("@power=0.003 ")));
    assert!(text.ends_with("total runs=15 env_steps=75000000\n"), "{text}");
}

#[test]
fn by_param_reports_a_statistic_against_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    // The difficulty preset's MountainCar runs of Deep GA at 1000 steps, with `extra`.
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", "--preset", "difficulty", "--envs", "mountain-car"];
        args.extend(["--algos", "deep-ga", "--set", "mountain-car.steps=1000", "--out", out]);
        args.extend(extra);
        ok(&mctspo(&args))
    };
    sweep(&["--set", "deep-ga.population=20", "--trials", "2", "--jobs", "2"]);
    let md = ok(&mctspo(&["table", out, "--by-param", "power", "--stat", "success"]));
    assert!(md.starts_with("### mountain-car: success against power\n"), "{md}");
    let header = md.lines().find(|l| l.starts_with("| Algorithm")).unwrap();
    assert_eq!(
        header,
        "| Algorithm | Config | power=0.0015 | power=0.002 | power=0.0025 | power=0.003 | \
         power=0.004 |"
    );
    let row = md.lines().find(|l| l.starts_with("| deep-ga | p20 |")).unwrap();
    // Five cells, each a success rate with its count of 2 trials.
    assert_eq!(row.matches("/2)").count(), 5, "{row}");

    // The tidy CSV: one row per value, its counts those of the records.
    let csv =
        ok(&mctspo(&["table", out, "--by-param", "power", "--stat", "success", "--format", "csv"]));
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "env,param,value,algo,config,statistic,stat_value,n,successes,stderr");
    assert_eq!(rows.len(), 6, "{csv}");
    let values: Vec<&str> = rows[1..].iter().map(|r| r.split(',').nth(2).unwrap()).collect();
    assert_eq!(values, ["0.0015", "0.002", "0.0025", "0.003", "0.004"]);
    for r in &rows[1..] {
        let cells: Vec<&str> = r.split(',').collect();
        assert_eq!(cells[7], "2", "{r}");
        let successes: f64 = cells[8].parse().unwrap();
        let rate: f64 = cells[6].parse().unwrap();
        assert_eq!(rate, successes / 2.0, "{r}");
    }

    let steps = ok(&mctspo(&["table", out, "--by-param", "power", "--stat", "steps-to-goal"]));
    assert!(steps.contains("### mountain-car: steps-to-goal against power"), "{steps}");

    let svg = dir.path().join("difficulty.svg");
    let svg_arg = svg.to_str().unwrap();
    let printed = ok(&mctspo(&["plot", out, "--by-param", "power", "--out", svg_arg]));
    assert!(printed.contains("mountain-car: deep-ga p20 at power=0.0015,0.002,0.0025,0.003,0.004"));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("power"), "an SVG with the axis title");

    // A second config at one value: drawn beside the first, unless --configs keeps one.
    sweep(&["--set", "deep-ga.population=30", "--param", "power=0.004", "--trials", "1"]);
    let both = ok(&mctspo(&["plot", out, "--by-param", "power", "--out", svg_arg]));
    assert!(both.contains("mountain-car: deep-ga p20, deep-ga p30 at power="), "{both}");
    let one = ok(&mctspo(&[
        "plot",
        out,
        "--by-param",
        "power",
        "--configs",
        "deep-ga-p20",
        "--out",
        svg_arg,
    ]));
    assert!(one.contains("deep-ga p20") && !one.contains("p30"), "{one}");
    let e = refused(&mctspo(&[
        "plot",
        out,
        "--by-param",
        "power",
        "--configs",
        "p99",
        "--out",
        svg_arg,
    ]));
    assert!(e.contains("--configs p99") && e.contains("deep-ga-p30"), "{e}");

    // What the options cannot do says so, in one line.
    let e = refused(&mctspo(&["table", out, "--by-param", "target_x"]));
    assert!(e.contains("no run's task has that parameter"), "{e}");
    let e = refused(&mctspo(&["plot", out, "--by-param", "power", "--logx", "--out", svg_arg]));
    assert!(e.contains("--logx"), "{e}");
    let e = refused(&mctspo(&["plot", out, "--stat", "success", "--out", svg_arg]));
    assert!(e.contains("--by-param"), "{e}");
}

fn write_hopper_model(dir: &Path) -> std::path::PathBuf {
    let robot = mctspo::envs::mujoco::robots::robot("hopper").unwrap();
    let path = dir.join("my-hopper.xml");
    std::fs::write(&path, robot.xml).unwrap();
    path
}

/// Every file under `dir`, relative to it.
fn files(dir: &Path) -> Vec<String> {
    files_under(dir)
        .iter()
        .map(|p| p.strip_prefix(dir).unwrap().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn a_model_run_and_a_stock_run_share_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_hopper_model(dir.path());
    let digest: String = sha2::Sha256::digest(std::fs::read(&model).unwrap())[..4]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let (stock, with_model) = (dir.path().join("stock"), dir.path().join("model"));
    let base = [
        "sweep",
        "--preset",
        "quick",
        "--envs",
        "hopper",
        "--algos",
        "deep-ga",
        "--set",
        "deep-ga.population=20",
        "--set",
        "hopper.steps=2000",
        "--trials",
        "1",
        "--jobs",
        "1",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        ok(&mctspo(&args))
    };
    run(&stock, &[]);
    run(&with_model, &["--model", model.to_str().unwrap()]);
    let label = format!("hopper@model={digest}");
    let stock_files = files(&stock);
    let model_files = files(&with_model);
    assert!(stock_files.iter().any(|f| f.starts_with("hopper/deep-ga-p20/trial-0.json")));
    let record = format!("{label}/deep-ga-p20/trial-0.json");
    assert!(model_files.contains(&record), "{model_files:?}");
    let runs = |fs: &[String]| -> Vec<String> {
        fs.iter().filter(|f| !f.starts_with(".sweep")).cloned().collect()
    };
    let (a, b) = (runs(&stock_files), runs(&model_files));
    assert!(a.iter().all(|f| !b.contains(f)), "shared: {a:?} {b:?}");
    // The two also land apart in one directory, and in the table.
    run(&with_model, &[]);
    let table = ok(&mctspo(&["table", with_model.to_str().unwrap()]));
    assert!(table.contains(&format!(" hopper | {label} |")), "{table}");
    // The record's curve rows name the same label.
    let csv = std::fs::read_to_string(with_model.join(format!("{label}/deep-ga-p20/trial-0.csv")))
        .unwrap();
    assert!(csv.lines().skip(1).all(|l| l.starts_with(&format!("{label},deep-ga,p20,0,"))));

    // Replay reruns the model run; once the file changes, replay refuses.
    let json = with_model.join(&record);
    ok(&mctspo(&["replay", json.to_str().unwrap()]));
    let mut changed = std::fs::read_to_string(&model).unwrap();
    changed.push_str("\n<!-- edited -->\n");
    std::fs::write(&model, changed).unwrap();
    let e = refused(&mctspo(&["replay", json.to_str().unwrap()]));
    assert!(e.contains("changed since the run"), "{e}");

    // A classic task takes no model.
    let e = refused(&mctspo(&[
        "sweep",
        "--preset",
        "quick",
        "--model",
        model.to_str().unwrap(),
        "--list",
        "--out",
        "/x",
    ]));
    assert!(e.contains("acrobot, mountain-car, bipedal-walker take no model"), "{e}");
}
