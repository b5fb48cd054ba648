//! The one binder (`check::resolve::bind`): every node kind's call checked against its
//! catalogue signature. One file with a mistake per line; the snapshot shows each gets its
//! own diagnostic (unknown argument names with did-you-mean, a missing required argument,
//! too many by position, an argument or phase given twice, unknown calls and words, bounds
//! and units), and that a misspelt name does not hide the other arguments' errors.

use std::path::Path;

use fcmsim::check;
use fcmsim::diag::{self, RenderOptions};

#[test]
fn binder_diagnostics() {
    let path = Path::new("tests/fixtures/binder/arguments.fcm");
    let mut read = |p: &Path| std::fs::read_to_string(p);
    let c = check::check(&[path.to_path_buf()], &mut read);
    let opts = RenderOptions {
        width: 100,
        color: false,
    };
    let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code).collect();
    // One per mistake, none for the correct lines.
    assert_eq!(codes.len(), 13, "{codes:?}");
    for code in [
        "unknown-name",
        "missing-argument",
        "bad-value",
        "duplicate-definition",
        "unit-mismatch",
    ] {
        assert!(codes.contains(&code), "no `{code}` in {codes:?}");
    }
    let text: Vec<String> = c
        .diagnostics
        .iter()
        .map(|d| diag::render(d, c.sources(), opts))
        .collect();
    insta::assert_snapshot!(text.join("\n"));
}

/// A node statement is `KIND NAME = CALL` for any word: the checker looks the kind up in the
/// catalogue (an unknown word gets a did-you-mean over the statement and node keywords) and
/// refuses the clauses its signature does not allow, still checking the node.
#[test]
fn node_statement_diagnostics() {
    let path = Path::new("tests/fixtures/binder/node_statements.fcm");
    let mut read = |p: &Path| std::fs::read_to_string(p);
    let c = check::check(&[path.to_path_buf()], &mut read);
    let opts = RenderOptions {
        width: 100,
        color: false,
    };
    let found: Vec<(&str, &str)> = c
        .diagnostics
        .iter()
        .filter(|d| d.severity == diag::Severity::Error)
        .map(|d| (d.code, d.message.as_str()))
        .collect();
    assert_eq!(
        found,
        [
            ("unknown-name", "`lach` is not a statement or a node kind"),
            ("wrong-kind", "a `latch` node has no draw period"),
            ("wrong-kind", "a `counter` node has no ports to bind"),
            (
                "unknown-name",
                "`frobnicate` is not a statement or a node kind"
            ),
        ],
        "{found:?}"
    );
    let text: Vec<String> = c
        .diagnostics
        .iter()
        .map(|d| diag::render(d, c.sources(), opts))
        .collect();
    insta::assert_snapshot!(text.join("\n"));
}
