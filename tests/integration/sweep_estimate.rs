//! `mctspo sweep ... --estimate`: one line per distinct cell, a total that is the sum of
//! the lines, and nothing written under `--out`.

fn value<'a>(line: &'a str, key: &str) -> &'a str {
    line.split_whitespace()
        .find_map(|kv| kv.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
        .unwrap_or_else(|| panic!("no {key} in `{line}`"))
}

#[test]
fn the_estimate_sums_its_cells_and_writes_no_record() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = crate::support::mctspo()
        .args(["sweep", "--preset", "quick", "--envs", "acrobot,mountain-car", "--scale", "0.001"])
        .args(["--estimate", "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (total, cells) = lines.split_last().unwrap();
    // Two envs x the quick grid's six settings (each algorithm's default; novelty
    // search's two variants), three trials each.
    assert_eq!(cells.len(), 12, "{text}");
    let mut seen = Vec::new();
    let mut core_s = 0.0;
    for c in cells {
        assert!(c.starts_with("estimate env="), "{c}");
        assert_eq!(value(c, "runs"), "3", "{c}");
        let cell = (
            value(c, "env").to_string(),
            value(c, "algo").to_string(),
            value(c, "config").to_string(),
        );
        assert!(!seen.contains(&cell), "cell twice: {c}");
        seen.push(cell);
        // A tiny budget may take less than the CPU clock's tick.
        let s: f64 = value(c, "core_s").parse().unwrap();
        assert!(s >= 0.0, "{c}");
        core_s += s;
    }
    assert!(core_s > 0.0, "{text}");
    assert!(total.starts_with("estimate total_core_hours="), "{total}");
    let hours: f64 = value(total, "total_core_hours").parse().unwrap();
    // Printed to 4 decimals.
    assert!((hours - core_s / 3600.0).abs() <= 0.5e-4 + 1e-9, "{hours} vs {core_s} s");
    assert_eq!(value(total, "jobs"), "2");
    let wall: f64 = value(total, "wall_hours").parse().unwrap();
    // Two workers: at least half the core time (one thread per run), at most all of it.
    assert!(wall >= hours / 2.0 - 1e-4 && wall <= hours + 1e-4, "{total}");
    assert!(!out.exists(), "--estimate wrote {}", out.display());
}
