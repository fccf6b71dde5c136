//! The binary end to end: `envs`, exit codes and the one-line `error:` contract
//! (docs/design.md §5-6), `rollout`'s file handling and `bench`'s line format.

use std::path::Path;
use std::process::Output;

use mctspo::envs::registry;

fn mctspo(args: &[&str]) -> Output {
    crate::support::mctspo().args(args).output().expect("run the binary")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn first_stderr_line(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).lines().next().unwrap_or("").to_string()
}

/// Exit 2 and a first stderr line `error: ...`.
fn assert_bad_input(o: &Output, what: &str) -> String {
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what}: exit code; stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let line = first_stderr_line(o);
    assert!(line.starts_with("error:"), "{what}: first stderr line {line:?}");
    line
}

#[test]
fn envs_lists_every_registered_task() {
    let o = mctspo(&["envs"]);
    assert!(o.status.success());
    let text = stdout(&o);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap().split('\t').collect::<Vec<_>>()[..5],
        ["name", "obs_dim", "act_dim", "horizon", "family"]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    assert_eq!(rows.len(), registry::all().len());
    for (row, spec) in rows.iter().zip(registry::all()) {
        assert_eq!(row[0], spec.name);
        assert_eq!(row[1], spec.obs_dim.to_string());
        assert_eq!(row[2], spec.act_dim.to_string());
        assert_eq!(row[3], spec.horizon.to_string());
        for p in spec.params {
            assert!(
                row[5].contains(&format!("{}={}", p.name, p.default)),
                "{}: {}",
                spec.name,
                row[5]
            );
        }
        assert!(row[5].contains(&format!("horizon={}", spec.horizon)));
    }
    // The classic tasks as docs/design.md §2 and §6 state them.
    let find = |n: &str| rows.iter().find(|r| r[0] == n).unwrap_or_else(|| panic!("{n} listed"));
    assert_eq!(find("acrobot")[1..5], ["6", "1", "100", "classic"]);
    assert!(find("acrobot")[5].contains("y_goal=1.999"));
    assert_eq!(find("mountain-car")[1..5], ["2", "1", "100", "classic"]);
    assert!(find("mountain-car")[5].contains("power=0.0015"));
}

#[test]
fn a_bad_flag_exits_2_with_an_error_line() {
    assert_bad_input(&mctspo(&["envs", "--no-such-flag"]), "unknown flag");
    assert_bad_input(&mctspo(&["no-such-command"]), "unknown command");
    assert_bad_input(&mctspo(&["bench", "--seconds", "soon"]), "non-numeric flag value");
    assert_bad_input(&mctspo(&["bench", "--seconds", "-1"]), "negative seconds");
    assert_bad_input(&mctspo(&["bench", "--what", "everything"]), "unknown --what");
}

#[test]
fn an_unknown_env_or_param_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let actions = dir.path().join("a.csv");
    std::fs::write(&actions, "a0\n1\n").unwrap();
    let a = actions.to_str().unwrap();
    let line =
        assert_bad_input(&mctspo(&["rollout", "--env", "no-such-env", "--actions", a]), "env");
    assert!(line.contains("no-such-env"), "{line}");
    let line =
        assert_bad_input(&mctspo(&["bench", "--env", "no-such-env", "--what", "env"]), "bench env");
    assert!(line.contains("no-such-env"), "{line}");
    let o = mctspo(&["rollout", "--env", "acrobot", "--actions", a, "--param", "y_goal=3"]);
    assert!(assert_bad_input(&o, "param out of range").contains("y_goal"));
    let o = mctspo(&["rollout", "--env", "acrobot", "--actions", a, "--param", "power=1"]);
    assert!(assert_bad_input(&o, "param of another task").contains("power"));
    let o = mctspo(&["rollout", "--env", "acrobot", "--actions", a, "--model", "x.xml"]);
    assert_bad_input(&o, "--model on a classic task");
    let missing = dir.path().join("missing.csv");
    let o = mctspo(&["rollout", "--env", "acrobot", "--actions", missing.to_str().unwrap()]);
    assert_bad_input(&o, "missing actions file");
}

