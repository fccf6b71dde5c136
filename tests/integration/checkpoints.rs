//! Pins what checkpoints promise (docs/design.md §5 "Checkpoints"). A run SIGKILLed at
//! several points of its search and run again ends with the curve, record and side file
//! of an uninterrupted run, byte for byte but the wall times: MCTSPO (sequential, with
//! parallel leaves, and with gradient rollouts in both modes), Deep GA (classic and MuJoCo), TRPO, OpenAI-ES and novelty
//! search. SIGTERM writes a
//! checkpoint before the process exits with 143. A truncated or corrupted checkpoint,
//! or one written for other settings, is reported in one line and the run starts from
//! zero, to the same result as a fresh run. A complete run leaves no checkpoint.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::support::mctspo;
use crate::support::run_support::{curve_without_wall, read_record};

/// The run's files under `out` (one run per directory).
struct RunFiles {
    json: PathBuf,
}

impl RunFiles {
    fn find(out: &Path) -> RunFiles {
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
        assert_eq!(found.len(), 1, "one record under {}: {found:?}", out.display());
        RunFiles { json: found.pop().unwrap() }
    }
    fn ckpt(&self) -> PathBuf {
        self.json.with_extension("ckpt")
    }
    /// The record without its wall time, the curve without its wall column, the side
    /// file's bytes.
    fn result(&self) -> (serde_json::Value, String, Option<Vec<u8>>) {
        let mut record = read_record(&self.json);
        let obj = record.as_object_mut().unwrap();
        assert_eq!(obj["status"], "complete", "{}", self.json.display());
        obj.remove("wall_s");
        let side = std::fs::read(self.json.with_extension("params.bin")).ok();
        (record, curve_without_wall(&self.json.with_extension("csv")), side)
    }
}

fn command(args: &[&str], out: &Path, checkpoint_every: &str) -> Command {
    let mut c = mctspo();
    c.arg("run").args(args).args(["--quiet", "--checkpoint-every", checkpoint_every, "--out"]);
    c.arg(out);
    c
}

fn finish(args: &[&str], out: &Path) -> Output {
    let o = command(args, out, "0.05").stdout(Stdio::null()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn uninterrupted(args: &[&str]) -> (tempfile::TempDir, RunFiles) {
    let dir = tempfile::tempdir().unwrap();
    let o = command(args, dir.path(), "0").stdout(Stdio::null()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let files = RunFiles::find(dir.path());
    (dir, files)
}

fn wait_for(what: &str, mut ready: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while !ready() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn signal(child: &Child, name: &str) {
    let pid = child.id().to_string();
    assert!(Command::new("kill").args([&format!("-{name}"), &pid]).status().unwrap().success());
}

/// Starts the run, waits until it has a checkpoint and then `after` more, and kills it
/// with SIGKILL; panics if the run finished first (the budget is too small to test).
fn kill_during_search(args: &[&str], out: &Path, after: Duration) {
    let mut child =
        command(args, out, "0.05").stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    wait_for("a checkpoint", || {
        std::fs::read_dir(out)
            .is_ok_and(|_| walk(out).iter().any(|p| p.extension().is_some_and(|e| e == "ckpt")))
    });
    std::thread::sleep(after);
    assert!(child.try_wait().unwrap().is_none(), "the run ended before its kill");
    signal(&child, "KILL");
    child.wait().unwrap();
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// Kills `args` at three points of its search, runs it to the end, and compares with an
/// uninterrupted run.
fn killed_runs_resume_to_the_same_bytes(args: &[&str]) {
    let (_fresh_dir, fresh) = uninterrupted(args);
    let dir = tempfile::tempdir().unwrap();
    for ms in [150, 400, 250] {
        kill_during_search(args, dir.path(), Duration::from_millis(ms));
    }
    let o = finish(args, dir.path());
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err.lines().find(|l| l.starts_with("resumed ")).expect(&err);
    assert!(line.contains(" from checkpoint at env_steps="), "{line}");
    let resumed = RunFiles::find(dir.path());
    assert!(!resumed.ckpt().exists(), "a complete run deletes its checkpoint");
    assert_eq!(resumed.result(), fresh.result(), "{args:?}");
}

#[test]
fn mctspo_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "acrobot",
        "--algo",
        "mctspo",
        "--steps",
        "4e5",
        "--threads",
        "1",
    ]);
}

#[test]
fn parallel_mctspo_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "acrobot",
        "--algo",
        "mctspo",
        "--parallel-leaves",
        "4",
        "--steps",
        "5e5",
        "--threads",
        "2",
    ]);
}

#[test]
fn mctspo_gradient_rollout_killed_three_times_resumes_to_the_same_bytes() {
    // Both modes: `policy` also restores the pinned parameters of improved nodes. Hopper
    // under real counting: returns differ from the first leaf, and sampled episodes set
    // bests.
    for keep in ["value", "policy"] {
        killed_runs_resume_to_the_same_bytes(&[
            "--env",
            "hopper",
            "--algo",
            "mctspo",
            "--rollout",
            "gradient",
            "--rollout-keep",
            keep,
            "--rollout-episodes",
            "4",
            "--rollout-iterations",
            "2",
            "--count",
            "real",
            "--steps",
            "6e4",
            "--threads",
            "2",
        ]);
    }
}

#[test]
fn deep_ga_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "acrobot",
        "--algo",
        "deep-ga",
        "--steps",
        "1.5e6",
        "--threads",
        "2",
    ]);
}

