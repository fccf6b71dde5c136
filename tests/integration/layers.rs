//! The library's layers (docs/design.md §1): every `crate::`, `$crate::` and `super::` path
//! in `src/` may name its own top-level module or one on a lower layer, never one above it
//! or beside it on the same layer. Each file is read as Rust (`syn`): use trees (groups,
//! nested groups, globs), paths in types, expressions, patterns and attributes, macro
//! paths, the tokens of macro bodies and arguments, and inline modules, whose `super::`
//! is their own parent. Paths in comments count too (doc comments and whole-line `//`
//! comments): a doc link that points up is a dependency a reader follows. Inside `algos/`,
//! no import loop joins two of its units; there code under `#[cfg(test)]` (an item, an
//! inline module, a module file) may reach anything.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use proc_macro2::{Delimiter, TokenStream, TokenTree};
use syn::visit::Visit;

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

/// The `.rs` files under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let files = crate::support::files_under(dir);
    out.extend(files.into_iter().filter(|p| p.extension().is_some_and(|e| e == "rs")));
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

fn strings(parts: &[&str]) -> Vec<String> {
    parts.iter().map(|p| p.to_string()).collect()
}

/// A path one file names, from the crate's root (`[envs, registry, find]`); a segment `*`
/// is a glob, `$x` a macro's metavariable (a name its caller gives).
#[derive(Debug)]
struct Reference {
    line: usize,
    path: Vec<String>,
    /// Under `#[cfg(test)]` (an item, an inline module).
    in_test: bool,
}

/// `raw` (`crate::a::b`, `super::super::c`, `self::d`, as segments) from the crate's root,
/// `module` being where it is written; `None` for a path that does not start in this
/// crate (a local name, another crate) or climbs past the root.
fn resolve(raw: &[String], module: &[String]) -> Option<Vec<String>> {
    let (mut at, rest) = match raw.first()?.as_str() {
        "crate" | "$crate" => (Vec::new(), &raw[1..]),
        "super" | "self" => (module.to_vec(), raw),
        _ => return None,
    };
    let mut rest = rest.iter().peekable();
    while let Some(s) = rest.next_if(|s| *s == "super" || *s == "self") {
        if s == "super" {
            at.pop()?;
        }
    }
    at.extend(rest.cloned());
    Some(at)
}

fn is_punct(token: Option<&TokenTree>, c: char) -> bool {
    matches!(token, Some(TokenTree::Punct(p)) if p.as_char() == c)
}

/// Whether `tokens[i..]` starts with `::`.
fn at_path_separator(tokens: &[TokenTree], i: usize) -> bool {
    is_punct(tokens.get(i), ':') && is_punct(tokens.get(i + 1), ':')
}

/// The paths `tokens` spells from its start (after a `::`), each appended to `path`:
/// segments joined by `::`, braced groups (`{a, b::{c}}`), `*` and `$x`.
fn path_tail(tokens: &[TokenTree], mut path: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut i = 0;
    loop {
        match tokens.get(i) {
            Some(TokenTree::Ident(ident)) => {
                path.push(ident.to_string());
                i += 1;
            }
            Some(TokenTree::Punct(p)) if p.as_char() == '$' => match tokens.get(i + 1) {
                Some(TokenTree::Ident(ident)) => {
                    path.push(format!("${ident}"));
                    i += 2;
                }
                _ => break,
            },
            Some(TokenTree::Punct(p)) if p.as_char() == '*' => {
                path.push("*".into());
                break;
            }
            Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                let inner: Vec<TokenTree> = g.stream().into_iter().collect();
                for item in inner.split(|t| is_punct(Some(t), ',')).filter(|t| !t.is_empty()) {
                    path_tail(item, path.clone(), out);
                }
                return;
            }
            _ => break,
        }
        if !at_path_separator(tokens, i) {
            break;
        }
        i += 2;
    }
    out.push(path);
}

