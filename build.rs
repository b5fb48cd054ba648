//! Build script: writes the lint registry (every `declare_lint!` of `src/check/lints/`, see
//! [`lint_registry`]), and records the git commit fcmsim is built from (when built from a git
//! checkout), so that every `run.json` can say which code made it (`FCMSIM_COMMIT`, see
//! `src/experiment/provenance.rs`).

use std::path::PathBuf;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8(out.stdout).ok()?.trim().to_string())
}

/// The lint groups (files of `src/check/lints/`), in the order `fcmsim lints` prints them.
const LINT_GROUPS: [&str; 6] = [
    "names",
    "units",
    "graph",
    "knowledge",
    "world",
    "experiment",
];

/// Writes `$OUT_DIR/lint_registry.rs`: every lint declared with `declare_lint!` in the group
/// files, group by group and in file order, as one slice expression (`&[&names::SYNTAX_ERROR,
/// ...]`) that `src/check/lints/mod.rs` includes. A lint is declared once and is listed by
/// being declared: there is no list to keep by hand.
fn lint_registry() {
    let mut out = String::from("&[\n");
    for group in LINT_GROUPS {
        let path = format!("src/check/lints/{group}.rs");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut in_declaration = false;
        for line in text.lines() {
            let t = line.trim();
            if t == "declare_lint! {" {
                in_declaration = true;
            } else if in_declaration
                && let Some(rest) = t.strip_prefix("pub ")
                && let Some((name, _)) = rest.split_once(", \"")
            {
                out.push_str(&format!("    &{group}::{name},\n"));
                in_declaration = false;
            }
        }
    }
    out.push_str("]\n");
    let dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(dir.join("lint_registry.rs"), out).expect("OUT_DIR is writable");
}

fn main() {
    lint_registry();
    // NOTE: rerun when the checked-out commit or the index changes (a commit, a checkout, an
    // `git add`); edits of sources rebuild the crate anyway, and the dirty flag below is read
    // on each such build because `src` is watched too.
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=build.rs");
    let Some(commit) = git(&["rev-parse", "HEAD"]) else {
        // Not a git checkout (a crate download): the commit is unknown, and run.json says so.
        return;
    };
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        let dir = PathBuf::from(dir);
        println!("cargo:rerun-if-changed={}", dir.join("HEAD").display());
        println!("cargo:rerun-if-changed={}", dir.join("index").display());
    }
    if let Some(common) = git(&["rev-parse", "--git-common-dir"]) {
        let common = PathBuf::from(common);
        println!(
            "cargo:rerun-if-changed={}",
            common.join("packed-refs").display()
        );
        if let Some(head) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={}", common.join(head).display());
        }
    }
    // Uncommitted changes of tracked files make the commit an approximation: say so.
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=FCMSIM_COMMIT={commit}{suffix}");
}
