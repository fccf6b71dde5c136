//! The library's layers (docs/design.md §1): every `crate::` and `super::` path in
//! `src/` may name its own top-level module or one on a lower layer, never one above
//! it or beside it on the same layer. Paths in comments count too: a doc link that
//! points up is a dependency a reader follows.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The top-level modules, top layer first (docs/design.md §1 gives the same order).
const LAYERS: &[&[&str]] = &[
    // The command line: src/main.rs and the modules it declares (`cli/`) are the binary,
    // which reaches the library through `mctspo::`, below every layer here; not read.
    &["cli"],
    // Progress bars on stderr for the command line's runs and sweeps.
    &["progress"],
    // The tasks stepped from outside, for the Python package in python/.
    &["gym"],
    // The commands' libraries: grids of runs, reports over records, throughput probes.
    &["sweep", "report", "bench", "video"],
    &["algos"],
    &["run"],
    &["policy"],
    &["rollout", "rollout_csv"],
    // Frames of a task's state: MuJoCo's renderer on EGL, tiny-skia for the classic tasks.
    &["render"],
    &["envs"],
    &["stderr"],
    // Support with no dependency inside the crate.
    &["atomic_write", "timing", "number_text", "stop"],
];

/// Imports that point up, each with the reason it is still there (none today). One that is no
/// longer needed fails the test too, so this list only shrinks.
const KNOWN_UPWARD: &[(&str, &str, &str)] = &[];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|layer| layer.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of `file` (relative to `src/`): `algos/mctspo/tree.rs` is
/// `[algos, mctspo, tree]`, a `mod.rs` is its folder's module.
fn module_path(file: &Path) -> Vec<String> {
    let mut parts: Vec<String> =
        file.iter().map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

fn ident_at(text: &str) -> &str {
    let end = text.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(text.len());
    &text[..end]
}

/// Each chain of `super::`s in `line` (the start of one, not one after another path), as
/// the module it reaches from `module` and the name that follows it.
fn super_paths<'a>(line: &'a str, module: &'a [String]) -> Vec<(&'a [String], &'a str)> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(i) = rest.find("super::") {
        let before = &rest[..i];
        let mut after = &rest[i..];
        let mut ups = 0;
        while let Some(a) = after.strip_prefix("super::") {
            ups += 1;
            after = a;
        }
        if !before.ends_with("::") && ups <= module.len() {
            out.push((&module[..module.len() - ups], ident_at(after)));
        }
        rest = after;
    }
    out
}

/// The top-level modules `line` names through `crate::` (or `$crate::`) and `super::`
/// paths, `module` being the module the line is in.
fn named_modules(line: &str, module: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            // `crate::{a, b::c}`: each item's first segment.
            let group = &group[..group.find('}').unwrap_or(group.len())];
            out.extend(group.split(',').map(|g| ident_at(g.trim()).to_string()));
        } else {
            out.push(ident_at(after).to_string());
        }
        rest = after;
    }
    for (base, next) in super_paths(line, module) {
        match base.first() {
            Some(top) => out.push(top.clone()),
            None => out.push(next.to_string()),
        }
    }
    out.retain(|m| !m.is_empty() && m != "self");
    out
}

/// Every (file, line number, own top-level module, named top-level module) in `src/`.
fn imports() -> Vec<(String, usize, String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    // The binary's own modules: `mod x;` lines of main.rs (their `crate::` is the binary).
    let main = std::fs::read_to_string(src.join("main.rs")).unwrap();
    let binary: Vec<String> = main
        .lines()
        .filter_map(|l| l.trim().strip_prefix("mod ").or_else(|| l.trim().strip_prefix("pub mod ")))
        .map(|l| ident_at(l).to_string())
        .collect();
    let mut out = Vec::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap().to_path_buf();
        let top = module_path(&rel)[0].clone();
        if rel == Path::new("main.rs")
            || rel == Path::new("lib.rs")
            || rel.starts_with("bin")
            || binary.contains(&top)
        {
            continue;
        }
        let mut module = module_path(&rel);
        let own = module[0].clone();
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            // An inline module (`mod tests {`): its `super::` is the file's module.
            let t = line.trim_start();
            if (t.starts_with("mod ") || t.starts_with("pub mod ")) && t.ends_with('{') {
                module.push(String::new());
            }
            for named in named_modules(line, &module) {
                out.push((format!("src/{}", rel.display()), n + 1, own.clone(), named));
            }
        }
    }
    out
}

#[test]
fn every_import_points_down_the_layers() {
    let mut wrong = Vec::new();
    let mut known_used = BTreeSet::new();
    for (file, line, own, named) in imports() {
        if own == named {
            continue;
        }
        let (Some(from), Some(to)) = (layer_of(&own), layer_of(&named)) else {
            wrong.push(format!(
                "{file}:{line}: `{own}` or `{named}` is on no layer: add it to LAYERS here and \
                 to docs/design.md §1"
            ));
            continue;
        };
        if to > from {
            continue;
        }
        if let Some(k) = KNOWN_UPWARD.iter().position(|(f, m, _)| *f == file && *m == named) {
            known_used.insert(k);
            continue;
        }
        let how = if to == from { "beside it on its layer" } else { "above it" };
        wrong.push(format!("{file}:{line}: `{own}` names `{named}`, {how}"));
    }
    for (k, (file, module, _)) in KNOWN_UPWARD.iter().enumerate() {
        if !known_used.contains(&k) {
            wrong.push(format!("{file} no longer names `{module}`: drop it from KNOWN_UPWARD"));
        }
    }
    assert!(wrong.is_empty(), "imports against the layers:\n{}", wrong.join("\n"));
}