/// Each path in `tokens` (a macro's body or arguments, an attribute's) that starts at
/// `crate`, `$crate` or `super`, with the line it starts on; groups are read inside.
fn token_paths(tokens: TokenStream, out: &mut Vec<(usize, Vec<String>)>) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    for (i, token) in tokens.iter().enumerate() {
        match token {
            TokenTree::Group(g) => token_paths(g.stream(), out),
            TokenTree::Ident(ident) if ident == "crate" || ident == "super" => {
                // A segment of a longer path (`super::super::x`) was read from its start.
                let inside_a_path = i >= 2 && at_path_separator(&tokens, i - 2);
                if inside_a_path || !at_path_separator(&tokens, i + 1) {
                    continue;
                }
                let mut paths = Vec::new();
                path_tail(&tokens[i + 3..], vec![ident.to_string()], &mut paths);
                let line = ident.span().start().line;
                out.extend(paths.into_iter().map(|p| (line, p)));
            }
            _ => {}
        }
    }
}

/// The paths in prose (a comment's text): each `crate::`, `$crate::` or `super::` that
/// starts one, read as tokens up to the first character no path holds.
fn prose_paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let starts = text.match_indices("crate::").chain(text.match_indices("super::"));
    for (i, _) in starts {
        let before = &text[..i];
        if before.ends_with("::") || before.ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let mut depth = 0usize;
        let end = text[i..]
            .char_indices()
            .find(|&(_, c)| match c {
                '{' => {
                    depth += 1;
                    false
                }
                '}' if depth > 0 => {
                    depth -= 1;
                    false
                }
                ',' | ' ' => depth == 0,
                c => !(c.is_alphanumeric() || "_:*".contains(c)),
            })
            .map_or(text.len(), |(j, _)| i + j);
        // A group the line cuts short: its head still names a module.
        let spelled = &text[i..end];
        let tokens = spelled.parse::<TokenStream>().or_else(|_| {
            spelled[..spelled.find('{').unwrap_or(spelled.len())].trim_end_matches(':').parse()
        });
        let Ok(tokens) = tokens else { continue };
        let tokens: Vec<TokenTree> = tokens.into_iter().collect();
        let Some(TokenTree::Ident(first)) = tokens.first() else { continue };
        if at_path_separator(&tokens, 1) {
            path_tail(&tokens[3..], vec![first.to_string()], &mut out);
        }
    }
    out
}

/// Whether `attrs` hold `#[cfg(test)]` (or `#[cfg(all(test, ...))]`): test-only code.
fn is_test_only(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().filter(|a| a.path().is_ident("cfg")).any(|a| {
        let Ok(meta) = a.parse_args::<syn::Meta>() else { return false };
        match meta {
            syn::Meta::Path(p) => p.is_ident("test"),
            syn::Meta::List(l) if l.path.is_ident("all") => {
                l.tokens.into_iter().any(|t| matches!(t, TokenTree::Ident(i) if i == "test"))
            }
            _ => false,
        }
    })
}

fn item_attrs(item: &syn::Item) -> &[syn::Attribute] {
    use syn::Item;
    match item {
        Item::Const(i) => &i.attrs,
        Item::Enum(i) => &i.attrs,
        Item::ExternCrate(i) => &i.attrs,
        Item::Fn(i) => &i.attrs,
        Item::ForeignMod(i) => &i.attrs,
        Item::Impl(i) => &i.attrs,
        Item::Macro(i) => &i.attrs,
        Item::Mod(i) => &i.attrs,
        Item::Static(i) => &i.attrs,
        Item::Struct(i) => &i.attrs,
        Item::Trait(i) => &i.attrs,
        Item::TraitAlias(i) => &i.attrs,
        Item::Type(i) => &i.attrs,
        Item::Union(i) => &i.attrs,
        Item::Use(i) => &i.attrs,
        _ => &[],
    }
}

