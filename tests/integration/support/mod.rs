//! What the integration tests share: the one launcher of the `mctspo` binary, the one
//! loader of the repository's test data (golden rollouts and recorded runs), and the
//! helpers of each group of tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub mod common;
pub mod report_common;
pub mod run_support;
pub mod trpo_support;

/// The `mctspo` binary this test build made.
pub fn mctspo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mctspo"))
}

/// A file of the repository (`models/hopper.xml`, `tests/data/...`).
pub fn repo_file(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// Every file under `dir`, recursively, sorted (directories themselves are not listed).
pub fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A golden rollout of the authors' environments, from `tests/data/golden/`.
pub fn golden(name: &str) -> String {
    let path = repo_file("tests/data/golden").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("golden file {}: {e}", path.display()))
}
