//! Tidy tests: rules of the code base checked by reading `src/`, as rust-analyzer's tidy
//! tests do. The layering of `src/lib.rs` ("`nodes` and `knowledge` know nothing of `check`
//! or `compile`", "`sim` knows nothing of the language", ...) is enforced here from the
//! `crate::` paths each module names, the files of no folder import a circle (and `src/cli/`'s
//! not even with its `mod.rs`), no file outside a test module takes its parent's names by
//! `use super::*`, and the lint registry is checked from the codes the sources emit.

use std::collections::{BTreeMap, BTreeSet};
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
        // The catalogue: between `check` and `knowledge`/`sim`; no model ids (the plan ids a
        // small kind's slot names live in `nodes/slot.rs`, and `compile` re-exports them).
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
        // Editor features: pure, over a check session; the server is `cli`'s.
        "ide" => &["check", "syntax", "experiment", "nodes", "diag", "math"],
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

/// The files of `src/cli/` that `code` (of file `own`; `mod` is `mod.rs`) names: through
/// `crate::cli::NAME` and `crate::cli::{NAME, ..}` paths (an item that is not a file, such as
/// `crate::cli::Failure`, is `mod.rs`'s), `super::NAME`, and, in `mod.rs`, the bare
/// `NAME::` paths by which it names the files it declares.
fn cli_names(code: &str, own: &str, files: &BTreeSet<String>) -> BTreeSet<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let file_or_mod = |name: &str| {
        if files.contains(name) {
            name.to_string()
        } else {
            "mod".to_string()
        }
    };
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(p) = rest.find("crate::cli::") {
        let after = &rest[p + "crate::cli::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            // The group's top-level items, up to its closing brace.
            let mut depth = 0;
            let mut item_start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && !c.is_whitespace() => {
                        item_start = false;
                        out.insert(file_or_mod(&ident(&group[i..])));
                    }
                    _ => {}
                }
            }
        } else {
            let name = ident(after);
            if !name.is_empty() {
                out.insert(file_or_mod(&name));
            }
        }
        rest = after;
    }
    let mut rest = code;
    while let Some(p) = rest.find("super::") {
        let name = ident(&rest[p + "super::".len()..]);
        if files.contains(&name) {
            out.insert(name);
        }
        rest = &rest[p + "super::".len()..];
    }
    if own == "mod" {
        for f in files {
            let needle = format!("{f}::");
            let mut from = 0;
            while let Some(p) = code[from..].find(&needle) {
                let at = from + p;
                let before = code[..at].chars().next_back();
                let bare =
                    !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':');
                if bare {
                    out.insert(f.clone());
                }
                from = at + needle.len();
            }
        }
    }
    out.remove(own);
    out
}

/// A cycle in `graph` (file -> files it names), as the files along it with the first
/// repeated at the end, if there is one; searched depth-first in name order.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn dfs(
        v: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        stack.push(v.to_string());
        for w in graph.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                0 => {
                    if let Some(c) = dfs(w, graph, state, stack) {
                        return Some(c);
                    }
                }
                1 => {
                    let from = stack.iter().position(|s| s == w).unwrap_or(0);
                    let mut cycle = stack[from..].to_vec();
                    cycle.push(w.clone());
                    return Some(cycle);
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in graph.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0
            && let Some(c) = dfs(v, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

/// The import graph of the files of `src/cli/`.
fn cli_graph() -> BTreeMap<String, BTreeSet<String>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let paths = rust_files(&dir);
    let stem = |p: &Path| {
        p.strip_prefix(&dir)
            .unwrap()
            .with_extension("")
            .to_string_lossy()
            .replace('\\', "/")
    };
    let files: BTreeSet<String> = paths.iter().map(|p| stem(p)).collect();
    paths
        .iter()
        .map(|p| {
            let own = stem(p);
            let text = std::fs::read_to_string(p).unwrap();
            let code: String = code_lines(&text).map(|(_, l)| format!("{l}\n")).collect();
            let names = cli_names(&code, &own, &files);
            (own, names)
        })
        .collect()
}

#[test]
fn the_cli_files_import_no_circle() {
    let graph = cli_graph();
    assert!(graph.len() >= 10 && graph.contains_key("mod"), "{graph:?}");
    // The loading module is a leaf below the commands.
    assert!(graph["run"].contains("load") && graph["sim"].contains("load"));
    if let Some(cycle) = find_cycle(&graph) {
        panic!(
            "the files of src/cli/ import each other in a circle: {}\n  move what they share into a file below them (as `load.rs` and `outcome.rs` are)",
            cycle.join(" -> ")
        );
    }
}

/// The module path of a file of `src/` (`check/resolve/nodes.rs` is `check::resolve::nodes`;
/// `mod.rs`, `lib.rs` and `main.rs` are their folder's module).
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let mut path: Vec<String> = file
        .strip_prefix(src)
        .unwrap()
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if path
        .last()
        .is_some_and(|l| ["mod", "lib", "main"].contains(&l.as_str()))
    {
        path.pop();
    }
    path
}