fn impl_item_attrs(item: &syn::ImplItem) -> &[syn::Attribute] {
    use syn::ImplItem;
    match item {
        ImplItem::Const(i) => &i.attrs,
        ImplItem::Fn(i) => &i.attrs,
        ImplItem::Type(i) => &i.attrs,
        ImplItem::Macro(i) => &i.attrs,
        _ => &[],
    }
}

/// Walks one file, knowing which module it is in (inline modules included) and whether
/// it is inside test-only code.
struct PathCollector {
    module: Vec<String>,
    test_depth: usize,
    refs: Vec<Reference>,
    /// Out-of-line modules declared under `#[cfg(test)]` (`mod tests;`), from the root.
    test_modules: Vec<Vec<String>>,
}

impl PathCollector {
    fn add(&mut self, line: usize, raw: &[String]) {
        if let Some(path) = resolve(raw, &self.module).filter(|p| !p.is_empty()) {
            self.refs.push(Reference { line, path, in_test: self.test_depth > 0 });
        }
    }

    fn add_tokens(&mut self, tokens: TokenStream) {
        let mut found = Vec::new();
        token_paths(tokens, &mut found);
        for (line, raw) in found {
            self.add(line, &raw);
        }
    }

    fn use_tree(&mut self, tree: &syn::UseTree, mut raw: Vec<String>) {
        use syn::UseTree;
        let line = match tree {
            UseTree::Path(p) => {
                raw.push(p.ident.to_string());
                return self.use_tree(&p.tree, raw);
            }
            UseTree::Group(g) => {
                for item in &g.items {
                    self.use_tree(item, raw.clone());
                }
                return;
            }
            UseTree::Name(n) => {
                if n.ident != "self" {
                    raw.push(n.ident.to_string());
                }
                n.ident.span().start().line
            }
            UseTree::Rename(r) => {
                raw.push(r.ident.to_string());
                r.ident.span().start().line
            }
            UseTree::Glob(g) => {
                raw.push("*".into());
                g.star_token.spans[0].start().line
            }
        };
        self.add(line, &raw);
    }

    fn in_test_if(&mut self, test_only: bool, visit: impl FnOnce(&mut Self)) {
        self.test_depth += usize::from(test_only);
        visit(self);
        self.test_depth -= usize::from(test_only);
    }
}

impl<'ast> Visit<'ast> for PathCollector {
    fn visit_item(&mut self, item: &'ast syn::Item) {
        let test_only = is_test_only(item_attrs(item));
        self.in_test_if(test_only, |c| syn::visit::visit_item(c, item));
    }

    fn visit_impl_item(&mut self, item: &'ast syn::ImplItem) {
        let test_only = is_test_only(impl_item_attrs(item));
        self.in_test_if(test_only, |c| syn::visit::visit_impl_item(c, item));
    }

    fn visit_item_mod(&mut self, item: &'ast syn::ItemMod) {
        // Its attributes are written in the enclosing module; its items inside it.
        for attr in &item.attrs {
            self.visit_attribute(attr);
        }
        self.module.push(item.ident.to_string());
        match &item.content {
            Some((_, items)) => items.iter().for_each(|i| self.visit_item(i)),
            None if self.test_depth > 0 => self.test_modules.push(self.module.clone()),
            None => {}
        }
        self.module.pop();
    }

    fn visit_item_use(&mut self, item: &'ast syn::ItemUse) {
        for attr in &item.attrs {
            self.visit_attribute(attr);
        }
        self.use_tree(&item.tree, Vec::new());
    }

    fn visit_path(&mut self, path: &'ast syn::Path) {
        if path.leading_colon.is_none() {
            let raw: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
            self.add(path.segments[0].ident.span().start().line, &raw);
        }
        syn::visit::visit_path(self, path);
    }

    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        self.add_tokens(mac.tokens.clone());
        syn::visit::visit_macro(self, mac);
    }

    fn visit_attribute(&mut self, attr: &'ast syn::Attribute) {
        match &attr.meta {
            syn::Meta::NameValue(nv) if nv.path.is_ident("doc") => {
                if let syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Str(text), .. }) = &nv.value {
                    let line = text.span().start().line;
                    for raw in prose_paths(&text.value()) {
                        self.add(line, &raw);
                    }
                }
            }
            syn::Meta::List(list) => self.add_tokens(list.tokens.clone()),
            _ => {}
        }
        syn::visit::visit_attribute(self, attr);
    }
}

