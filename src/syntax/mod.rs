//! Parsing: source text to an AST with spans (pest), and the canonical formatter.
//!
//! `parse(file, src)` turns one file into an [`ast::File`] or one `syntax-error`
//! [`Diagnostic`]; nothing here resolves names or checks units (that is `check`).

pub mod ast;
mod format;
mod parser;

use crate::diag::{Diagnostic, FileId};

/// Parses one source file into its syntax tree. Never panics; the first syntax error is
/// returned as a diagnostic with code `syntax-error`.
#[allow(clippy::result_large_err)] // one diagnostic per file, built once
pub fn parse(file: FileId, src: &str) -> Result<ast::File, Diagnostic> {
    parser::parse(file, src)
}

/// Formats a syntax tree in the canonical layout (see `format.rs`). `src` is the text the
/// tree was parsed from. The output parses back to the same tree (modulo spans), and
/// formatting it again changes nothing.
pub fn format(file: &ast::File, src: &str) -> String {
    format::format(file, src)
}