#[test]
fn deep_ga_on_mujoco_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "hopper",
        "--algo",
        "deep-ga",
        "--population",
        "50",
        "--steps",
        "2e7",
        "--threads",
        "2",
    ]);
}

#[test]
fn trpo_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "acrobot",
        "--algo",
        "trpo",
        "--steps",
        "1.5e5",
        "--threads",
        "2",
    ]);
}

#[test]
fn openai_es_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "acrobot",
        "--algo",
        "openai-es",
        "--steps",
        "3e6",
        "--threads",
        "2",
    ]);
}

#[test]
fn novelty_search_killed_three_times_resumes_to_the_same_bytes() {
    killed_runs_resume_to_the_same_bytes(&[
        "--env",
        "acrobot",
        "--algo",
        "novelty-search",
        "--steps",
        "3e6",
        "--threads",
        "2",
    ]);
}

const ACROBOT: &[&str] =
    &["--env", "acrobot", "--algo", "mctspo", "--steps", "4e5", "--threads", "1"];

/// Stops a run with SIGTERM once it has made progress (no periodic checkpoint is due in
/// that time) and returns its stderr.
fn stopped_by_sigterm(args: &[&str], out: &Path) -> String {
    let child =
        command(args, out, "1000").stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    wait_for("progress in the record", || {
        walk(out).iter().filter(|p| p.extension().is_some_and(|e| e == "json")).any(|p| {
            std::fs::read_to_string(p)
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                .is_some_and(|v| v["env_steps"].as_u64().unwrap_or(0) > 0)
        })
    });
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn sigterm_writes_a_checkpoint_before_the_process_exits() {
    let (_fresh_dir, fresh) = uninterrupted(ACROBOT);
    let dir = tempfile::tempdir().unwrap();
    let err = stopped_by_sigterm(ACROBOT, dir.path());
    let files = RunFiles::find(dir.path());
    let line = err.lines().find(|l| l.contains("stopped by SIGTERM")).expect(&err);
    assert!(line.contains(&files.ckpt().display().to_string()), "{line}");
    assert!(files.ckpt().exists());
    assert_eq!(read_record(&files.json)["status"], "running");
    let o = finish(ACROBOT, dir.path());
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err.lines().find(|l| l.starts_with("resumed ")).expect(&err);
    let at: u64 = line.rsplit_once("env_steps=").unwrap().1.parse().unwrap();
    assert!(at > 0 && at < 400_000, "{line}");
    assert_eq!(files.result(), fresh.result());
}

/// Damages a SIGTERM checkpoint with `damage`, runs again, and checks the one-line
/// warning (containing `why`) and a result equal to a fresh run's.
fn damaged_checkpoint_restarts_from_zero(damage: impl Fn(&mut Vec<u8>), why: &str) {
    let (_fresh_dir, fresh) = uninterrupted(ACROBOT);
    let dir = tempfile::tempdir().unwrap();
    stopped_by_sigterm(ACROBOT, dir.path());
    let files = RunFiles::find(dir.path());
    let mut bytes = std::fs::read(files.ckpt()).unwrap();
    damage(&mut bytes);
    std::fs::write(files.ckpt(), &bytes).unwrap();
    let o = finish(ACROBOT, dir.path());
    let err = String::from_utf8_lossy(&o.stderr);
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("not used")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].starts_with("warning: checkpoint "), "{}", warnings[0]);
    assert!(warnings[0].contains(why) && warnings[0].ends_with("starting from zero"), "{err}");
    assert!(!err.contains("resumed "), "{err}");
    assert_eq!(files.result(), fresh.result());
}

#[test]
fn a_truncated_checkpoint_is_reported_and_the_run_starts_from_zero() {
    damaged_checkpoint_restarts_from_zero(|b| b.truncate(b.len() / 2), "truncated");
}

#[test]
fn a_corrupted_checkpoint_is_reported_and_the_run_starts_from_zero() {
    damaged_checkpoint_restarts_from_zero(
        |b| {
            let i = b.len() * 3 / 4;
            b[i] ^= 0x5a;
        },
        "corrupted",
    );
}

#[test]
fn a_checkpoint_of_other_settings_is_refused() {
    // The budget and the seed are in no file name: runs differing only in them share the
    // checkpoint's path.
    for other in [
        ["--steps", "3e5", "--seed", "0", "--trial", "0"],
        ["--steps", "4e5", "--seed", "1", "--trial", "0"],
    ] {
        let mut args: Vec<&str> = ACROBOT.to_vec();
        let steps = args.iter().position(|a| *a == "--steps").unwrap();
        args.drain(steps..steps + 2);
        let planned: Vec<&str> =
            args.iter().copied().chain(["--steps", "4e5", "--seed", "0", "--trial", "0"]).collect();
        let earlier: Vec<&str> = args.iter().copied().chain(other).collect();
        let (_fresh_dir, fresh) = uninterrupted(&planned);
        let dir = tempfile::tempdir().unwrap();
        stopped_by_sigterm(&earlier, dir.path());
        let o = finish(&planned, dir.path());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("not used: written for other settings"), "{err}");
        assert!(!err.contains("resumed "), "{err}");
        assert_eq!(RunFiles::find(dir.path()).result(), fresh.result());
    }
}

#[test]
fn checkpoint_every_takes_seconds_and_rejects_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["-1", "x", "nan", "1e10"] {
        let o = mctspo()
            .arg("run")
            .args(ACROBOT)
            .arg(format!("--checkpoint-every={bad}"))
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("error: ") && err.contains("--checkpoint-every"), "{err}");
    }
}
