//! Compiles the walker's Box2D shim (C++, via `cc`) against Debian's libbox2d 2.4.1.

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
}

fn pkg_config(arg: &str) -> Option<String> {
    let out = Command::new("pkg-config").args([arg, "box2d"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}
