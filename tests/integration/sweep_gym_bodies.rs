//! The `-gym` MuJoCo tasks and the sweep: they are not in the presets, and a sweep that
//! names one gets the MuJoCo family's grid, budget and trials (those of the presets'
//! MuJoCo tasks).

fn dry_run(args: &[&str]) -> Vec<String> {
    let out = crate::support::mctspo()
        .args(["sweep", "--dry-run", "--out", "/nonexistent"])
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(str::to_string).collect()
}

/// The runs of `env` with everything but the env name: algo, config, trial, steps.
fn runs_of(lines: &[String], env: &str) -> Vec<String> {
    let key = format!(" env={env} ");
    lines
        .iter()
        .filter(|l| l.contains(&key))
        .map(|l| l.split_once(&key).unwrap().1.to_string())
        .collect()
}

#[test]
fn presets_hold_no_gym_task() {
    for preset in ["table1", "quick"] {
        let lines = dry_run(&["--preset", preset]);
        assert!(lines.iter().all(|l| !l.contains("-gym")), "{preset}");
    }
}

#[test]
fn a_named_gym_task_gets_the_mujoco_grid_and_budget() {
    for preset in ["table1", "quick"] {
        let all = dry_run(&["--preset", preset]);
        for robot in ["hopper", "half-cheetah", "ant"] {
            let gym = format!("{robot}-gym");
            let lines = dry_run(&["--preset", preset, "--envs", &gym]);
            let expected = runs_of(&all, robot);
            assert!(!expected.is_empty(), "{preset} {robot}");
            assert_eq!(runs_of(&lines, &gym), expected, "{preset} {gym}");
            assert_eq!(
                lines.len(),
                expected.len() + 1,
                "{preset} {gym}: only its runs and a total"
            );
        }
    }
    // Beside its default robot, in the order asked.
    let lines = dry_run(&["--preset", "quick", "--envs", "hopper,hopper-gym"]);
    assert_eq!(runs_of(&lines, "hopper"), runs_of(&lines, "hopper-gym"));
}