/// Every path `source` (a file of module `module`) names inside this crate, and the
/// out-of-line modules it declares under `#[cfg(test)]`.
fn references(source: &str, module: &[String]) -> (Vec<Reference>, Vec<Vec<String>>) {
    let file = syn::parse_file(source).unwrap_or_else(|e| panic!("{module:?}: {e}"));
    let mut collector = PathCollector {
        module: module.to_vec(),
        test_depth: 0,
        refs: Vec::new(),
        test_modules: Vec::new(),
    };
    collector.visit_file(&file);
    // Comments that are not docs (`// see crate::x`) are no tokens: read their lines.
    for (n, line) in source.lines().enumerate() {
        let text = line.trim_start();
        if text.starts_with("//") && !text.starts_with("///") && !text.starts_with("//!") {
            for raw in prose_paths(text) {
                collector.add(n + 1, &raw);
            }
        }
    }
    (collector.refs, collector.test_modules)
}

/// The top-level modules `source` names, with their lines (own module included).
fn named_modules(source: &str, module: &[&str]) -> Vec<(usize, String)> {
    let (refs, _) = references(source, &strings(module));
    refs.into_iter().map(|r| (r.line, r.path[0].clone())).collect()
}

/// What is wrong with top-level module `own` naming `named`, if anything (`KNOWN_UPWARD`
/// aside).
fn against_the_layers(own: &str, named: &str) -> Option<String> {
    if own == named {
        return None;
    }
    if named == "*" {
        return Some(format!(
            "`{own}` globs the crate's root (`crate::*`, or `super::*` of a top-level module), \
             which names every module: name the ones it uses"
        ));
    }
    if named.starts_with('$') {
        return Some(format!(
            "`{own}` names `$crate::{named}`, a module its macro's caller picks: the layers \
             cannot be read; spell the module out"
        ));
    }
    let (Some(from), Some(to)) = (layer_of(own), layer_of(named)) else {
        return Some(format!(
            "`{own}` or `{named}` is on no layer: add it to LAYERS here and to docs/design.md §1"
        ));
    };
    if to > from {
        return None;
    }
    let how = if to == from { "beside it on its layer" } else { "above it" };
    Some(format!("`{own}` names `{named}`, {how}"))
}

/// `src/` as the layer checks read it: each library file (relative to `src/`) with its
/// module and source. The binary (`main.rs` and the modules it declares) is left out.
fn library_files() -> Vec<(PathBuf, Vec<String>, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let main = syn::parse_file(&std::fs::read_to_string(src.join("main.rs")).unwrap()).unwrap();
    let binary: Vec<String> = main
        .items
        .iter()
        .filter_map(|i| match i {
            syn::Item::Mod(m) => Some(m.ident.to_string()),
            _ => None,
        })
        .collect();
    let mut out = Vec::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap().to_path_buf();
        let module = module_path(&rel);
        if rel == Path::new("main.rs")
            || rel == Path::new("lib.rs")
            || rel.starts_with("bin")
            || binary.contains(&module[0])
        {
            continue;
        }
        out.push((rel, module, std::fs::read_to_string(&file).unwrap()));
    }
    out
}