/// The absolute module paths that `code`, of the module `own`, names through `crate::`,
/// `super::` and `self::` paths; a `{..}` group names each of its top-level items.
fn named_paths(code: &str, own: &[String]) -> Vec<Vec<String>> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut i = 0;
    while i < code.len() {
        let rest = &code[i..];
        let start = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|k| rest.starts_with(k));
        let after_ident = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let after_colon = i > 0 && bytes[i - 1] == b':';
        let Some(start) = start.filter(|_| !after_ident && !after_colon) else {
            i += rest.chars().next().map_or(1, char::len_utf8);
            continue;
        };
        let mut path: Vec<String> = match start {
            "crate::" => Vec::new(),
            "self::" => own.to_vec(),
            _ => own[..own.len().saturating_sub(1)].to_vec(),
        };
        let mut j = i + start.len();
        while code[j..].starts_with("super::") {
            path.pop();
            j += "super::".len();
        }
        loop {
            if let Some(group) = code[j..].strip_prefix('{') {
                let (mut depth, mut item_start) = (0, true);
                for (k, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => break,
                        '}' => depth -= 1,
                        ',' if depth == 0 => item_start = true,
                        c if item_start && !c.is_whitespace() => {
                            item_start = false;
                            let mut p = path.clone();
                            p.push(ident(&group[k..]));
                            out.push(p);
                        }
                        _ => {}
                    }
                }
                break;
            }
            let name = ident(&code[j..]);
            if name.is_empty() {
                out.push(path);
                break;
            }
            j += name.len();
            path.push(name);
            if code[j..].starts_with("::") {
                j += 2;
            } else {
                out.push(path);
                break;
            }
        }
        i = j.max(i + 1);
    }
    out
}

/// For every folder under `root` (and `root` itself), the import graph of its files: the
/// folder's modules (`x.rs`, or `x/` with what is below it), with an edge `x -> y` when code
/// of `x` names a path through `y`. The folder's own file (`mod.rs`) is its facade (it
/// declares and re-exports its files, and they may name its items), so it is no vertex;
/// `src/cli/`'s stricter rule, with `mod.rs`, is `the_cli_files_import_no_circle`.
fn folder_graphs(root: &str) -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(root);
    let files: Vec<(Vec<String>, String)> = rust_files(&src)
        .into_iter()
        .map(|f| {
            let text = std::fs::read_to_string(&f).unwrap();
            let code: String = code_lines(&text).map(|(_, l)| format!("{l}\n")).collect();
            (module_path(&src, &f), code)
        })
        .collect();
    let modules: BTreeSet<&[String]> = files.iter().map(|(m, _)| m.as_slice()).collect();
    let mut graphs = BTreeMap::new();
    for folder in &modules {
        let n = folder.len();
        let children: BTreeSet<&str> = modules
            .iter()
            .filter(|m| m.len() > n && m[..n] == folder[..])
            .map(|m| m[n].as_str())
            .collect();
        if children.is_empty() {
            continue;
        }
        let mut graph: BTreeMap<String, BTreeSet<String>> = children
            .iter()
            .map(|c| (c.to_string(), BTreeSet::new()))
            .collect();
        for (own, code) in &files {
            if own.len() <= n || own[..n] != folder[..] {
                continue;
            }
            for named in named_paths(code, own) {
                if named.len() > n
                    && named[..n] == folder[..]
                    && named[n] != own[n]
                    && children.contains(named[n].as_str())
                {
                    graph.get_mut(&own[n]).unwrap().insert(named[n].clone());
                }
            }
        }
        let name = if n == 0 {
            root.to_string()
        } else {
            format!("{root}/{}", folder.join("/"))
        };
        graphs.insert(name, graph);
    }
    graphs
}

