//! Raw bindgen declarations for Debian's MuJoCo 2.2.2 (`libmujoco-dev`), plus the
//! declarations of the C guard in `shim/guard.c` (`mjg_*`: MuJoCo's fatal errors come
//! back as return codes, its warnings are kept per thread). Nothing else.
//!
//! Call `mjg_install` once before any other MuJoCo function (the safe layer does), and
//! check `mj_version() == mjVERSION_HEADER`.
#![allow(non_upper_case_globals, non_camel_case_types, non_snake_case, clippy::approx_constant)]
#![allow(clippy::all)]
include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
