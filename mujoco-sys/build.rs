use std::{env, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=shim/guard.h");
    println!("cargo:rerun-if-changed=shim/guard.c");
    // The guard first: it references libmujoco, which is linked after it.
    cc::Build::new()
        .file("shim/guard.c")
        .std("c11")
        .warnings(true)
        .extra_warnings(true)
        .compile("mctspo_mjguard");
    println!("cargo:rustc-link-lib=dylib=mujoco");
    let bindings = bindgen::Builder::default()
        .header("wrapper.h")
        // mjv_/mjr_: the abstract scene and its OpenGL renderer (src/render/mujoco/).
        .allowlist_function("mj_.*|mju_.*|mjd_.*|mjg_.*|mjv_.*|mjr_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .blocklist_function("mjui_.*")
        .prepend_enum_name(false)
        .no_copy("mj(Model|Data|VFS)_")
        .no_default("mj(Model|Data|VFS)_")
        .layout_tests(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .expect("bindgen failed on <mujoco/mujoco.h>: is libmujoco-dev (2.2.2) installed?");
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("bindings.rs");
    bindings.write_to_file(out).expect("could not write bindings");
}
