//! Synthetic sweep directories for the report tests: per-run files laid out and keyed as
//! the recorder writes them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::json;

/// One synthetic run. `curve` holds (env_steps, best_return) rows; `None` is a row
/// written before the first episode finished (an empty cell).
pub struct Run<'a> {
    pub env: &'a str,
    pub algo: &'a str,
    pub config: &'a str,
    pub trial: u32,
    pub complete: bool,
    pub budget: u64,
    pub curve: Vec<(u64, Option<f64>)>,
}

impl<'a> Run<'a> {
    /// A complete run whose best return rises to `final_best` half-way through `budget`.
    pub fn complete(
        env: &'a str,
        algo: &'a str,
        config: &'a str,
        trial: u32,
        budget: u64,
        final_best: f64,
    ) -> Self {
        Run {
            env,
            algo,
            config,
            trial,
            complete: true,
            budget,
            curve: vec![
                (budget / 100, Some(final_best - 1.0)),
                (budget / 2, Some(final_best)),
                (budget, Some(final_best)),
            ],
        }
    }

    pub fn running(
        env: &'a str,
        algo: &'a str,
        config: &'a str,
        trial: u32,
        budget: u64,
        best_so_far: f64,
        steps: u64,
    ) -> Self {
        Run {
            env,
            algo,
            config,
            trial,
            complete: false,
            budget,
            curve: vec![(steps, Some(best_so_far))],
        }
    }

    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join(self.env).join(format!("{}-{}", self.algo, self.config))
    }

    /// Writes `trial-<k>.json` and `trial-<k>.csv` under `out`.
    pub fn write(&self, out: &Path) {
        let dir = self.dir(out);
        std::fs::create_dir_all(&dir).unwrap();
        let mut csv = String::from("env,algo,config,trial,env_steps,episodes,best_return,wall_s\n");
        for (i, (steps, best)) in self.curve.iter().enumerate() {
            let best = best.map(|b| b.to_string()).unwrap_or_default();
            csv.push_str(&format!(
                "{},{},{},{},{steps},{},{best},{}\n",
                self.env,
                self.algo,
                self.config,
                self.trial,
                steps / 100,
                0.5 * (i + 1) as f64
            ));
        }
        std::fs::write(dir.join(format!("trial-{}.csv", self.trial)), csv).unwrap();
        let (steps, best) = self.curve.last().copied().unwrap_or((0, None));
        let record = json!({
            "env": self.env,
            "algo": self.algo,
            "config_label": self.config,
            "config": {"k": 0.5, "alpha": 0.5, "horizon": 100},
            "trial": self.trial,
            "seed": 1000 + self.trial,
            "version": "0.1.0",
            "git_commit": "0000000",
            "status": if self.complete { "complete" } else { "running" },
            "env_steps": steps,
            "budget": self.budget,
            "episodes": steps / 100,
            "wall_s": 12.5,
            "best_return": best,
            "nan_resets": 0,
            "noise": "chacha8",
            "forward_kernel": "avx2",
            "count": "nominal",
            "best_policy": {"kind": "seed_chain", "chain": [[1, 0.5], [2, -0.25]], "depth": 2},
        });
        std::fs::write(
            dir.join(format!("trial-{}.json", self.trial)),
            serde_json::to_string_pretty(&record).unwrap(),
        )
        .unwrap();
    }
}

pub fn write_all(out: &Path, runs: &[Run]) {
    for r in runs {
        r.write(out);
    }
}

pub fn mctspo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mctspo")).args(args).output().unwrap()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The exit code 2 contract: one `error: ...` line first.
pub fn assert_bad_input(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(2), "stdout {} stderr {}", stdout(o), stderr(o));
    let err = stderr(o);
    assert!(err.starts_with("error: "), "stderr: {err}");
    err.lines().next().unwrap().to_string()
}