#[test]
fn a_bad_actions_row_exits_2_naming_the_line_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rollout.csv");
    let cases = [
        ("a0\n0.5\n1\nfast\n0\n", "line 4"),
        ("a0\n0.5\n\n1,2\n", "line 4"),
        ("a0\n0.5\nnan\n", "line 3"),
        ("a1\n0.5\n", "line 1"),
    ];
    for (text, line) in cases {
        let actions = dir.path().join("actions.csv");
        std::fs::write(&actions, text).unwrap();
        let o = mctspo(&[
            "rollout",
            "--env",
            "mountain-car",
            "--actions",
            actions.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let msg = assert_bad_input(&o, text);
        assert!(msg.contains(line), "{text:?}: {msg}");
        assert!(o.stdout.is_empty());
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != "actions.csv")
            .collect();
        assert!(leftovers.is_empty(), "{text:?}: left {leftovers:?}");
    }
}

#[test]
fn rollout_out_file_equals_stdout_and_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let actions = dir.path().join("actions.csv");
    // Values whose shortest forms are long, to see the round trip.
    let given = [0.1, -2.5, 1.0 / 3.0, 1e-7, 0.0];
    let mut text = String::from("a0\n");
    for a in given {
        text.push_str(&format!("{a:e}\n"));
    }
    std::fs::write(&actions, text).unwrap();
    let a = actions.to_str().unwrap();
    let printed = mctspo(&["rollout", "--env", "acrobot", "--actions", a]);
    assert!(printed.status.success());
    let out = dir.path().join("sub-out.csv");
    let written =
        mctspo(&["rollout", "--env", "acrobot", "--actions", a, "--out", out.to_str().unwrap()]);
    assert!(written.status.success());
    assert!(written.stdout.is_empty());
    let file = std::fs::read_to_string(&out).unwrap();
    assert_eq!(file, stdout(&printed));
    assert!(!Path::new(&format!("{}.tmp", out.display())).exists());

    let lines: Vec<&str> = file.lines().collect();
    assert_eq!(lines[0], "t,a0,obs0,obs1,obs2,obs3,obs4,obs5,reward,done,truncated");
    assert_eq!(lines[1], "0,,1,0,1,0,0,0,,0,0", "the reset row: at rest, hanging down");
    assert_eq!(lines.len(), 2 + given.len(), "the file ends the rollout");
    for (t, (line, a)) in lines[2..].iter().zip(given).enumerate() {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c[0], (t + 1).to_string());
        assert_eq!(c[1].parse::<f64>().unwrap(), a, "the action as given, exactly");
        let reward: f64 = c[8].parse().unwrap();
        assert_eq!(reward, -a.abs() / 10.0 / 100.0);
        assert_eq!((c[9], c[10]), ("0", "0"), "ended by the file: not done, not truncated");
    }
}

#[test]
fn bench_env_prints_one_key_value_line_per_task() {
    for name in ["acrobot", "mountain-car"] {
        let o = mctspo(&["bench", "--env", name, "--what", "env", "--seconds", "0.05"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = stdout(&o);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1, "{text}");
        let kv: Vec<(&str, &str)> =
            lines[0].split(' ').map(|p| p.split_once('=').unwrap()).collect();
        assert_eq!(kv[0], ("bench", "env"));
        assert_eq!(kv[1], ("env", name));
        assert_eq!(kv[2].0, "steps_per_s");
        assert!(kv[2].1.parse::<f64>().unwrap() > 0.0);
    }
}

#[test]
fn a_malformed_model_exits_2_with_mujocos_message() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("bad.xml");
    std::fs::write(&model, "<mujoco><worldbody><geom type=\"box\"</worldbody></mujoco>").unwrap();
    let actions = dir.path().join("a.csv");
    std::fs::write(&actions, "a0,a1,a2\n0,0,0\n").unwrap();
    let out_file = dir.path().join("out.csv");
    let o = mctspo(&[
        "rollout",
        "--env",
        "hopper",
        "--model",
        model.to_str().unwrap(),
        "--actions",
        actions.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
    ]);
    let line = assert_bad_input(&o, "malformed model");
    // MuJoCo's own parser message reaches the user.
    assert!(line.contains("XML parse error") || line.contains("XML_ERROR"), "{line}");
    assert!(!out_file.exists());
    // A missing file: MuJoCo's file-not-found message.
    let o = mctspo(&[
        "rollout",
        "--env",
        "hopper",
        "--model",
        "/nonexistent/m.xml",
        "--actions",
        actions.to_str().unwrap(),
    ]);
    let line = assert_bad_input(&o, "missing model");
    // Read (for the env label's digest) before MuJoCo sees it.
    assert!(line.contains("cannot read /nonexistent/m.xml"), "{line}");
    // `--model` is only for MuJoCo tasks.
    let o = mctspo(&[
        "rollout",
        "--env",
        "acrobot",
        "--model",
        model.to_str().unwrap(),
        "--actions",
        actions.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "model on a classic task");
}