#[test]
fn every_import_points_down_the_layers() {
    let mut wrong = Vec::new();
    let mut known_used = BTreeSet::new();
    let mut count = 0;
    for (rel, module, source) in library_files() {
        let file = format!("src/{}", rel.display());
        let own = &module[0];
        for reference in references(&source, &module).0 {
            count += 1;
            let named = &reference.path[0];
            let Some(why) = against_the_layers(own, named) else { continue };
            if let Some(k) = KNOWN_UPWARD.iter().position(|(f, m, _)| *f == file && m == named) {
                known_used.insert(k);
                continue;
            }
            wrong.push(format!("{file}:{}: {why}", reference.line));
        }
    }
    assert!(count > 1000, "only {count} paths read in src/");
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
    let declared: Vec<String> = syn::parse_file(&lib)
        .unwrap()
        .items
        .into_iter()
        .filter_map(|i| match i {
            syn::Item::Mod(m) => Some(m.ident.to_string()),
            _ => None,
        })
        .collect();
    assert!(declared.len() > 5, "{declared:?}");
    for m in declared {
        let on: Vec<_> = LAYERS.iter().filter(|l| l.contains(&m.as_str())).collect();
        assert_eq!(on.len(), 1, "`{m}` must be on exactly one layer");
    }
}

/// The top-level modules `source` names, without lines.
fn modules_named(source: &str, module: &[&str]) -> Vec<String> {
    named_modules(source, module).into_iter().map(|(_, m)| m).collect()
}

#[test]
fn paths_are_read_as_modules() {
    let here = ["algos", "deep_ga", "bench"];
    assert_eq!(modules_named("use crate::run::{RunError, RunSpec};", &here), ["run", "run"]);
    assert_eq!(modules_named("use crate::{envs, policy::x};", &here), ["envs", "policy"]);
    assert_eq!(modules_named("use super::super::settings;", &here), ["algos"]);
    assert_eq!(modules_named("use super::super::super::bench::x;", &here), ["bench"]);
    assert_eq!(
        modules_named("fn f(x: crate::envs::Family) -> u8 { crate::stop::now(); 0 }", &here),
        ["envs", "stop"]
    );
    assert_eq!(
        modules_named("macro_rules! m { () => { $crate::envs::Family }; }", &here),
        ["envs"]
    );
    assert_eq!(
        modules_named("fn f() { crate::timing::t!(); g!(crate::timing::T) }", &here),
        ["timing", "timing"]
    );
    assert_eq!(
        modules_named("/// See [`crate::report::x`] and [`super::y`].\nfn f() {}", &here),
        ["report", "algos"]
    );
    assert_eq!(modules_named("// see crate::video::x\nfn f() {}", &here), ["video"]);
    assert!(modules_named("fn f() { let x = 1; /* no path */ }", &here).is_empty());
    assert!(
        modules_named("use std::fmt; use ::crate_x::y; pub(crate) fn f() {}", &here).is_empty()
    );
    // Lines are the path's own.
    assert_eq!(named_modules("\n\nuse crate::envs::Env;", &here), [(3, "envs".to_string())]);
}

