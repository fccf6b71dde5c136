//! Compiles the walker's Box2D shim (C++, via `cc`) against Debian's libbox2d 2.4.1, and
//! records the git commit for run records (`git_commit`).

use std::process::Command;

const SHIM: &str = "src/envs/bipedal_walker/shim.cpp";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={SHIM}");

    let mut build = cc::Build::new();
    build.cpp(true).file(SHIM).std("c++17").warnings(true);

    // pkg-config knows where Debian put the headers and the library; without it the
    // compiler's default paths (/usr/include, /usr/lib/<triple>) are tried.
    if let Some(flags) = pkg_config("--cflags-only-I") {
        for dir in flags.split_whitespace().filter_map(|f| f.strip_prefix("-I")) {
            build.include(dir);
        }
    }
    if let Some(flags) = pkg_config("--libs-only-L") {
        for dir in flags.split_whitespace().filter_map(|f| f.strip_prefix("-L")) {
            println!("cargo:rustc-link-search=native={dir}");
        }
    }
    build.compile("mctspo_box2d_shim");
    println!("cargo:rustc-link-lib=dylib=box2d");
    record_git_commit();
}

/// `MCTSPO_GIT_COMMIT` for the run records; "unknown" outside a git checkout.
fn record_git_commit() {
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    if let Some(head) = git(&["rev-parse", "--git-path", "HEAD"]) {
        println!("cargo:rerun-if-changed={head}");
    }
    if let Some(refs) = git(&["rev-parse", "--git-path", "refs/heads"]) {
        println!("cargo:rerun-if-changed={refs}");
    }
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=MCTSPO_GIT_COMMIT={commit}");
}

fn pkg_config(arg: &str) -> Option<String> {
    let out = Command::new("pkg-config").args([arg, "box2d"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}