#[test]
fn no_folder_imports_a_circle() {
    // The crate and the simulator floor's crate (`crates/sim/`).
    let mut graphs = folder_graphs("src");
    graphs.extend(folder_graphs("crates/sim/src"));
    for folder in [
        "src",
        "src/check",
        "src/compile",
        "src/experiment",
        "crates/sim/src",
        "crates/sim/src/sim",
    ] {
        assert!(graphs.contains_key(folder), "{:?}", graphs.keys());
    }
    let mut circles = Vec::new();
    for (folder, graph) in &graphs {
        if let Some(cycle) = find_cycle(graph) {
            circles.push(format!("{folder}: {}", cycle.join(" -> ")));
        }
    }
    assert!(
        circles.is_empty(),
        "files that import each other in a circle (move what they share into a file below them):\n{}",
        circles.join("\n")
    );
}

#[test]
fn no_glob_import_of_super_outside_tests() {
    // `use super::*` hides what a file takes from its parent; test modules may use it.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    let files = [
        rust_files(&root.join("src")),
        rust_files(&root.join("crates")),
    ];
    for file in files.into_iter().flatten() {
        let text = std::fs::read_to_string(&file).unwrap();
        let mut in_tests = false;
        let mut previous = "";
        for (line, code) in code_lines(&text) {
            let t = code.trim();
            if t.starts_with("mod ") && previous.contains("cfg(test)") {
                in_tests = true;
            }
            if t.starts_with("use super::*") && !in_tests {
                found.push(format!(
                    "{}:{line}",
                    file.strip_prefix(root).unwrap().display()
                ));
            }
            previous = t;
        }
    }
    assert!(
        found.is_empty(),
        "`use super::*` outside a test module (name what the file uses):\n{}",
        found.join("\n")
    );
}

