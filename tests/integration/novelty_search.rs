//! Novelty search end to end: one seed gives one result whatever `--threads`, another
//! seed another; both variants run, count every episode (the agents' own rollouts too)
//! and replay their best episode; every task writes the behaviour characteristic its
//! spec declares.

use std::path::Path;

use mctspo::envs::registry;
use mctspo::policy::{Activation, MlpActor, MlpShape};
use mctspo::rollout::{Episode, EpisodeRunner};

use crate::support::mctspo;
use crate::support::run_support::{curve_without_wall, read_record};

fn run(out: &Path, env: &str, variant: &str, seed: &str, threads: &str) -> std::path::PathBuf {
    let o = mctspo()
        .args(["run", "--env", env, "--algo", "novelty-search", "--variant", variant])
        .args(["--pairs", "6", "--agents", "3", "--steps", "5e4", "--seed", seed])
        .args(["--threads", threads, "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let config = format!("novelty-search-{variant}_m3_pairs6");
    out.join(env).join(config).join(format!("trial-{seed}.json"))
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
    for (env, variant) in [("mountain-car", "ns-es"), ("hopper", "nsr-es")] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let one = result(&run(a.path(), env, variant, "3", "1"));
        let two = result(&run(b.path(), env, variant, "3", "2"));
        assert_eq!(one, two, "{env} {variant}");
        let other = result(&run(a.path(), env, variant, "4", "2"));
        assert_ne!(one.1, other.1, "{env}: seeds 3 and 4 gave the same curve");
    }
}

#[test]
fn every_episode_is_counted_the_archive_grows_and_replay_reruns_the_best() {
    let dir = tempfile::tempdir().unwrap();
    for variant in ["ns-es", "nsr-es"] {
        let json = run(dir.path(), "acrobot", variant, "1", "2");
        let record = read_record(&json);
        let horizon = registry::find("acrobot").unwrap().horizon as u64;
        let episodes = record["episodes"].as_u64().unwrap();
        assert_eq!(episodes, 50_000u64.div_ceil(horizon));
        // 3 agents' first rollouts, then 12 perturbations and 1 rollout a generation.
        let generations = record["generations"].as_u64().unwrap();
        assert_eq!(generations, (episodes - 3) / 13);
        assert_eq!(record["archive_size"].as_u64().unwrap(), 3 + generations);
        let selections: u64 = record["agent_selections"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .sum();
        // The generation cut short by the budget has drawn its agent too.
        assert!(selections == generations || selections == generations + 1, "{selections}");
        let o = mctspo().arg("replay").arg(&json).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let line = String::from_utf8(o.stdout).unwrap();
        assert_eq!(line.trim(), format!("return={}", record["best_return"]));
    }
}

#[test]
fn every_task_writes_the_behaviour_its_spec_declares() {
    for spec in registry::all() {
        let env = mctspo::envs::EnvConfig::new(spec.name, &[], None).unwrap();
        let mut runner = EpisodeRunner::new(&env).unwrap();
        let shape = MlpShape::paper(spec.obs_dim, spec.act_dim, Activation::Relu).unwrap();
        let mut actor = MlpActor::zeros(shape);
        let mut ep = Episode::default();
        runner.run(&mut actor, &mut ep).unwrap();
        assert_eq!(ep.behaviour.len(), spec.behaviour.len(), "{}", spec.name);
        assert!(ep.behaviour.iter().all(|v| v.is_finite()), "{}: {:?}", spec.name, ep.behaviour);
    }
    // Known values: the zero network leaves the acrobot hanging (tip at (0, -2)) and the
    // mountain car where it settles from rest at -0.5 under gravity, in the valley.
    let run_zero = |name: &str| {
        let env = mctspo::envs::EnvConfig::new(name, &[], None).unwrap();
        let spec = env.spec;
        let mut runner = EpisodeRunner::new(&env).unwrap();
        let shape = MlpShape::paper(spec.obs_dim, spec.act_dim, Activation::Relu).unwrap();
        let mut ep = Episode::default();
        runner.run(&mut MlpActor::zeros(shape), &mut ep).unwrap();
        ep.behaviour
    };
    let tip = run_zero("acrobot");
    assert!(tip[0].abs() < 1e-9 && (tip[1] + 2.0).abs() < 1e-9, "{tip:?}");
    let car = run_zero("mountain-car");
    assert!((-1.2..=0.6).contains(&car[0]) && car[0] != -0.5, "{car:?}");
}
