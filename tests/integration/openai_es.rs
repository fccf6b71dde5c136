//! OpenAI-ES end to end: one seed gives one result whatever `--threads` (curve, record
//! and side file byte for byte but wall times), another seed another; episodes are
//! charged a horizon each under `--count nominal`; `replay` reruns the recorded best
//! perturbation to its recorded return.

use std::path::Path;

use crate::support::mctspo;
use crate::support::run_support::{curve_without_wall, read_record};

fn run(out: &Path, env: &str, seed: &str, threads: &str) -> std::path::PathBuf {
    let o = mctspo()
        .args(["run", "--env", env, "--algo", "openai-es", "--pairs", "8", "--steps", "6e4"])
        .args(["--seed", seed, "--threads", threads, "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.join(env).join("openai-es-sigma0.02_pairs8").join(format!("trial-{seed}.json"))
}

fn result(json: &Path) -> (serde_json::Value, String, Vec<u8>) {
    let mut record = read_record(json);
    let obj = record.as_object_mut().unwrap();
    obj.remove("wall_s");
    obj.remove("threads");
    let side = std::fs::read(json.with_extension("params.bin")).unwrap();
    (record, curve_without_wall(&json.with_extension("csv")), side)
}

#[test]
fn one_seed_gives_the_same_bytes_on_one_thread_and_on_two() {
    for env in ["mountain-car", "hopper"] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let one = result(&run(a.path(), env, "3", "1"));
        let two = result(&run(b.path(), env, "3", "2"));
        assert_eq!(one, two, "{env}");
        let other = result(&run(a.path(), env, "4", "2"));
        assert_ne!(one.1, other.1, "{env}: seeds 3 and 4 gave the same curve");
    }
}

#[test]
fn nominal_counting_charges_a_horizon_per_episode_and_replay_reruns_the_best() {
    let dir = tempfile::tempdir().unwrap();
    let json = run(dir.path(), "mountain-car", "1", "2");
    let record = read_record(&json);
    let horizon = mctspo::envs::registry::find("mountain-car").unwrap().horizon as u64;
    assert_eq!(record["count"], "nominal");
    assert_eq!(
        record["env_steps"].as_u64().unwrap(),
        horizon * record["episodes"].as_u64().unwrap()
    );
    assert!(record["real_env_steps"].as_u64().unwrap() <= record["env_steps"].as_u64().unwrap());
    // 16-episode generations; each complete one ends with its Adam step, a partial last
    // one (the budget ran out) with none.
    let episodes = record["episodes"].as_u64().unwrap();
    assert_eq!(episodes, 60_000u64.div_ceil(horizon));
    let generations = record["generations"].as_u64().unwrap();
    assert_eq!(generations, episodes / 16);
    assert_eq!(record["adam_steps"].as_u64().unwrap(), generations);
    let o = mctspo().arg("replay").arg(&json).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = String::from_utf8(o.stdout).unwrap();
    assert_eq!(line.trim(), format!("return={}", record["best_return"]));
}
