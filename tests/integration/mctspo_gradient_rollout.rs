//! MCTSPO with gradient steps in its rollouts (`--rollout gradient`, docs/algorithms.md
//! §2.9), end to end: both modes give one result whatever `--threads` (curve, record and
//! side file byte for byte but wall times); what the record charged is MCTSPO's own
//! episodes plus every episode the TRPO iterations sampled; `replay` reruns the best
//! episode (a noise-free one, or a sampled one with its noise stream) to `best_return`
//! exactly; it runs on all six tasks; bad settings are one error line and exit 2.

use std::path::{Path, PathBuf};

use crate::support::mctspo;
use crate::support::run_support::{curve_without_wall, read_record};

/// The record under `out` (one run per directory).
fn record_under(out: &Path) -> PathBuf {
    let mut found = Vec::new();
    for env in std::fs::read_dir(out).unwrap() {
        for cfg in std::fs::read_dir(env.unwrap().path()).unwrap() {
            for f in std::fs::read_dir(cfg.unwrap().path()).unwrap() {
                let p = f.unwrap().path();
                if p.extension().is_some_and(|e| e == "json") {
                    found.push(p);
                }
            }
        }
    }
    assert_eq!(found.len(), 1, "{found:?}");
    found.pop().unwrap()
}

/// Runs `mctspo run` with `args` into `out`; returns the record's path.
fn run(out: &Path, args: &[&str]) -> PathBuf {
    let o = mctspo()
        .args(["run", "--algo", "mctspo", "--rollout", "gradient", "--quiet", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    record_under(out)
}

fn result(json: &Path) -> (serde_json::Value, String, Vec<u8>) {
    let mut record = read_record(json);
    let obj = record.as_object_mut().unwrap();
    obj.remove("wall_s");
    obj.remove("threads");
    let side = std::fs::read(json.with_extension("params.bin")).unwrap();
    (record, curve_without_wall(&json.with_extension("csv")), side)
}

/// `mctspo replay` of `json` prints exactly the record's best return.
fn assert_replays(json: &Path) {
    let record = read_record(json);
    let o = mctspo().arg("replay").arg(json).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = String::from_utf8(o.stdout).unwrap();
    let ret: f64 = line.trim().strip_prefix("return=").expect(&line).parse().unwrap();
    let recorded = record["best_return"].as_f64().unwrap();
    assert_eq!(ret.to_bits(), recorded.to_bits(), "{}: {line}", json.display());
}

/// Hopper under real counting: returns differ from the first leaf on, so the curve and
/// the best policy (often a sampled episode) depend on every rollout.
const HOPPER: &[&str] = &["--env", "hopper", "--count", "real", "--steps", "2e4", "--seed", "3"];

#[test]
fn each_mode_gives_the_same_bytes_on_one_thread_and_on_two() {
    for keep in ["value", "policy"] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let args = [HOPPER, &["--rollout-keep", keep, "--rollout-iterations", "2"]].concat();
        let args = [&args[..], &["--rollout-episodes", "4"]].concat();
        let one = result(&run(a.path(), &[&args[..], &["--threads", "1"]].concat()));
        let two = result(&run(b.path(), &[&args[..], &["--threads", "2"]].concat()));
        assert_eq!(one, two, "{keep}");
        assert!(one.1.lines().count() > 20, "{keep}: a curve that moves");
        let config = &one.0["config"];
        assert_eq!(
            (config["rollout"].as_str(), config["rollout_keep"].as_str()),
            (Some("gradient"), if keep == "value" { None } else { Some("policy") })
        );
        assert!(one.0["gradient_updates"].as_u64().unwrap() > 0, "{keep}");
        if keep == "policy" {
            assert!(one.0["pinned_nodes"].as_u64().unwrap() > 0);
        }
    }
}

#[test]
fn charged_steps_are_the_rollouts_episodes_plus_mctspos_own() {
    let horizon = mctspo::envs::registry::find("mountain-car").unwrap().horizon as u64;
    for keep in ["value", "policy"] {
        let dir = tempfile::tempdir().unwrap();
        let json = run(
            dir.path(),
            &[
                "--env",
                "mountain-car",
                "--steps",
                "4e4",
                "--rollout-keep",
                keep,
                "--rollout-iterations",
                "3",
                "--rollout-episodes",
                "4",
            ],
        );
        let r = read_record(&json);
        let n = |k: &str| r[k].as_u64().unwrap_or_else(|| panic!("{k} in {r}"));
        // Nominal: every episode, sampled or MCTSPO's own, one horizon.
        assert_eq!(n("env_steps"), horizon * n("episodes"), "{keep}");
        assert_eq!(n("gradient_env_steps"), horizon * n("gradient_episodes"), "{keep}");
        let own_episodes = n("episodes") - n("gradient_episodes");
        assert_eq!(n("env_steps") - n("gradient_env_steps"), horizon * own_episodes);
        // K = 3 batches of 4 episodes per leaf, the last leaf's cut by the budget.
        let per_leaf = 3 * 4;
        let leaves = n("gradient_rollouts");
        assert!(n("gradient_episodes") <= leaves * per_leaf, "{r}");
        assert!(n("gradient_episodes") > (leaves - 1) * per_leaf, "{r}");
        assert!(n("gradient_updates") <= leaves * 3);
        // Each leaf adds at least one episode of MCTSPO's own (its noise-free episode).
        assert!(own_episodes >= leaves, "{r}");
        assert!(n("env_steps") <= 40_000 && n("env_steps") > 40_000 - horizon);
        // Real counting: the charged steps are the steps that ran.
        let dir = tempfile::tempdir().unwrap();
        let json = run(
            dir.path(),
            &["--env", "mountain-car", "--steps", "2e4", "--count", "real", "--rollout-keep", keep],
        );
        let r = read_record(&json);
        assert_eq!(r["env_steps"], r["real_env_steps"]);
        assert!(r["gradient_env_steps"].as_u64().unwrap() < r["env_steps"].as_u64().unwrap());
    }
}

#[test]
fn replay_reruns_the_best_episode_in_both_modes_sampled_or_not() {
    // Hopper: its returns differ from the zero policy's from the start (the classic
    // tasks' best at these budgets is the root's 0).
    let mut kinds = Vec::new();
    for keep in ["value", "policy"] {
        for seed in ["1", "2"] {
            let dir = tempfile::tempdir().unwrap();
            let json = run(
                dir.path(),
                &[
                    "--env",
                    "hopper",
                    "--steps",
                    "1e4",
                    "--seed",
                    seed,
                    "--rollout-keep",
                    keep,
                    "--rollout-episodes",
                    "2",
                ],
            );
            let record = read_record(&json);
            let bp = &record["best_policy"];
            assert!(bp["params_file"].is_string(), "{bp}");
            kinds.push(bp["policy"].as_str().unwrap().to_string());
            assert_replays(&json);
        }
    }
    // Both kinds of best episode were replayed: the test covers the noise stream too.
    assert!(kinds.iter().any(|k| k == "gaussian"), "{kinds:?}");
    assert!(kinds.iter().any(|k| k == "deterministic"), "{kinds:?}");
}

#[test]
fn every_task_runs_and_replays() {
    for (env, steps) in [
        ("acrobot", "5e3"),
        ("mountain-car", "5e3"),
        ("bipedal-walker", "8e3"),
        ("hopper", "8e3"),
        ("half-cheetah", "8e3"),
        ("ant", "8e3"),
    ] {
        for keep in ["value", "policy"] {
            let dir = tempfile::tempdir().unwrap();
            let json = run(
                dir.path(),
                &[
                    "--env",
                    env,
                    "--steps",
                    steps,
                    "--rollout-keep",
                    keep,
                    "--rollout-episodes",
                    "2",
                    "--threads",
                    "2",
                ],
            );
            let record = read_record(&json);
            assert_eq!(record["status"], "complete", "{env}");
            assert!(record["gradient_rollouts"].as_u64().unwrap() > 0, "{env} {keep}");
            assert_replays(&json);
        }
    }
}

#[test]
fn bad_settings_are_one_error_line_and_exit_2() {
    for (args, says) in [
        (&["--rollout", "gradient", "--rollout-iterations", "0"][..], "--rollout-iterations 0"),
        (&["--rollout", "sideways"][..], "--rollout sideways"),
        (&["--rollout", "gradient", "--rollout-keep", "both"][..], "--rollout-keep both"),
        (&["--rollout-iterations", "3"][..], "applies only with --rollout gradient"),
        (&["--rollout", "none", "--rollout-keep", "policy"][..], "--rollout-keep applies only"),
        (&["--rollout", "gradient", "--parallel-leaves", "2"][..], "--parallel-leaves 2"),
        (&["--rollout", "gradient", "--rollout-max-kl", "0"][..], "--rollout-max-kl 0"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let o = mctspo()
            .args(["run", "--env", "acrobot", "--algo", "mctspo", "--steps", "1e3", "--out"])
            .arg(dir.path())
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: ") && err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // The same flag for another algorithm is named as not applying.
    let o = mctspo()
        .args(["run", "--env", "acrobot", "--algo", "trpo", "--rollout", "gradient", "--out"])
        .arg(tempfile::tempdir().unwrap().path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
