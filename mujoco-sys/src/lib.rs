//! Raw bindgen declarations for Debian's MuJoCo 2.2.2 (`libmujoco-dev`). Nothing else.
#![allow(non_upper_case_globals, non_camel_case_types, non_snake_case, clippy::approx_constant)]
#![allow(clippy::all)]
include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
