//! Tidy tests: rules of the code base checked by reading `src/`, as rust-analyzer's tidy
//! tests do. The layering of `src/lib.rs` ("`nodes` and `knowledge` know nothing of `check`
//! or `compile`", "`sim` knows nothing of the language", ...) is enforced here from the
//! `crate::` paths each module names, and the lint registry from the codes the sources emit.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The top-level module a file of `src/` belongs to (`src/check/lints/mod.rs` -> `check`).
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// The code of a file without comments (line comments and doc comments), so that a doc link
/// to `crate::knowledge` is not an import.
fn code_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().filter_map(|(i, l)| {
        let code = match l.find("//") {
            // A `//` inside a string literal is rare in this code base; the check errs on
            // the side of ignoring the rest of the line.
            Some(p) => &l[..p],
            None => l,
        };
        (!code.trim().is_empty()).then_some((i + 1, code))
    })
}

/// The top-level modules named by `crate::NAME` paths in `code`.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(p) = rest.find("crate::") {
        let after = &rest[p + "crate::".len()..];
        let name: String = after
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.push(name);
        }
        rest = after;
    }
    out
}

/// What each module may name: the descent of `src/lib.rs`, bottom up. `cli`, `experiment`
/// and `report` sit on top; the rules below keep every import pointing down.
fn allowed(module: &str) -> Option<&'static [&'static str]> {
    Some(match module {
        "math" | "rng" | "diag" => &["math", "rng", "diag"],
        "syntax" => &["diag", "math"],
        "stats" => &["math", "rng"],
        "sim" => &["math", "rng"],
        // The catalogue: between `check` and `knowledge`/`sim`; no model or plan ids.
        "nodes" => &["math", "rng", "sim"],
        "knowledge" => &["math", "rng", "sim", "nodes"],
        "check" => &["diag", "syntax", "nodes", "knowledge", "sim", "math", "rng"],
        // `compile` never sees source text: no `syntax`, no `diag`.
        "compile" => &["check", "nodes", "knowledge", "sim", "math", "rng"],
        "experiment" => &[
            "check",
            "compile",
            "nodes",
            "knowledge",
            "sim",
            "stats",
            "diag",
            "math",
            "rng",
        ],
        "report" => &[
            "experiment",
            "stats",
            "sim",
            "knowledge",
            "nodes",
            "diag",
            "math",
            "rng",
        ],
        _ => return None,
    })
}

#[test]
fn imports_follow_the_layering() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut errors = Vec::new();
    for file in rust_files(&src) {
        let module = module_of(&src, &file);
        let Some(ok) = allowed(&module) else {
            continue; // cli, lib.rs, main.rs: anything
        };
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, code) in code_lines(&text) {
            for name in crate_paths(code) {
                if name != module && !ok.contains(&name.as_str()) {
                    errors.push(format!(
                        "{}:{line}: `{module}` names `crate::{name}`",
                        file.strip_prefix(&src).unwrap().display()
                    ));
                }
            }
        }
    }
    assert!(
        errors.is_empty(),
        "imports that run up:\n{}",
        errors.join("\n")
    );
}

#[test]
fn compile_reads_only_the_model_of_check() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/compile");
    for file in rust_files(&dir) {
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, code) in code_lines(&text) {
            let mut rest = code;
            while let Some(p) = rest.find("crate::check::") {
                let after = &rest[p + "crate::check::".len()..];
                assert!(
                    after.starts_with("model"),
                    "{}:{line}: compile names check beyond its model",
                    file.display()
                );
                rest = after;
            }
        }
    }
}

/// The codes passed as literals to `Diagnostic::error(`, `::warning(` and `::new(`.
fn literal_codes(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for ctor in [
        "Diagnostic::error(",
        "Diagnostic::warning(",
        "Diagnostic::new(",
    ] {
        let mut rest = text;
        while let Some(p) = rest.find(ctor) {
            let after = rest[p + ctor.len()..].trim_start();
            if let Some(lit) = after.strip_prefix('"')
                && let Some(end) = lit.find('"')
            {
                out.push(lit[..end].to_string());
            }
            rest = &rest[p + ctor.len()..];
        }
    }
    out
}

#[test]
fn every_emitted_code_is_declared_documented_and_listed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let listed: BTreeSet<&str> = fcmsim::check::lint_docs().iter().map(|d| d.code).collect();

    // Codes written as literals outside the registry (the parser, the CLI, experiments).
    let mut missing = Vec::new();
    for file in rust_files(&root.join("src")) {
        if file.ends_with("diag.rs") {
            continue; // the constructors themselves and their unit test
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for code in literal_codes(&text) {
            if !listed.contains(code.as_str()) {
                missing.push(format!("{}: `{code}`", file.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "codes missing from the registry:\n{}",
        missing.join("\n")
    );

    // Every declared lint is listed by `fcmsim lints` (`lint_docs`).
    let mut declared = Vec::new();
    for file in rust_files(&root.join("src/check/lints")) {
        let text = std::fs::read_to_string(&file).unwrap();
        for (_, code) in code_lines(&text) {
            let t = code.trim();
            if let Some(rest) = t.strip_prefix("pub ")
                && let Some((_, tail)) = rest.split_once(", \"")
                && let Some((c, _)) = tail.split_once('"')
            {
                declared.push(c.to_string());
            }
        }
    }
    assert!(declared.len() >= 30, "found only {declared:?}");
    for c in &declared {
        assert!(
            listed.contains(c.as_str()),
            "`{c}` is declared but not listed"
        );
    }
    assert_eq!(
        declared.len(),
        listed.len(),
        "listed but not declared with declare_lint!"
    );

    // Codes in committed snapshots (what users have seen) are all listed.
    for file in std::fs::read_dir(root.join("tests/snapshots")).unwrap() {
        let p = file.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        for l in text.lines() {
            if let Some(c) = l.trim().strip_prefix("\"code\": \"") {
                let c = c.trim_end_matches(['"', ',']);
                assert!(listed.contains(c), "{}: `{c}` is not listed", p.display());
            }
        }
    }
}

#[test]
fn the_layering_rules_can_fail() {
    // The checks above must see a violation when there is one.
    assert_eq!(crate_paths("use crate::check::model::Exchange;"), ["check"]);
    assert!(!allowed("nodes").unwrap().contains(&"check"));
    assert!(!allowed("knowledge").unwrap().contains(&"compile"));
    assert_eq!(
        literal_codes("Diagnostic::error(\n  \"made-up\", span, m)"),
        ["made-up"]
    );
    assert_eq!(
        code_lines("//! see crate::check\nlet x = 1; // crate::cli").count(),
        1
    );
}
