//! Front-end cost: parse and check every shipped source file (`graphs/`, `worlds/`), and
//! resolve every graph, world and knowledge table in them. Goal: under 50 ms in all.
//!
//! Run with `cargo bench --bench check`. Files are read once, before timing; the loader hands
//! out the in-memory text, so the figure is the language front end, not the disk.
//!
//! `diagnostics_*`: check a generated graph with 1k..64k diagnostics (two `unknown-name` per
//! edge line), then render every diagnostic for people (miette) or as JSON. The time per
//! diagnostic must stay flat as the count grows (each line and column is a binary search in
//! the file's line table; before that table, 16k diagnostics took 19 s).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use divan::{Bencher, black_box};
use fcmsim::check;
use fcmsim::diag::{self, RenderOptions};

fn main() {
    divan::main();
}

fn shipped() -> BTreeMap<PathBuf, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = BTreeMap::new();
    for dir in ["graphs", "worlds"] {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .expect("shipped folder")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            let rel = PathBuf::from(dir).join(p.file_name().expect("file name"));
            files.insert(rel, std::fs::read_to_string(&p).expect("shipped file"));
        }
    }
    files
}

/// Checks `roots`, reading them and their imports from `files` rather than the disk.
fn check_in_memory(files: &BTreeMap<PathBuf, String>, roots: &[PathBuf]) -> check::Checked {
    let mut loader = |p: &Path| {
        files
            .get(&check::session::normalise(p))
            .cloned()
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "missing"))
    };
    check::check(roots, &mut loader)
}

/// Parse and check every shipped file (imports resolved through the in-memory loader).
#[divan::bench]
fn parse_and_check_all(bencher: Bencher) {
    let files = shipped();
    let roots: Vec<PathBuf> = files.keys().cloned().collect();
    bencher.bench_local(|| {
        let checked = check_in_memory(&files, black_box(&roots));
        assert!(!checked.has_errors());
        checked.diagnostics.len()
    });
}

/// The above, plus resolving every graph, world (with each layout) and knowledge table.
#[divan::bench]
fn check_and_resolve_everything(bencher: Bencher) {
    let files = shipped();
    let roots: Vec<PathBuf> = files.keys().cloned().collect();
    bencher.bench_local(|| {
        let checked = check_in_memory(&files, black_box(&roots));
        let none = check::Overrides::new();
        let mut n = 0;
        for g in checked.graphs() {
            n += checked
                .graph(g, &none)
                .map(|m| m.concepts.len())
                .unwrap_or(0);
        }
        for w in checked.worlds() {
            for l in checked.layouts(w) {
                n += checked
                    .world(w, Some(l), &none)
                    .map(|m| m.spec.placements.len())
                    .unwrap_or(0);
            }
        }
        for k in checked.knowledge_tables() {
            n += checked
                .knowledge(k, &none)
                .map(|k| k.states.len())
                .unwrap_or(0);
        }
        n
    });
}

/// Diagnostic counts of the linear-growth benchmarks.
const DIAGNOSTICS: &[usize] = &[1_000, 4_000, 16_000, 64_000];

/// A graph of `n / 2` edges between undeclared concepts: `n` `unknown-name` errors.
fn many_errors(n: usize) -> BTreeMap<PathBuf, String> {
    let mut text = String::from("graph g {\n");
    for i in 0..n / 2 {
        text.push_str(&format!("    a{i} -> b{i} : 1\n"));
    }
    text.push_str("}\n");
    BTreeMap::from([(PathBuf::from("graphs/many.fcm"), text)])
}

fn checked_with(n: usize) -> (BTreeMap<PathBuf, String>, Vec<PathBuf>) {
    let files = many_errors(n);
    let roots = files.keys().cloned().collect();
    (files, roots)
}

/// Check, then every diagnostic as JSON.
#[divan::bench(args = DIAGNOSTICS, sample_count = 5, sample_size = 1)]
fn diagnostics_json(bencher: Bencher, n: usize) {
    let (files, roots) = checked_with(n);
    bencher.bench_local(|| {
        let checked = check_in_memory(&files, black_box(&roots));
        assert_eq!(checked.diagnostics.len(), n);
        let mut bytes = 0;
        for d in &checked.diagnostics {
            bytes += diag::to_json(d, checked.sources()).to_string().len();
        }
        bytes
    });
}

/// Check, then every diagnostic drawn by miette (as `check` would without its per-file cap).
#[divan::bench(args = DIAGNOSTICS, sample_count = 5, sample_size = 1)]
fn diagnostics_human(bencher: Bencher, n: usize) {
    let (files, roots) = checked_with(n);
    bencher.bench_local(|| {
        let checked = check_in_memory(&files, black_box(&roots));
        assert_eq!(checked.diagnostics.len(), n);
        let mut bytes = 0;
        for d in &checked.diagnostics {
            bytes += diag::render(d, checked.sources(), RenderOptions::default()).len();
        }
        bytes
    });
}
