//! The run record as a contract: records written by the previous release (committed under
//! `tests/data/legacy-records/`, made by that release's binary) still read in `table`,
//! `check` and `replay`; replay works from any working directory, a TRPO run on a
//! relative `--model` path included; a flag of another algorithm is refused by name; and
//! each kind of error reaches the caller as its own variant.

use std::path::{Path, PathBuf};
use std::process::Output;

use mctspo::algos::{Algo, AlgoConfig, ConfigError, RawSettings, RunError};
use mctspo::envs::{EnvConfig, Family};
use mctspo::run::recorder::{BestPolicy, Count, NoProgress, RecordWriteError, RunRecord, Status};

use crate::support::run_support::{TestRun, run};

fn mctspo_in(dir: &Path, args: &[&str]) -> Output {
    crate::support::mctspo().current_dir(dir).args(args).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn legacy_dir() -> PathBuf {
    crate::support::repo_file("tests/data/legacy-records")
}

fn legacy_records() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for env in std::fs::read_dir(legacy_dir()).unwrap() {
        for run in std::fs::read_dir(env.unwrap().path()).unwrap() {
            for f in std::fs::read_dir(run.unwrap().path()).unwrap() {
                let p = f.unwrap().path();
                if p.extension().is_some_and(|e| e == "json") {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn records_of_the_previous_release_read_as_charged_real() {
    let paths = legacy_records();
    assert_eq!(paths.len(), 3);
    for p in &paths {
        let r = RunRecord::read(p).unwrap();
        assert_eq!(r.status, Status::Complete);
        assert_eq!(r.count, Count::Real, "{}", p.display());
        assert_eq!(r.real_env_steps(), r.env_steps);
        assert!(r.best_policy.is_some());
        // Keys this build does not model are kept, so a rewrite loses nothing.
        assert!(!r.extra.is_empty());
        let again: RunRecord = serde_json::from_str(&r.to_json_pretty()).unwrap();
        assert_eq!(again, r);
    }
}

#[test]
fn table_check_and_replay_read_the_previous_release_records() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = legacy_dir();
    let dir_s = dir.to_str().unwrap();
    let o = mctspo_in(tmp.path(), &["table", dir_s, "--format", "csv"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    // Charged real steps, so their cells say so and never pool with nominal runs.
    for cell in ["k0.5_a0.5_c1.414_countreal", "p10_trunc4_countreal", "kl0.1_batch500_countreal"] {
        assert!(table.contains(cell), "{cell} in {table}");
    }
    let thresholds = tmp.path().join("t.csv");
    std::fs::write(
        &thresholds,
        "env,algo,config,min_mean_best_return\nmountain-car,mctspo,*,-1\nacrobot,deep-ga,*,-1\nmountain-car,trpo,*,-1\n",
    )
    .unwrap();
    let o = mctspo_in(tmp.path(), &["check", dir_s, "--thresholds", thresholds.to_str().unwrap()]);
    assert!(o.status.success(), "{}{}", text(&o.stdout), text(&o.stderr));
    for p in legacy_records() {
        let record = RunRecord::read(&p).unwrap();
        let recorded = record.best_return.unwrap();
        let o = mctspo_in(tmp.path(), &["replay", p.to_str().unwrap()]);
        let first = text(&o.stdout).lines().next().unwrap_or("").to_string();
        if record.setup.algo == Algo::Trpo.name() {
            // TRPO's arithmetic changed (f32 batched products): the record is read and
            // replayed, the return agrees to f32 rounding, and replay says why it is not
            // bit for bit.
            assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
            let ret: f64 = first.strip_prefix("return=").unwrap().parse().unwrap();
            assert!(
                (ret - recorded).abs() <= 1e-6 * recorded.abs().max(1.0),
                "{ret} vs {recorded}"
            );
            assert!(text(&o.stderr).contains("forward kernel"), "{}", text(&o.stderr));
        } else {
            assert!(o.status.success(), "{}: {}", p.display(), text(&o.stderr));
            assert_eq!(first, format!("return={recorded}"));
        }
    }
}

#[test]
fn a_trpo_run_on_a_relative_model_path_replays_from_another_directory() {
    let work = tempfile::tempdir().unwrap();
    std::fs::create_dir(work.path().join("robots")).unwrap();
    let model = crate::support::repo_file("models/hopper.xml");
    std::fs::copy(&model, work.path().join("robots/my_hopper.xml")).unwrap();
    let o = mctspo_in(
        work.path(),
        &[
            "run",
            "--env",
            "hopper",
            "--algo",
            "trpo",
            "--model",
            "robots/my_hopper.xml",
            "--batch",
            "500",
            "--steps",
            "1000",
            "--out",
            "out",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    // A run on another body is labelled with its file's digest.
    let digest = mctspo::envs::registry::model_digest(&std::fs::read(&model).unwrap());
    let record =
        work.path().join(format!("out/hopper@model={digest}/trpo-kl0.1_batch500/trial-0.json"));
    let r = RunRecord::read(&record).unwrap();
    let recorded_model = r.setup.config["model"].as_str().unwrap();
    assert!(Path::new(recorded_model).is_absolute(), "{recorded_model}");
    let elsewhere = tempfile::tempdir().unwrap();
    let o = mctspo_in(elsewhere.path(), &["replay", record.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout).lines().next().unwrap(),
        format!("return={}", r.best_return.unwrap())
    );
}

#[test]
fn a_flag_of_another_algorithm_exits_2_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    for (algo, flag, value) in
        [("trpo", "--population", "30"), ("mctspo", "--max-kl", "1"), ("deep-ga", "--n-ca", "8")]
    {
        let o = mctspo_in(
            tmp.path(),
            &[
                "run", "--env", "acrobot", "--algo", algo, flag, value, "--steps", "100", "--out",
                "o",
            ],
        );
        assert_eq!(o.status.code(), Some(2));
        let first = text(&o.stderr).lines().next().unwrap_or("").to_string();
        assert_eq!(first, format!("error: {flag} does not apply to --algo {algo}"));
        assert!(!tmp.path().join("o").exists(), "nothing written for a refused run");
    }
    // A flag given twice is refused too, not silently the last.
    let o = mctspo_in(
        tmp.path(),
        &["run", "--env", "acrobot", "--algo", "mctspo", "--k", "0.3", "--k", "0.4", "--out", "o"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--k is given twice"), "{}", text(&o.stderr));
}

#[test]
fn every_flag_has_a_help_line_with_its_default() {
    let o = mctspo_in(Path::new("."), &["run", "--help"]);
    let help = text(&o.stdout);
    for (def, _) in mctspo::algos::registry::all_flags() {
        let flag = format!("--{} <VALUE>", def.flag);
        assert!(help.contains(&flag), "{flag} in run --help");
        assert!(help.contains(&format!("(default {})", def.default)), "{}", def.flag);
    }
}

fn spec(env: &str, out: &Path, model: Option<PathBuf>) -> TestRun {
    let env = EnvConfig::new(env, &[], model).unwrap();
    let algo = AlgoConfig::new(Algo::Mctspo, env.spec.family, &RawSettings::new()).unwrap();
    let spec = mctspo::run::RunSpec {
        env,
        steps: 500,
        count: Count::Nominal,
        seed: 0,
        trial: 0,
        threads: 1,
        out: out.to_path_buf(),
        checkpoint_every: None,
    };
    TestRun { spec, algo }
}

#[test]
fn each_error_kind_reaches_the_caller_as_its_own_variant() {
    let tmp = tempfile::tempdir().unwrap();
    // An engine error: a model file MuJoCo cannot load.
    let bad_model = tmp.path().join("bad.xml");
    std::fs::write(&bad_model, "<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>")
        .unwrap();
    let e = run(&spec("hopper", tmp.path(), Some(bad_model)), &NoProgress).unwrap_err();
    assert!(matches!(e, RunError::Env(_)), "{e:?}");
    // An I/O error: the output directory is a file.
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let e = run(&spec("acrobot", &file, None), &NoProgress).unwrap_err();
    assert!(matches!(e, RunError::Record(RecordWriteError::Io { .. })), "{e:?}");
    // A settings error.
    let e = AlgoConfig::new(Algo::Trpo, Family::Classic, &RawSettings::from_pairs(&[("k", "1")]))
        .unwrap_err();
    assert!(matches!(e, ConfigError::NotForAlgo { .. }));
    assert!(matches!(RunError::from(e), RunError::Config(_)));
    // A policy error keeps its own variant on the way up.
    let p = mctspo::policy::PolicyError::EmptyBatch(0);
    assert!(matches!(RunError::from(p), RunError::Policy(_)));
    // A record that cannot be read, and one that is not complete.
    let broken = tmp.path().join("broken.json");
    std::fs::write(&broken, "{ not json").unwrap();
    assert!(matches!(mctspo::algos::replay(&broken).unwrap_err(), RunError::ReadRecord(_)));
    let mut running = RunRecord::read(&legacy_records()[0]).unwrap();
    running.status = Status::Running;
    let path = tmp.path().join("running.json");
    std::fs::write(&path, running.to_json_pretty()).unwrap();
    let e = mctspo::algos::replay(&path).unwrap_err();
    assert!(matches!(e, RunError::Replay { .. }) && e.to_string().contains("running"), "{e}");
}

#[test]
fn replay_refuses_a_side_file_outside_the_run_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let trpo = legacy_records().into_iter().find(|p| p.to_str().unwrap().contains("trpo")).unwrap();
    let mut r = RunRecord::read(&trpo).unwrap();
    let Some(BestPolicy::ParamsFile { params_file, .. }) = &mut r.best_policy else { panic!() };
    *params_file = "../../elsewhere/trial-3.params.bin".into();
    let path = tmp.path().join("trial-3.json");
    std::fs::write(&path, r.to_json_pretty()).unwrap();
    let e = mctspo::algos::replay(&path).unwrap_err();
    assert!(e.to_string().contains("not a file name in the run's directory"), "{e}");
}
