//! No function in `src/` runs over 100 lines, signature to closing brace (issue 49): a
//! longer one is split, unless it is a flat table or match, which reads no better in
//! pieces; those are listed in [`ALLOWED`] with the reason. Functions are read as Rust
//! (`syn`): free functions, methods, trait methods with a body, and functions nested in
//! other functions or in inline modules, tests included.

use std::path::{Path, PathBuf};

use syn::visit::Visit;

/// The most lines a function may span.
const MAX_LINES: usize = 100;

/// Functions allowed over [`MAX_LINES`]: (file under `src/`, function name, why). One that
/// no longer needs its place fails the test too, so this list only shrinks.
const ALLOWED: &[(&str, &str, &str)] = &[];

/// The `.rs` files under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let files = crate::support::files_under(dir);
    out.extend(files.into_iter().filter(|p| p.extension().is_some_and(|e| e == "rs")));
}

/// Each function of a file with the lines it spans.
#[derive(Default)]
struct Lengths {
    found: Vec<(String, usize)>,
}

impl Lengths {
    fn add(&mut self, name: &syn::Ident, sig: &syn::Signature, block: &syn::Block) {
        let first = sig.fn_token.span.start().line;
        let last = block.brace_token.span.close().end().line;
        self.found.push((name.to_string(), last + 1 - first));
    }
}

impl<'ast> Visit<'ast> for Lengths {
    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        self.add(&f.sig.ident, &f.sig, &f.block);
        syn::visit::visit_item_fn(self, f);
    }

    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        self.add(&f.sig.ident, &f.sig, &f.block);
        syn::visit::visit_impl_item_fn(self, f);
    }

    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if let Some(block) = &f.default {
            self.add(&f.sig.ident, &f.sig, block);
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

/// The functions of `source` with their lengths in lines.
fn function_lengths(source: &str) -> Vec<(String, usize)> {
    let file = syn::parse_file(source).unwrap();
    let mut lengths = Lengths::default();
    lengths.visit_file(&file);
    lengths.found
}

/// Every function in `src/` over the limit: (file under `src/`, name, lines).
fn long_functions() -> Vec<(String, String, usize)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut long = Vec::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
        let source = std::fs::read_to_string(&file).unwrap();
        for (name, lines) in function_lengths(&source) {
            if lines > MAX_LINES {
                long.push((rel.clone(), name, lines));
            }
        }
    }
    long
}

#[test]
fn no_function_in_src_is_over_100_lines() {
    let long = long_functions();
    let mut wrong = Vec::new();
    for (file, name, lines) in &long {
        let allowed = ALLOWED.iter().any(|(f, n, _)| f == file && n == name);
        if !allowed {
            wrong.push(format!("src/{file}: fn {name} is {lines} lines (at most {MAX_LINES})"));
        }
    }
    for (file, name, why) in ALLOWED {
        if !long.iter().any(|(f, n, _)| f == file && n == name) {
            wrong.push(format!("src/{file}: fn {name} is allowed ({why}) but is not over"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn a_function_spans_its_signature_to_its_closing_brace() {
    let source = "/// doc\n#[inline]\npub fn a(\n    x: u8,\n) -> u8 {\n    x\n}\n\
                  impl S {\n    fn b(&self) {\n        fn c() {}\n    }\n}\n\
                  trait T {\n    fn d();\n    fn e() {\n    }\n}\n";
    let lengths = function_lengths(source);
    let expect = [("a", 5), ("b", 3), ("c", 1), ("e", 2)];
    let got: Vec<(&str, usize)> = lengths.iter().map(|(n, l)| (n.as_str(), *l)).collect();
    assert_eq!(got, expect);
}