#[test]
fn every_top_level_module_is_on_one_layer() {
    let lib =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    let declared: Vec<&str> =
        lib.lines().filter_map(|l| l.trim().strip_prefix("pub mod ")).map(ident_at).collect();
    assert!(declared.len() > 5, "{declared:?}");
    for m in declared {
        let on: Vec<_> = LAYERS.iter().filter(|l| l.contains(&m)).collect();
        assert_eq!(on.len(), 1, "`{m}` must be on exactly one layer");
    }
}

#[test]
fn paths_are_read_as_modules() {
    let m = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let here = m(&["algos", "deep_ga", "bench"]);
    assert_eq!(named_modules("use crate::run::{RunError, RunSpec};", &here), ["run"]);
    assert_eq!(named_modules("use crate::{envs, policy::x};", &here), ["envs", "policy"]);
    assert_eq!(named_modules("use super::super::settings;", &here), ["algos"]);
    assert_eq!(named_modules("use super::super::super::bench::x;", &here), ["bench"]);
    assert_eq!(named_modules("$crate::envs::Family", &here), ["envs"]);
    assert!(named_modules("let x = 1; // no path", &here).is_empty());
}

/// The files and folders directly under `src/algos` (the units of [`algos_edges`]).
fn algos_units() -> BTreeSet<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/algos");
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() || p.extension().is_some_and(|e| e == "rs"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().to_string())
        .filter(|n| n != "mod")
        .collect()
}

/// The units under `src/algos` that `line` names (through `crate::algos::` or
/// `super::`), `module` being the module the line is in.
fn algos_units_named(line: &str, module: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(i) = rest.find("crate::algos::") {
        let after = &rest[i + "crate::algos::".len()..];
        match after.strip_prefix('{') {
            Some(group) => {
                let group = &group[..group.find('}').unwrap_or(group.len())];
                out.extend(group.split(',').map(|g| ident_at(g.trim()).to_string()));
            }
            None => out.push(ident_at(after).to_string()),
        }
        rest = after;
    }
    for (base, next) in super_paths(line, module) {
        if base == ["algos"] {
            out.push(next.to_string());
        } else if base.len() > 1 && base[0] == "algos" {
            out.push(base[1].clone());
        }
    }
    out
}

/// Unit -> the other units under `src/algos` its non-test code names.
fn algos_edges() -> std::collections::BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let units = algos_units();
    let mut files = Vec::new();
    rust_files(&src.join("algos"), &mut files);
    let mut edges = std::collections::BTreeMap::<String, BTreeSet<String>>::new();
    for file in files {
        let module = module_path(file.strip_prefix(&src).unwrap());
        let Some(own) = module.get(1).cloned() else { continue };
        let text = std::fs::read_to_string(&file).unwrap();
        // A unit's tests may reach anything; the code they test may not.
        let code = text.split("#[cfg(test)]").next().unwrap();
        for line in code.lines() {
            for named in algos_units_named(line, &module) {
                if named != own && units.contains(&named) {
                    edges.entry(own.clone()).or_default().insert(named);
                }
            }
        }
    }
    edges
}

#[test]
fn no_import_cycle_joins_two_units_of_the_algorithms() {
    // Each unit (an algorithm's folder, the registry, the contract, ...) may have cycles
    // inside it; between two of them the imports form no loop.
    let edges = algos_edges();
    assert!(edges.get("registry").is_some_and(|e| e.contains("mctspo")), "{edges:?}");
    let mut loops = Vec::new();
    for start in edges.keys() {
        // Depth-first from `start`: a path back to it is a loop.
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        let mut seen = BTreeSet::new();
        while let Some((at, path)) = stack.pop() {
            for next in edges.get(&at).into_iter().flatten() {
                if next == start {
                    loops.push(format!("{} -> {start}", path.join(" -> ")));
                } else if seen.insert(next.clone()) {
                    let mut p = path.clone();
                    p.push(next.clone());
                    stack.push((next.clone(), p));
                }
            }
        }
    }
    assert!(loops.is_empty(), "import loops between units of src/algos:\n{}", loops.join("\n"));
}

#[test]
fn algos_units_are_read_from_paths() {
    let m = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let here = m(&["algos", "deep_ga", "bench"]);
    assert_eq!(
        algos_units_named("use crate::algos::{replay, settings::X};", &here),
        ["replay", "settings"]
    );
    assert_eq!(algos_units_named("use super::super::registry::Algo;", &here), ["registry"]);
    assert_eq!(algos_units_named("use super::config::DeepGaConfig;", &here), ["deep_ga"]);
    assert!(algos_units_named("use crate::run::RunSpec;", &here).is_empty());
}