/// The escapes of a line-by-line reading: each is planted in `run` and must be reported.
#[test]
fn paths_a_line_reader_missed_point_up_and_are_caught() {
    let planted: &[(&str, &str)] = &[
        ("a group rustfmt breaks over lines", "use crate::{\n    envs::Env,\n    sweep::Plan,\n};"),
        ("nested groups", "use crate::{envs::{Env}, sweep::Plan};"),
        ("super:: groups of a top-level module", "use super::{envs, sweep};"),
        ("super::* of a top-level module", "use super::*;"),
        (
            "$crate built from a caller's token",
            "macro_rules! m { ($layer:ident) => { $crate::$layer::Thing }; }",
        ),
        ("$crate in a macro's body", "macro_rules! m { () => { $crate::sweep::Plan }; }"),
        ("a path in a macro's arguments", "fn f() { let _ = matches!(x, crate::report::Y); }"),
        (
            "a use in a restricted inline module",
            "pub(crate) mod x {\n    use super::super::gym::G;\n}",
        ),
        ("a path in a type", "struct S(Vec<crate::algos::Algo>);"),
        ("a path in an attribute", "#[derive(crate::bench::Probe)]\nstruct S;"),
    ];
    for (what, source) in planted {
        let named = named_modules(source, &["run"]);
        let caught: Vec<String> =
            named.iter().filter_map(|(_, m)| against_the_layers("run", m)).collect();
        assert!(!caught.is_empty(), "{what} passed unseen: {source}\nnamed {named:?}");
    }
    // An inline module's `super::` is the file's module, whatever its visibility.
    assert_eq!(modules_named("pub(crate) mod x { use super::Y; }", &["run"]), ["run"]);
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

/// The units under `src/algos` that the non-test code of `source` names (through
/// `crate::algos::` or `super::`), `module` being the file's module; `*` for a glob of
/// `algos` itself.
fn algos_units_named(source: &str, module: &[String]) -> Vec<String> {
    references(source, module)
        .0
        .into_iter()
        .filter(|r| !r.in_test && r.path.len() > 1 && r.path[0] == "algos")
        .map(|r| r.path[1].clone())
        .collect()
}

/// Unit -> the other units under `src/algos` its non-test code names.
fn algos_edges() -> BTreeMap<String, BTreeSet<String>> {
    let units = algos_units();
    let files: Vec<_> =
        library_files().into_iter().filter(|(_, m, _)| m.len() > 1 && m[0] == "algos").collect();
    // A module declared `#[cfg(test)] mod tests;` is test code, file and all.
    let test_modules: Vec<Vec<String>> =
        files.iter().flat_map(|(_, module, source)| references(source, module).1).collect();
    let mut edges = BTreeMap::<String, BTreeSet<String>>::new();
    for (_, module, source) in &files {
        if test_modules.iter().any(|t| module.starts_with(t)) {
            continue;
        }
        let own = &module[1];
        for named in algos_units_named(source, module) {
            if &named != own && (units.contains(&named) || named == "*") {
                edges.entry(own.clone()).or_default().insert(named);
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
    let globs: Vec<&String> =
        edges.iter().filter(|(_, e)| e.contains("*")).map(|(u, _)| u).collect();
    assert!(globs.is_empty(), "units that glob src/algos/mod.rs (name what they use): {globs:?}");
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
    let here = strings(&["algos", "deep_ga", "bench"]);
    assert_eq!(
        algos_units_named("use crate::algos::{replay, settings::X};", &here),
        ["replay", "settings"]
    );
    assert_eq!(algos_units_named("use super::super::registry::Algo;", &here), ["registry"]);
    assert_eq!(algos_units_named("use super::config::DeepGaConfig;", &here), ["deep_ga"]);
    assert!(algos_units_named("use crate::run::RunSpec;", &here).is_empty());
    assert_eq!(algos_units_named("use super::super::*;", &here), ["*"]);
}

#[test]
fn only_test_code_is_left_out_of_the_algorithms_cycle_check() {
    let here = strings(&["algos", "deep_ga"]);
    // Code after a file's first `#[cfg(test)]` item is still the unit's code.
    let after_a_test_item =
        "#[cfg(test)]\nfn helper() {}\nfn real() { crate::algos::registry::find(); }";
    assert_eq!(algos_units_named(after_a_test_item, &here), ["registry"]);
    let test_code = "#[cfg(test)]\nmod tests { use crate::algos::registry::X; }\n\
                     impl S { #[cfg(all(test, unix))] fn t() { crate::algos::replay::r(); } }";
    assert!(algos_units_named(test_code, &here).is_empty());
    // `cfg(any(test, ...))` also builds outside tests.
    let both = "#[cfg(any(test, feature = \"x\"))]\nuse crate::algos::replay::R;";
    assert_eq!(algos_units_named(both, &here), ["replay"]);
    let (_, test_modules) = references("#[cfg(test)]\nmod tests;\nmod real;", &here);
    assert_eq!(test_modules, [strings(&["algos", "deep_ga", "tests"])]);
}
