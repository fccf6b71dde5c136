//! The `-gym` tasks are the MuJoCo tasks as they were before the default bodies became
//! Roboschool's: `mctspo rollout` of a fixed action file through `hopper-gym`,
//! `half-cheetah-gym` and `ant-gym` writes, byte for byte, the rollout that the same
//! command wrote for `hopper`, `half-cheetah` and `ant` before the change
//! (`tests/data/gym/`, recorded then and committed first).

fn data(name: &str) -> std::path::PathBuf {
    crate::support::repo_file("tests/data/gym").join(name)
}

#[test]
fn gym_rollouts_are_byte_identical_to_the_ones_recorded_before_the_change() {
    for robot in ["hopper", "half-cheetah", "ant"] {
        let out = crate::support::mctspo()
            .args(["rollout", "--env", &format!("{robot}-gym"), "--actions"])
            .arg(data(&format!("{robot}-actions.csv")))
            .output()
            .unwrap();
        assert!(out.status.success(), "{robot}: {}", String::from_utf8_lossy(&out.stderr));
        let expected = std::fs::read(data(&format!("{robot}-rollout.csv"))).unwrap();
        assert!(expected.len() > 1000, "{robot}: the recorded rollout is missing");
        assert!(out.stdout == expected, "{robot}-gym differs from the recorded rollout");
    }
}

#[test]
fn the_default_bodies_are_not_the_gym_bodies() {
    // The same actions through the default robots give another rollout (the test above
    // would pass trivially if both names loaded the same model).
    for robot in ["hopper", "half-cheetah", "ant"] {
        let out = crate::support::mctspo()
            .args(["rollout", "--env", robot, "--actions"])
            .arg(data(&format!("{robot}-actions.csv")))
            .output()
            .unwrap();
        assert!(out.status.success(), "{robot}: {}", String::from_utf8_lossy(&out.stderr));
        let recorded = std::fs::read(data(&format!("{robot}-rollout.csv"))).unwrap();
        assert!(out.stdout != recorded, "{robot}: the default body still rolls out as gym's");
    }
}
