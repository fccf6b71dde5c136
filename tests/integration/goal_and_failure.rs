//! What a run knows of its task's goal, and how it ends when something breaks:
//! - an infinite action acts as the action box's bound (the authors' tasks `np.clip` it)
//!   and a NaN action cuts the episode, which the run counts and goes past;
//! - TRPO rejects an update whose batch is not finite (an action beyond f32) and keeps
//!   its policy finite;
//! - a run that ends on an error leaves a `failed` record with the error's message, which
//!   a sweep does not take for a run in flight and `table` lists apart;
//! - the record says whether the best episode ended on the goal and when the first goal
//!   episode came, and `table --stat success|steps-to-goal` read those.

use std::path::Path;
use std::process::Output;

use mctspo::algos::trpo::surrogate::SurrogateBatch;
use mctspo::algos::trpo::trpo_step::trpo_step;
use mctspo::envs::EnvConfig;
use mctspo::policy::gaussian_mlp::GaussianMlp;
use mctspo::rollout::{ConstantActor, Cut, Episode, EpisodeRunner};
use mctspo::run::recorder::{RunRecord, Status};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run(args: &[&str]) -> Output {
    crate::support::mctspo().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn episode(env: &str, action: Vec<f32>) -> Episode {
    let config = EnvConfig::new(env, &[], None).unwrap();
    let mut runner = EpisodeRunner::new(&config).unwrap();
    let mut ep = Episode::default();
    runner.run(&mut ConstantActor(action), &mut ep).unwrap();
    ep
}

#[test]
fn an_infinite_action_acts_as_the_bound_of_the_action_box() {
    for (env, dims) in [("bipedal-walker", 4), ("hopper", 3), ("half-cheetah", 6), ("ant", 8)] {
        let mut huge = vec![0.25f32; dims];
        let mut bound = huge.clone();
        (huge[0], bound[0]) = (f32::INFINITY, 1.0);
        (huge[dims - 1], bound[dims - 1]) = (f32::NEG_INFINITY, -1.0);
        let (a, b) = (episode(env, huge), episode(env, bound));
        assert_eq!(a.cut, None, "{env}: an infinite action is no engine failure");
        assert_eq!((a.len(), a.ret, a.terminated), (b.len(), b.ret, b.terminated), "{env}");
        assert_eq!(a.obs, b.obs, "{env}: the same states as at the bound");
    }
}

#[test]
fn a_nan_action_cuts_the_episode_as_a_fall_and_the_runner_goes_on() {
    for (env, dims, fall) in [("bipedal-walker", 4, None), ("hopper", 3, Some(-1.0))] {
        let mut action = vec![0.0f32; dims];
        action[1] = f32::NAN;
        let ep = episode(env, action);
        assert_eq!(ep.cut, Some(Cut::Diverged), "{env}");
        assert_eq!(ep.len(), 1, "{env}: cut on the first step");
        assert!(!ep.reached_goal, "{env}");
        if let Some(fall) = fall {
            assert_eq!(ep.ret, fall, "{env}: scored as the task's fall");
        }
    }
    // A whole run of NaN actions cannot be made from the policies, but a NaN state can:
    // the classic tasks score a NaN action as their cut rule too.
    let ep = episode("acrobot", vec![f32::NAN]);
    assert_eq!((ep.cut, ep.len()), (Some(Cut::Diverged), 1));
}

#[test]
fn trpo_rejects_a_batch_with_an_action_beyond_f32_and_keeps_its_policy() {
    let net = GaussianMlp::trpo(3, 2);
    let theta32 = net.init(4);
    let theta: Vec<f64> = theta32.iter().map(|&v| f64::from(v)).collect();
    let n = 64;
    let obs: Vec<f32> = (0..n * 3).map(|i| ((i * 37 % 17) as f32 - 8.0) / 8.0).collect();
    let mut actions: Vec<f32> = (0..n * 2).map(|i| ((i * 11 % 13) as f32 - 6.0) / 6.0).collect();
    let adv: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
    // The same batch without the overflow is a normal, accepted update.
    let mut finite = theta32.clone();
    let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
    let ok = trpo_step(&mut batch, &mut finite, 0.1, 10);
    assert!(ok.accepted && !ok.non_finite, "{ok:?}");
    assert_ne!(finite, theta32);
    // One sampled action overflowed f32 (a log-std near 88 does that): the loss at
    // theta_old is NaN, so no candidate can pass the line search.
    actions[17] = f32::NEG_INFINITY;
    let mut kept = theta32.clone();
    let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
    let out = trpo_step(&mut batch, &mut kept, 0.1, 10);
    assert!(!out.accepted && out.non_finite, "{out:?}");
    assert_eq!(kept, theta32, "the policy is kept as it was");
    assert!(kept.iter().all(|v| v.is_finite()));
}

#[test]
fn a_run_ended_by_an_error_is_failed_with_its_message_and_not_rerun_unasked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let run_dir = out.join("acrobot/mctspo-k0.5_a0.5_c1.414");
    // A directory where the checkpoint goes: the first checkpoint write fails the run.
    std::fs::create_dir_all(run_dir.join("trial-0.ckpt")).unwrap();
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--preset",
            "quick",
            "--envs",
            "acrobot",
            "--algos",
            "mctspo",
            "--trials",
            "1",
            "--scale",
            "0.2",
            "--jobs",
            "1",
            "--checkpoint-every",
            "0.001",
        ];
        args.extend_from_slice(extra);
        args.extend(["--out", s(&out)]);
        run(&args)
    };
    let first = sweep(&[]);
    assert_eq!(first.status.code(), Some(1), "{}", stderr(&first));
    let record = RunRecord::read(&run_dir.join("trial-0.json")).unwrap();
    assert_eq!(record.status, Status::Failed);
    let error = record.error.clone().expect("the record says why");
    assert!(error.contains("trial-0.ckpt"), "{error}");
    assert_eq!(record.best_return, None, "a failed run states no result");
    assert!(run_dir.join("trial-0.csv").exists(), "the curve so far is kept");
    // The next sweep counts it as failed before and leaves it.
    let again = sweep(&[]);
    assert_eq!(again.status.code(), Some(1), "{}", stderr(&again));
    assert!(stderr(&again).contains("failed before, not rerun"), "{}", stderr(&again));
    assert_eq!(RunRecord::read(&run_dir.join("trial-0.json")).unwrap(), record);
    // `table` lists it as failed, with the error, not as a run in flight.
    let t = run(&["table", s(&out)]);
    let text = String::from_utf8_lossy(&t.stdout).into_owned();
    let failed = text.split_once("Failed runs").expect("a failed-runs section").1;
    assert!(failed.contains("acrobot mctspo-k0.5_a0.5_c1.414 trial-0: failed"), "{text}");
    assert!(failed.contains("trial-0.ckpt"), "{text}");
    assert!(!text.contains("Incomplete runs"), "{text}");
    // Asked to, the sweep runs it again once the cause is gone.
    std::fs::remove_dir(run_dir.join("trial-0.ckpt")).unwrap();
    let retry = sweep(&["--retry-failed"]);
    assert!(retry.status.success(), "{}", stderr(&retry));
    let record = RunRecord::read(&run_dir.join("trial-0.json")).unwrap();
    assert_eq!((record.status, record.error), (Status::Complete, None));
}

