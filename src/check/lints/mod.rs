//! The lint registry: every diagnostic code `check` can emit, with its documentation.
//!
//! Each lint is declared once with `declare_lint!`; its doc comment (`What it does / Why is
//! this bad? / Example`) is captured as text, so `fcmsim lints` prints exactly what rustdoc
//! shows. The lints are grouped by the part of the language they look at.

use crate::diag::{Diagnostic, Severity, Span};

pub mod experiment;
pub mod graph;
pub mod knowledge;
pub mod names;
pub mod units;
pub mod world;

/// A diagnostic code with its default severity and documentation, as declared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lint {
    /// The stable code: `unknown-name`, `weight-range`, ...
    pub code: &'static str,
    /// The severity the lint reports at by default (a few lints escalate, see their docs).
    pub severity: Severity,
    /// The doc comment's lines, as rustdoc passes them (each with its leading space).
    pub raw_doc: &'static str,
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

/// Declares a lint: `declare_lint! { /// docs ... pub NAME, "code", Error }`.
macro_rules! declare_lint {
    ($(#[doc = $doc:literal])* $vis:vis $name:ident, $code:literal, $severity:ident) => {
        $(#[doc = $doc])*
        $vis static $name: $crate::check::lints::Lint = $crate::check::lints::Lint {
            code: $code,
            severity: $crate::diag::Severity::$severity,
            raw_doc: concat!($($doc, "\n"),*),
        };
    };
}
pub(crate) use declare_lint;

/// Every lint, in the order `fcmsim lints` prints them.
pub fn lint_docs() -> Vec<LintDoc> {
    let all: &[&Lint] = &[
        &names::SYNTAX_ERROR,
        &names::IMPORT_NOT_FOUND,
        &names::NOT_UTF8,
        &names::LIMIT_EXCEEDED,
        &names::IMPORT_CYCLE,
        &names::UNUSED_IMPORT,
        &names::UNKNOWN_NAME,
        &names::DUPLICATE_DEFINITION,
        &names::WRONG_KIND,
        &names::BAD_VALUE,
        &names::MISSING_ARGUMENT,
        &names::UNKNOWN_OVERRIDE,
        &units::UNIT_MISMATCH,
        &graph::WEIGHT_RANGE,
        &graph::UNREACHABLE_CONCEPT,
        &graph::UNDRIVEN_ACTUATOR,
        &graph::UNUSED_SENSOR,
        &graph::FEEDFORWARD_CYCLE,
        &graph::SAME_PRIORITY,
        &graph::SHADOWED_BEHAVIOUR,
        &graph::WHEEL_SPEED,
        &graph::EMPTY_SELECT,
        &knowledge::PROBABILITY_ROW_SUM,
        &knowledge::BAD_PROBABILITY,
        &knowledge::MATRIX_DIMENSION,
        &knowledge::UNKNOWN_OBSERVATION,
        &knowledge::BAD_TARGET,
        &knowledge::KNOWLEDGE_WORLD_MISMATCH,
        &world::OVERLAPPING_ROOMS,
        &world::GATEWAY_NOT_ADJACENT,
        &world::OBJECT_OUTSIDE_ROOM,
        &world::OVERCROWDED,
        &world::ARENA_TOO_LARGE,
        &world::TARGET_DOES_NOT_FIT,
        &world::START_BLOCKED,
        &world::UNREACHABLE_TARGET,
        &world::GATEWAY_BLOCKED,
        &world::DUPLICATE_GATEWAY,
        &experiment::EXPERIMENT_SYNTAX,
        &experiment::EXPERIMENT_INVALID,
        &experiment::BAD_OVERRIDE,
        &experiment::PARAMETER_RANGE,
        &experiment::STOP_UNREACHABLE,
        &experiment::SELF_COMPARISON,
        &experiment::RESOURCE_LIMIT,
        &experiment::COMPILE_ERROR,
    ];
    all.iter()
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
