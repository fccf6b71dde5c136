//! The SIMD width the policy loops run at never changes a result. Each case runs the
//! binary twice with the same flags: once at the CPU's widest width, once with
//! `MCTSPO_SIMD=baseline` (the build's baseline width). Curves (wall column aside) and
//! records (`wall_s` and `forward_kernel`, which names the width, aside) must be the same
//! bytes, for the three algorithms on a classic task and on a MuJoCo one. On a CPU
//! without pulp's AVX2 level both runs take the baseline path and the test passes trivially.

use std::path::Path;

use serde_json::Value;

use crate::support::mctspo;
use crate::support::run_support::{curve_without_wall, read_record};

const CASES: &[(&str, &str, &str)] = &[
    ("mctspo", "acrobot", "20000"),
    ("deep-ga", "acrobot", "30000"),
    ("trpo", "acrobot", "5000"),
    ("mctspo", "hopper", "10000"),
    ("deep-ga", "hopper", "10000"),
    ("trpo", "hopper", "10000"),
];

fn run(algo: &str, env: &str, steps: &str, out: &Path, baseline: bool) -> Value {
    let mut cmd = mctspo();
    cmd.args(["run", "--env", env, "--algo", algo, "--steps", steps, "--threads", "2"])
        .arg("--out")
        .arg(out);
    if baseline {
        cmd.env("MCTSPO_SIMD", "baseline");
    } else {
        cmd.env_remove("MCTSPO_SIMD");
    }
    let o = cmd.output().expect("mctspo runs");
    assert!(o.status.success(), "{algo} on {env}: {}", String::from_utf8_lossy(&o.stderr));
    let line = String::from_utf8_lossy(&o.stdout);
    let record = line
        .split_whitespace()
        .find_map(|kv| kv.strip_prefix("record="))
        .unwrap_or_else(|| panic!("no record= in {line}"));
    let mut r = read_record(Path::new(record));
    let curve = curve_without_wall(&Path::new(record).with_extension("csv"));
    let obj = r.as_object_mut().expect("a record is an object");
    let kernel = obj.remove("forward_kernel").expect("records name their kernel");
    obj.remove("wall_s");
    serde_json::json!({ "record": r, "curve": curve, "kernel": kernel })
}

#[test]
fn every_simd_width_gives_the_same_runs() {
    let dir = tempfile::tempdir().unwrap();
    for (algo, env, steps) in CASES {
        let wide = run(algo, env, steps, &dir.path().join("wide"), false);
        let base = run(algo, env, steps, &dir.path().join("base"), true);
        assert_eq!(wide["record"], base["record"], "{algo} on {env}: records differ");
        assert_eq!(wide["curve"], base["curve"], "{algo} on {env}: curves differ");
        // Both paths really ran: the baseline names SSE2, the wide run AVX2 or AVX-512.
        #[cfg(target_arch = "x86_64")]
        {
            let (w, b) = (wide["kernel"].as_str().unwrap(), base["kernel"].as_str().unwrap());
            assert!(b.contains("blocked32-sse2"), "{b}");
            // The wide path exists when pulp's AVX2 level (AVX2, FMA and friends) does.
            if pulp::x86::V3::try_new().is_some() {
                assert!(!w.contains("blocked32-sse2"), "{w}");
            }
        }
    }
}
