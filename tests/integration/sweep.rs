//! Pins the sweep runner: the paper's grid as `--dry-run` lists it, a tiny sweep that
//! ends in a table and an SVG, and resume after SIGKILL giving the same final files as
//! an uninterrupted sweep (wall time aside).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn mctspo() -> Command {
    crate::support::mctspo()
}

fn list(preset: &str) -> String {
    let out = mctspo()
        .args(["sweep", "--preset", preset, "--dry-run", "--out", "/nonexistent"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// `table1` is the paper's grid with the indices it had when it was published (commit
/// ef3a7b0): every `--only` line and Slurm array written for it still means the same run.
#[test]
fn dry_run_lists_the_papers_720_runs_at_their_published_indices() {
    let text = list("table1");
    let published = include_str!("../data/presets/table1.txt");
    assert_eq!(text, format!("{published}total runs=720 env_steps=7200000000\n"));
    assert!(
        text.starts_with(
            "0 env=acrobot algo=mctspo config=k0.3_a0.3_c1.414 trial=0 steps=5000000\n"
        )
    );
}

/// Every preset plans its published runs first, at their published indices
/// (tests/data/presets/): what an added algorithm brings comes after them.
#[test]
fn no_published_run_moves() {
    for (preset, published) in [
        ("table1", include_str!("../data/presets/table1.txt")),
        ("table1-best", include_str!("../data/presets/table1-best.txt")),
        ("baselines", include_str!("../data/presets/baselines.txt")),
        ("quick", include_str!("../data/presets/quick.txt")),
        ("difficulty", include_str!("../data/presets/difficulty.txt")),
    ] {
        let text = list(preset);
        assert!(text.starts_with(published), "{preset}: a published run moved");
    }
}

/// `baselines`: OpenAI-ES's two settings and novelty search's two on the paper's tasks,
/// budgets and trials.
#[test]
fn the_baselines_preset_runs_the_es_family_on_the_papers_grid() {
    let text = list("baselines");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(*lines.last().unwrap(), "total runs=360 env_steps=3600000000");
    for env in ["acrobot", "mountain-car", "bipedal-walker", "hopper", "half-cheetah", "ant"] {
        let of_env: Vec<&&str> =
            lines.iter().filter(|l| l.contains(&format!(" env={env} "))).collect();
        let es = of_env.iter().filter(|l| l.contains(" algo=openai-es ")).count();
        let ns = of_env.iter().filter(|l| l.contains(" algo=novelty-search ")).count();
        let per = if ["hopper", "half-cheetah", "ant"].contains(&env) { 10 } else { 20 };
        assert_eq!((es, ns, of_env.len()), (2 * per, 2 * per, 4 * per), "{env}");
    }
    for (i, l) in lines[..lines.len() - 1].iter().enumerate() {
        assert!(l.starts_with(&format!("{i} env=")), "{l}");
    }
}

/// `quick` keeps every algorithm.
#[test]
fn quick_keeps_every_algorithm() {
    let text = list("quick");
    for name in mctspo::algos::registry::ALGO_NAMES {
        assert!(text.contains(&format!(" algo={name} ")), "{name}");
    }
}

#[test]
fn param_grids_are_labelled() {
    let out = mctspo()
        .args(["sweep", "--preset", "quick", "--envs", "mountain-car", "--algos", "mctspo"])
        .args(["--param", "power=0.0015,0.002", "--trials", "1", "--list", "--out", "/x"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains(" env=mountain-car algo=mctspo"));
    assert!(text.contains(" env=mountain-car@power=0.002 algo=mctspo"));
    assert!(text.ends_with("total runs=2 env_steps=600000\n"), "{text}");
    let bad = mctspo()
        .args(["sweep", "--preset", "quick", "--param", "nope=1,2", "--list", "--out", "/x"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).starts_with("error: "));
}

const TINY: &[&str] = &[
    "sweep",
    "--preset",
    "quick",
    "--envs",
    "acrobot,mountain-car",
    "--algos",
    "mctspo,deep-ga",
    "--trials",
    "2",
    "--scale",
    "0.05",
    "--jobs",
    "2",
];

/// Every result file of a sweep, with wall-clock fields removed.
fn results_without_wall(dir: &Path) -> Vec<(String, String)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if p.is_dir() {
                if name != ".sweep" {
                    stack.push(p);
                }
                continue;
            }
            // A claim is no result: a sweep killed between a run's complete record and
            // the claim's release leaves one, which no later sweep needs.
            if name.ends_with(".claim") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            let cleaned = if name.ends_with(".csv") {
                text.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
            } else if name.ends_with(".json") {
                let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
                v["wall_s"] = serde_json::Value::Null;
                v.to_string()
            } else {
                text
            };
            files.push((p.strip_prefix(dir).unwrap().display().to_string(), cleaned));
        }
    }
    files.sort();
    files
}

#[test]
fn a_tiny_sweep_gives_a_table_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = mctspo().args(TINY).arg("--out").arg(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = mctspo().arg("table").arg(dir.path()).output().unwrap();
    assert!(table.status.success());
    let t = String::from_utf8(table.stdout).unwrap();
    assert!(t.contains("| mctspo | k0.5_a0.5_c1.414 |") && t.contains("| deep-ga | p100 |"), "{t}");
    assert!(!t.contains(dir.path().to_str().unwrap()));
    let svg = dir.path().join("fig.svg");
    let plot = mctspo().arg("plot").arg(dir.path()).arg("--out").arg(&svg).output().unwrap();
    assert!(plot.status.success(), "{}", String::from_utf8_lossy(&plot.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") || text.starts_with("<?xml"));
    assert!(text.contains("acrobot") && text.contains("mountain-car"));
    // Run again: everything is complete, nothing reruns.
    let again = mctspo().args(TINY).arg("--out").arg(dir.path()).output().unwrap();
    assert!(String::from_utf8_lossy(&again.stdout).contains("ran=0 skipped_complete=8"));
}

#[test]
fn a_killed_sweep_resumes_to_the_same_files() {
    let reference = tempfile::tempdir().unwrap();
    let st = mctspo().args(TINY).arg("--out").arg(reference.path()).output().unwrap();
    assert!(st.status.success());

    let dir = tempfile::tempdir().unwrap();
    let mut child = mctspo()
        .args(TINY)
        .arg("--out")
        .arg(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once at least one run is complete and before the sweep finishes.
    let start = Instant::now();
    let count_complete = |d: &Path| {
        results_without_wall(d)
            .iter()
            .filter(|(n, t)| n.ends_with(".json") && t.contains("\"status\":\"complete\""))
            .count()
    };
    loop {
        std::thread::sleep(Duration::from_millis(20));
        let done = std::panic::catch_unwind(|| count_complete(dir.path())).unwrap_or(0);
        if done >= 1 || start.elapsed() > Duration::from_secs(60) {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let partial = std::panic::catch_unwind(|| count_complete(dir.path())).unwrap_or(0);
    let resumed = mctspo().args(TINY).arg("--out").arg(dir.path()).output().unwrap();
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let summary = String::from_utf8(resumed.stdout).unwrap();
    assert!(summary.contains(&format!("skipped_complete={partial}")) || partial == 8, "{summary}");
    assert_eq!(results_without_wall(dir.path()), results_without_wall(reference.path()));
}

const ARRAY: &[&str] = &[
    "sweep",
    "--preset",
    "quick",
    "--envs",
    "mountain-car",
    "--algos",
    "mctspo,deep-ga",
    "--trials",
    "2",
    "--scale",
    "0.02",
];

#[test]
fn only_out_of_range_is_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    for bad in [&["--only", "4"][..], &["--shard", "2/2"][..]] {
        let r = mctspo().args(ARRAY).args(bad).arg("--out").arg(&out).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "{bad:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.starts_with("error: ") && err.contains(bad[1]), "{err}");
        assert!(!out.exists(), "{bad:?} left output behind");
    }
}

/// The Slurm array's shape: one process per index, all at once, into one directory,
/// must end with the same files as one plain sweep, and the shared plan file must be
/// the whole `--list` (not one task's run).
#[test]
fn one_process_per_index_into_a_shared_dir_equals_a_plain_sweep() {
    let list = mctspo().args(ARRAY).args(["--list", "--out", "/x"]).output().unwrap();
    let list = String::from_utf8(list.stdout).unwrap();
    let (runs, total) = list.trim_end().rsplit_once('\n').unwrap();
    assert!(total.starts_with("total runs=4 "), "{total}");

    let reference = tempfile::tempdir().unwrap();
    let st = mctspo().args(ARRAY).arg("--out").arg(reference.path()).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));

    let shared = tempfile::tempdir().unwrap();
    let children: Vec<_> = (0..4)
        .map(|i| {
            mctspo()
                .args(ARRAY)
                .args(["--only", &i.to_string()])
                .arg("--out")
                .arg(shared.path())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("ran=1 skipped_complete=0"));
    }
    assert_eq!(results_without_wall(shared.path()), results_without_wall(reference.path()));
    let plan = std::fs::read_to_string(shared.path().join(".sweep/plan.txt")).unwrap();
    assert_eq!(plan, format!("{runs}\n"));

    // Resume: rerunning an index whose run is complete does nothing; shards cover the
    // indices congruent to I mod N.
    let rerun = |extra: &[&str]| {
        let o = mctspo().args(ARRAY).args(extra).arg("--out").arg(shared.path()).output();
        String::from_utf8(o.unwrap().stdout).unwrap()
    };
    assert!(rerun(&["--only", "2"]).contains("ran=0 skipped_complete=1"));
    assert!(rerun(&["--shard", "1/3"]).contains("ran=0 skipped_complete=1"));
    assert!(rerun(&["--shard", "0/3"]).contains("ran=0 skipped_complete=2"));
}

#[test]
fn set_grids_an_algorithm_flag_and_a_task_budget_and_configs_selects_cells() {
    let dir = tempfile::tempdir().unwrap();
    let list = |args: &[&str]| {
        let o = crate::support::mctspo()
            .args(["sweep", "--dry-run", "--out", dir.path().to_str().unwrap()])
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, out, err) = list(&[
        "--preset",
        "quick",
        "--envs",
        "mountain-car",
        "--algos",
        "mctspo",
        "--trials",
        "1",
        "--set",
        "mctspo.k=0.2,0.4",
        "--set",
        "mountain-car.steps=2e5",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines,
        [
            "0 env=mountain-car algo=mctspo config=k0.2_a0.5_c1.414 trial=0 steps=200000",
            "1 env=mountain-car algo=mctspo config=k0.4_a0.5_c1.414 trial=0 steps=200000",
            "total runs=2 env_steps=400000",
        ]
    );
    // A --set that makes the preset's three population settings one config plans it once.
    let (code, out, err) = list(&[
        "--preset",
        "table1",
        "--envs",
        "hopper",
        "--algos",
        "deep-ga",
        "--trials",
        "1",
        "--set",
        "deep-ga.population=200",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out.lines().count(), 2, "{out}");
    // The bold cells, named as labels or as run directories.
    let (code, out, err) = list(&[
        "--preset",
        "table1-best",
        "--envs",
        "ant",
        "--trials",
        "1",
        "--configs",
        "p100,trpo-kl0.1",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("algo=deep-ga config=p100") && out.contains("algo=trpo config=kl0.1"),
        "{out}"
    );
    assert_eq!(out.lines().count(), 3, "{out}");
    for (args, why) in [
        (&["--preset", "quick", "--set", "mctspo.k=0,0.4"][..], "--k 0 is out of range"),
        (&["--preset", "quick", "--set", "mctspo.sigma=1"][..], "not a flag of mctspo"),
        (&["--preset", "quick", "--set", "mctspo.k=0.2,0.2"][..], "listed twice"),
        (&["--preset", "quick", "--algos", "trpo", "--set", "mctspo.k=0.2"][..], "not among"),
        (&["--preset", "quick", "--envs", "acrobot", "--set", "hopper.steps=1e5"][..], "not among"),
        (&["--preset", "table1", "--configs", "p7"][..], "valid: mctspo-k0.3_a0.3_c1.414"),
    ] {
        let (code, _, err) = list(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: ") && err.contains(why), "{args:?}: {err}");
    }
}
