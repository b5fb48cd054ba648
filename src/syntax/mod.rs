//! Parsing: source text to an AST with spans (pest), and the canonical formatter.
//!
//! `parse(file, src)` turns one file into an [`ast::File`] or one `syntax-error`
//! [`Diagnostic`]; [`parse_tolerant`] parses what it can of a broken file (split at its
//! top-level items, `recover.rs`) with every syntax error, which is what the checker and the
//! language server use. Nothing here resolves names or checks units (that is `check`).

pub mod ast;
mod format;
mod parser;
mod recover;

pub use parser::MAX_NAME_CHARS;

/// Every keyword: the grammar's (`grammar/fcm.pest`'s `kw_*` rules) and the node kinds'
/// (`nodes::SIGNATURES`, which the grammar reads as a word), the top-level items' first
/// ([`ITEM_KEYWORDS`]): what an editor completes, and never a new name. A unit test holds it
/// to the grammar and the catalogue.
pub const KEYWORDS: &[&str] = &[
    "import",
    "const",
    "behaviour",
    "graph",
    "world",
    "layout",
    "knowledge",
    "for",
    "update",
    "in",
    "out",
    "sensor",
    "actuator",
    "concept",
    "timer",
    "random",
    "per",
    "tick",
    "latch",
    "counter",
    "bias",
    "use",
    "as",
    "select",
    "when",
    "not",
    "otherwise",
    "delayed",
    "arena",
    "x",
    "walls",
    "room",
    "at",
    "size",
    "gateway",
    "width",
    "floor",
    "box",
    "target",
    "radius",
    "colour",
    "start",
    "anywhere",
    "objects",
    "clearance",
    "landmarks",
    "of",
    "learning",
    "states",
    "initial",
    "transition",
    "emission",
    "learned",
];

/// The keywords that start a top-level item.
pub const ITEM_KEYWORDS: &[&str] = KEYWORDS.split_at(7).0;

use crate::diag::{Diagnostic, FileId};

/// Parses one source file into its syntax tree. Never panics; the first syntax error is
/// returned as a diagnostic with code `syntax-error`.
#[allow(clippy::result_large_err)] // one diagnostic per file, built once
pub fn parse(file: FileId, src: &str) -> Result<ast::File, Diagnostic> {
    parser::parse(file, src)
}

/// Parses one source file as far as it can: the items that parse, and one `syntax-error`
/// diagnostic per top-level item that does not (none when the file parses whole, in which
/// case the tree is [`parse`]'s). Never panics.
pub fn parse_tolerant(file: FileId, src: &str) -> (ast::File, Vec<Diagnostic>) {
    recover::parse(file, src)
}

/// Formats a syntax tree in the canonical layout (see `format.rs`). `src` is the text the
/// tree was parsed from. The output parses back to the same tree (modulo spans), and
/// formatting it again changes nothing.
pub fn format(file: &ast::File, src: &str) -> String {
    format::format(file, src)
}