#[test]
fn only_the_loading_module_checks_or_parses_sources() {
    // `cli/load.rs` reads and parses every source once, into one source map; a command that
    // called the checker or the experiment parser itself would parse a file again.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let mut found = Vec::new();
    for file in rust_files(&dir) {
        if file.ends_with("load.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, code) in code_lines(&text) {
            for call in ["check::check(", "check::check_with(", "parse_experiment("] {
                if code.contains(call) {
                    found.push(format!("{}:{line}: {}", file.display(), code.trim()));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "load sources through cli/load.rs:\n{}",
        found.join("\n")
    );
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
                && let Some((name, tail)) = rest.split_once(", \"")
                && name
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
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
    for file in std::fs::read_dir(root.join("tests/it/snapshots")).unwrap() {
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
    // The cli rule sees files, groups and `mod.rs`'s items, and finds a circle.
    let files: BTreeSet<String> = ["lang", "load", "sim"].map(String::from).into();
    let names = |code: &str, own: &str| -> Vec<String> {
        cli_names(code, own, &files).into_iter().collect()
    };
    assert_eq!(
        names("use crate::cli::{load::{self, X}, Failure};", "lang"),
        ["load", "mod"]
    );
    assert_eq!(names("let m = crate::cli::sim::f();", "lang"), ["sim"]);
    assert_eq!(names("Command::Sim(a) => sim::run(a),", "mod"), ["sim"]);
    assert_eq!(
        names("use crate::cli::lang::x;", "lang"),
        Vec::<String>::new()
    );
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("lang", vec!["sim"]),
        ("sim", vec!["load"]),
        ("load", vec!["lang"]),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(find_cycle(&graph).unwrap(), ["lang", "sim", "load", "lang"]);
    let mut acyclic = graph.clone();
    acyclic.get_mut("load").unwrap().clear();
    assert_eq!(find_cycle(&acyclic), None);
    // The folder rule resolves `crate::`, `super::` and groups to absolute module paths.
    let own: Vec<String> = ["compile", "gate"].map(String::from).into();
    let paths = |code: &str| -> Vec<String> {
        named_paths(code, &own)
            .into_iter()
            .map(|p| p.join("::"))
            .collect()
    };
    assert_eq!(
        paths("use crate::compile::plan::{NodeId, ids::GateId};"),
        ["compile::plan::NodeId", "compile::plan::ids"]
    );
    assert_eq!(
        paths("use super::order::f; x::super::y"),
        ["compile::order::f"]
    );
    assert_eq!(
        paths("self::A; super::super::diag::B"),
        ["compile::gate::A", "diag::B"]
    );
}

#[test]
fn the_editor_grammar_highlights_every_node_keyword() {
    // The grammar reads a node statement's keyword as a word (`node_stmt`); the VS Code
    // grammar's declaration pattern, `\b(sensor|actuator|concept|...)\s+NAME`, must still
    // name each kind of the catalogue.
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("editors/vscode/syntaxes/fcm.tmLanguage.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let declaration = text
        .lines()
        .find(|l| l.contains("\\\\b(sensor|actuator|concept|"))
        .expect("the declaration pattern of fcm.tmLanguage.json");
    let group = declaration
        .split_once("\\\\b(")
        .and_then(|(_, rest)| rest.split_once(')'))
        .map(|(g, _)| g)
        .unwrap();
    let words: Vec<&str> = group.split('|').collect();
    for k in fcmsim::nodes::keywords() {
        assert!(
            words.contains(&k),
            "node keyword `{k}` is missing from the declaration pattern of {}",
            path.display()
        );
    }
}

#[test]
fn the_keywords_are_the_grammars_and_the_node_kinds() {
    // `syntax::KEYWORDS` is the grammar's `kw_*` rules (held by a unit test of the parser)
    // plus the node keywords, which the grammar reads as a word (`node_stmt`).
    let grammar =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("grammar/fcm.pest"))
            .unwrap();
    let mut words: Vec<String> = grammar
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("kw_"))
        .filter_map(|l| {
            l.split_once('"')
                .and_then(|(_, r)| r.split_once('"'))
                .map(|(w, _)| w.to_string())
        })
        .chain(fcmsim::nodes::keywords().map(String::from))
        .collect();
    words.sort();
    words.dedup();
    let mut listed: Vec<String> = fcmsim::syntax::KEYWORDS
        .iter()
        .map(|k| k.to_string())
        .collect();
    listed.sort();
    assert_eq!(
        words, listed,
        "syntax::KEYWORDS is the grammar's keywords and the node kinds'"
    );
}

/// The small node kinds of the list, `with_node_kinds!` in `src/nodes/mod.rs`: each line
/// `Variant => file: Node,` (attributes and comments between them skipped) between
/// `small: [` and the line `],`, as (variant, the file's path from the crate's root, the type
/// of its concept in the model). A `#[path = "..."]` before the file name moves its file.
fn small_kinds() -> Vec<(String, PathBuf, String)> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/nodes/mod.rs"))
            .unwrap();
    let list = text
        .split_once("small: [")
        .and_then(|(_, rest)| rest.split_once("\n            ],"))
        .map(|(list, _)| list)
        .expect("the small kinds of with_node_kinds! in src/nodes/mod.rs");
    list_lines(list, "src/nodes")
}

#[test]
fn the_small_kinds_dispatch_is_generated_from_the_list() {
    // A small kind is its file and its line of the list: the model's `SmallConcept`, the
    // plan's `SlotKind`, the lowering between them, the checker's binding and every
    // evaluator `match` over the small kinds are made from the list. So no file of `src/`
    // names a small kind's variant (`Kind::Latch`, `SmallConcept::Latch`, `SlotKind::Latch`)
    // but its own file, not even for `timer` (its phase outputs come from its `Phases`
    // argument) or `random` (its unit and range from its `Operand` arguments), except for
    // the model builder's constructors (`compile/builder.rs`, for tests and benches). Each
    // kind's file defines its concept, which implements `SmallNode`, and a slot that
    // implements `SmallSlot`.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let kinds = small_kinds();
    assert!(
        ["Timer", "Latch", "Counter"]
            .iter()
            .all(|k| kinds.iter().any(|(kind, _, _)| kind == k)),
        "the list was read: {kinds:?}"
    );
    let mut errors = Vec::new();
    for file in rust_files(&root.join("src")) {
        let name = file
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .to_string();
        if name == "src/compile/builder.rs" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (line, code) in code_lines(code) {
            for (kind, own, _) in &kinds {
                if root.join(own) == file {
                    continue;
                }
                if code.contains(&format!("Kind::{kind}"))
                    || code.contains(&format!("Concept::{kind}"))
                {
                    errors.push(format!("{name}:{line}: names the small kind `{kind}`"));
                }
            }
        }
    }
    for (_, file, node) in &kinds {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        for needle in [
            format!("pub struct {node}"),
            format!("impl SmallNode for {node}"),
            "impl SmallSlot for ".to_string(),
        ] {
            if !text.contains(&needle) {
                errors.push(format!("{} has no `{needle}`", file.display()));
            }
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// The knowledge runtimes of the list, `with_runtimes!` in `src/knowledge/mod.rs`: each line
/// `Variant => file: Runtime,` (attributes and comments skipped), as (variant, the file's
/// path from the crate's root, the runtime's type). A `#[path = "..."]` moves its file.
fn runtimes() -> Vec<(String, PathBuf, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("src/knowledge/mod.rs")).unwrap();
    let list = text
        .split_once("macro_rules! with_runtimes {")
        .and_then(|(_, rest)| rest.split_once("$callback! {"))
        .and_then(|(_, rest)| rest.split_once("\n        }"))
        .map(|(list, _)| list)
        .expect("the list of with_runtimes! in src/knowledge/mod.rs");
    list_lines(list, "src/knowledge")
}

/// The lines `Variant => file: Type,` of a list macro's body (attributes and comments
/// skipped), as (variant, the file's path from the crate's root, the type): the file is
/// `dir/file.rs`, or where a `#[path = "..."]` before the file name puts it (from `dir`).
fn list_lines(list: &str, dir: &str) -> Vec<(String, PathBuf, String)> {
    list.lines()
        .filter_map(|l| {
            let l = l.trim();
            if l.starts_with("//") || l.starts_with('#') {
                return None;
            }
            let (kind, rest) = l.split_once("=>")?;
            let (file, ty) = match rest.trim().strip_prefix("#[path = \"") {
                Some(moved) => {
                    let (path, rest) = moved.split_once("\"]")?;
                    let (_, ty) = rest.split_once(':')?;
                    (Path::new(dir).join(path), ty)
                }
                None => {
                    let (file, ty) = rest.split_once(':')?;
                    (PathBuf::from(format!("{dir}/{}.rs", file.trim())), ty)
                }
            };
            Some((
                kind.trim().to_string(),
                file,
                ty.trim().trim_end_matches(',').to_string(),
            ))
        })
        .collect()
}

#[test]
fn the_knowledge_runtimes_dispatch_is_generated_from_their_list() {
    // A knowledge kind's runtime is its file and its line of `with_runtimes!`: the evaluator's
    // buffers and arms for it (`compile/eval.rs`) and the trial's binding and frame reads
    // (`experiment/trial.rs`) are made from the list, so neither names a knowledge kind's
    // variant or runtime; each runtime's file implements `SwarmRuntime` for its type.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let runtimes = runtimes();
    assert!(
        ["Hmm", "Landmarks"]
            .iter()
            .all(|k| runtimes.iter().any(|(kind, _, _)| kind == k)),
        "the list was read: {runtimes:?}"
    );
    let mut errors = Vec::new();
    for name in ["src/compile/eval.rs", "src/experiment/trial.rs"] {
        let text = std::fs::read_to_string(root.join(name)).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (line, code) in code_lines(code) {
            for (kind, _, rt) in &runtimes {
                if code.contains(&format!("Kind::{kind}")) || code.contains(rt.as_str()) {
                    errors.push(format!("{name}:{line}: names the knowledge kind `{kind}`"));
                }
            }
        }
    }
    for (_, file, rt) in &runtimes {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let needle = format!("impl SwarmRuntime for {rt}");
        if !text.contains(&needle) {
            errors.push(format!("{} has no `{needle}`", file.display()));
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}
