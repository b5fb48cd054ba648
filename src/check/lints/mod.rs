//! The lint registry: every diagnostic code `check` can emit, with its documentation.
//!
//! Each lint is declared once with `declare_lint!`; its doc comment (`What it does / Why is
//! this bad? / Example`) is captured as text, so `fcmsim lints` prints exactly what rustdoc
//! shows. The lints are grouped by the part of the language they look at.

use crate::diag::{Diagnostic, Severity, Span};

use graph::ModelFacts;

pub mod experiment;
pub mod graph;
pub mod knowledge;
pub mod names;
pub mod units;
pub mod world;

/// A lint that looks at a built graph model: it reads the facts every such lint shares and
/// pushes its diagnostics.
pub type ModelLint = fn(&ModelFacts<'_>, &mut Vec<Diagnostic>);

/// A diagnostic code with its default severity and documentation, as declared.
#[derive(Clone, Copy, Debug)]
pub struct Lint {
    /// The stable code: `unknown-name`, `weight-range`, ...
    pub code: &'static str,
    /// The severity the lint reports at by default (a few lints escalate, see their docs).
    pub severity: Severity,
    /// The doc comment's lines, as rustdoc passes them (each with its leading space).
    pub raw_doc: &'static str,
    /// The check of a lint that looks at the built model (`model = f` in its declaration),
    /// run by [`graph::lint_model`]; `None` for lints reported where their problem is found
    /// (the parser, the resolver, the world and experiment checks).
    pub model: Option<ModelLint>,
}

/// One entry of the `fcmsim lints` listing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LintDoc {
    pub code: &'static str,
    pub severity: Severity,
    /// The doc comment as markdown (`What it does / Why is this bad? / Example`).
    pub doc: String,
}

impl Lint {
    /// The documentation as markdown: the doc comment with the one space after `///` removed.
    pub fn doc(&self) -> String {
        let lines: Vec<&str> = self
            .raw_doc
            .lines()
            .map(|l| l.strip_prefix(' ').unwrap_or(l))
            .collect();
        lines.join("\n").trim().to_string()
    }

    /// A diagnostic of this lint at its default severity.
    pub fn at(&'static self, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(self.code, self.severity, span, message)
    }
    /// A diagnostic of this lint at an explicit severity.
    pub fn with_severity(
        &'static self,
        severity: Severity,
        span: Span,
        message: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic::new(self.code, severity, span, message)
    }
}

/// Declares a lint: `declare_lint! { /// docs ... pub NAME, "code", Error }`, or, for a lint
/// that looks at the built graph model, `pub NAME, "code", Warning, model = check_fn` with
/// `check_fn` (a [`ModelLint`]) written right below the declaration. Declaring a lint lists it
/// ([`ALL`]).
macro_rules! declare_lint {
    (@model) => { None };
    (@model $check:path) => { Some($check) };
    (
        $(#[doc = $doc:literal])*
        $vis:vis $name:ident, $code:literal, $severity:ident $(, model = $check:path)?
    ) => {
        $(#[doc = $doc])*
        $vis static $name: $crate::check::lints::Lint = $crate::check::lints::Lint {
            code: $code,
            severity: $crate::diag::Severity::$severity,
            raw_doc: concat!($($doc, "\n"),*),
            model: $crate::check::lints::declare_lint!(@model $($check)?),
        };
    };
}
pub(crate) use declare_lint;

/// Every lint, group by group (`names`, `units`, `graph`, `knowledge`, `world`, `experiment`)
/// and in declaration order: the build script collects every `declare_lint!` of those files
/// (`build.rs`, `lint_registry`), so declaring a lint is what lists it.
pub static ALL: &[&Lint] = include!(concat!(env!("OUT_DIR"), "/lint_registry.rs"));

/// Every lint, in the order `fcmsim lints` prints them.
pub fn lint_docs() -> Vec<LintDoc> {
    ALL.iter()
        .map(|l| LintDoc {
            code: l.code,
            severity: l.severity,
            doc: l.doc(),
        })
        .collect()
}

/// The documentation of one code, if it exists.
pub fn lint_doc(code: &str) -> Option<LintDoc> {
    lint_docs().into_iter().find(|l| l.code == code)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The registry is collected by `build.rs` from the text of the group files: every
    /// `declare_lint!` in `src/check/lints/` must be in it, whatever its layout, and every
    /// file of the folder must be a group the build script reads.
    #[test]
    fn the_registry_holds_every_declared_lint() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/check/lints");
        let mut declared = 0;
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&dir).expect("src/check/lints") {
            let path = entry.expect("a folder entry").path();
            let text = std::fs::read_to_string(&path).expect("a lint file");
            declared += text
                .lines()
                .filter(|l| l.trim_start().starts_with("declare_lint!"))
                .count();
            files.push(path.file_name().unwrap().to_string_lossy().into_owned());
        }
        assert_eq!(
            ALL.len(),
            declared,
            "build.rs missed a declare_lint! in {dir:?}"
        );
        files.sort_unstable();
        let groups = [
            "experiment.rs",
            "graph.rs",
            "knowledge.rs",
            "mod.rs",
            "names.rs",
            "units.rs",
            "world.rs",
        ];
        assert_eq!(
            files, groups,
            "a lint file that build.rs's LINT_GROUPS does not read"
        );
    }

    #[test]
    fn every_lint_has_a_unique_code_and_three_doc_sections() {
        let docs = lint_docs();
        let mut codes: Vec<_> = docs.iter().map(|d| d.code).collect();
        codes.sort_unstable();
        codes.dedup();
        assert_eq!(codes.len(), docs.len(), "duplicate lint code");
        for d in &docs {
            for section in ["What it does", "Why is this bad?", "Example"] {
                assert!(d.doc.contains(section), "{} lacks `{section}`", d.code);
            }
            assert!(d.doc.starts_with("## What it does"), "{}", d.doc);
        }
    }
}