#[test]
fn a_robot_run_records_its_goal_episodes_from_the_task() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    // A small Deep GA run of the hopper, 10 episodes under nominal counting.
    let hopper_run = |params: &[&str]| {
        let mut args = vec!["run", "--env", "hopper", "--algo", "deep-ga", "--population", "5"];
        args.extend(["--truncation", "2", "--elites", "1", "--steps", "5000", "--seed", "2"]);
        args.extend(params);
        args.extend(["--threads", "1", "--quiet", "--out", s(&out)]);
        run(&args)
    };
    // The target within a metre of the start: every episode ends on the goal at step 1.
    let r = hopper_run(&["--param", "target_x=0.5"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let json = out.join("hopper@target_x=0.5/deep-ga-p5_trunc2_elites1/trial-2.json");
    let record = RunRecord::read(&json).unwrap();
    assert_eq!(record.best_reached_goal, Some(true));
    // Nominal counting charges the first episode a horizon.
    assert_eq!(record.first_goal_env_steps, Some(500));
    // The default target at x = 3 is out of reach of 10 episodes.
    let r = hopper_run(&[]);
    assert!(r.status.success(), "{}", stderr(&r));
    let record =
        RunRecord::read(&out.join("hopper/deep-ga-p5_trunc2_elites1/trial-2.json")).unwrap();
    assert_eq!((record.best_reached_goal, record.first_goal_env_steps), (Some(false), None));
    let success = run(&["table", s(&out), "--stat", "success"]);
    let text = String::from_utf8_lossy(&success.stdout).into_owned();
    assert!(text.contains("**1.00** (1/1)") && text.contains("**0** (0/1)"), "{text}");
    let steps = run(&["table", s(&out), "--stat", "steps-to-goal"]);
    let text = String::from_utf8_lossy(&steps.stdout).into_owned();
    assert!(text.contains("**500**") && text.contains("> budget"), "{text}");
}

/// A real robot run whose goal episode pays less than half the +1000 bonus (its Ant spent
/// the rest on electricity): the record says the goal was reached, and `table --stat
/// success` counts it, where the older rule "best >= half the bonus" would not. (Found by
/// scanning seeds of this cheap run; the run is deterministic for its seed.)
#[test]
fn a_goal_episode_under_half_the_bonus_is_a_success() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "run",
        "--env",
        "ant-gym",
        "--algo",
        "deep-ga",
        "--population",
        "20",
        "--steps",
        "25000",
        "--seed",
        "18",
        "--threads",
        "1",
        "--quiet",
        "--out",
        s(dir.path()),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = RunRecord::read(&dir.path().join("ant-gym/deep-ga-p20/trial-18.json")).unwrap();
    let best = r.best_return.unwrap();
    assert_eq!(r.best_reached_goal, Some(true), "the best episode ended on the goal");
    assert!(best > 0.0 && best < 500.0, "a goal episode under half the bonus: {best}");
    assert!(r.first_goal_env_steps.is_some_and(|s| s <= 25000));
    let t = run(&["table", s(dir.path()), "--stat", "success"]);
    assert!(t.status.success(), "{}", stderr(&t));
    let text = String::from_utf8_lossy(&t.stdout);
    assert!(text.contains("| deep-ga | p20 | **1.00** (1/1) |"), "{text}");
}
