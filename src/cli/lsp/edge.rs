//! The server's edge: editor positions (lines and UTF-16 code units) to byte offsets and
//! back, `file:` URIs to paths and back, and fcmsim diagnostics to LSP diagnostics.
//!
//! NOTE: fcmsim counts columns in characters (`diag`), editors in UTF-16 code units; this
//! is the one place that converts, so a non-ASCII comment before a diagnostic moves its
//! column by the right amount (a tested case).

use std::path::{Path, PathBuf};
use std::str::FromStr;

use lsp_types::{self as lsp, Position, Range, Uri};

use crate::diag::{Diagnostic, LineIndex, Severity, SourceMap, Span};

/// Byte offset of `pos` in `text` (a position past the end of its line is the line's end; a
/// line past the end is the end of the text).
pub fn offset(text: &str, index: &LineIndex, pos: Position) -> usize {
    let line = pos.line as usize;
    if line >= index.len() {
        return text.len();
    }
    let (start, end) = index.line_range(line, text);
    let mut units = 0u32;
    for (i, c) in text[start..end].char_indices() {
        if units >= pos.character || c == '\n' || c == '\r' {
            return start + i;
        }
        units += c.len_utf16() as u32;
    }
    end
}

/// The editor position of byte `offset` of `text`.
pub fn position(text: &str, index: &LineIndex, offset: usize) -> Position {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let line = index.line_of(offset);
    let start = index.start(line, text).min(offset);
    let character = text[start..offset]
        .chars()
        .map(|c| c.len_utf16() as u32)
        .sum();
    Position {
        line: line as u32,
        character,
    }
}

/// The editor range of `span` in the session's `sources`.
pub fn range(sources: &SourceMap, span: Span) -> Range {
    let f = sources.get(span.file);
    let (text, index) = (&*f.text, f.lines());
    Range {
        start: position(text, index, span.start as usize),
        end: position(text, index, span.end as usize),
    }
}

/// The path of a `file:` URI (percent-decoded), or `None` for another scheme.
pub fn path_of(uri: &Uri) -> Option<PathBuf> {
    let s = uri.as_str();
    let rest = s.strip_prefix("file://")?;
    // `file:///home/x` (no host) or `file://localhost/home/x`.
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    let mut bytes = Vec::with_capacity(rest.len());
    let raw = rest.as_bytes();
    let mut i = 0;
    while i < raw.len() {
        let hex = raw
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        if raw[i] == b'%'
            && let Some(b) = hex
        {
            bytes.push(b);
            i += 3;
            continue;
        }
        bytes.push(raw[i]);
        i += 1;
    }
    let decoded = String::from_utf8(bytes).ok()?;
    // Windows: `file:///c:/x` -> `c:/x`.
    let decoded = match decoded.as_bytes() {
        [b'/', d, b':', ..] if d.is_ascii_alphabetic() => decoded[1..].to_string(),
        _ => decoded,
    };
    Some(PathBuf::from(decoded))
}

/// The `file:` URI of an absolute path.
pub fn uri_of(path: &Path) -> Uri {
    let text = path.to_string_lossy().replace('\\', "/");
    let mut out = String::from("file://");
    if !text.starts_with('/') {
        out.push('/');
    }
    for b in text.bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~:".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    Uri::from_str(&out).unwrap_or_else(|_| Uri::from_str("file:///").expect("a valid URI"))
}

/// An fcmsim diagnostic as the editor shows it: the help joins the message, each secondary
/// label is related information.
/// Paths in the texts are named relative to `root` (the workspace's), as `fcmsim check` run
/// there names them: `cannot read \`graphs/x.fcm\``, not the absolute path the editor's URI gave.
pub fn diagnostic(
    d: &Diagnostic,
    sources: &SourceMap,
    paths: &dyn Fn(Span) -> PathBuf,
    root: Option<&Path>,
) -> lsp::Diagnostic {
    let mut message = relative(&d.message, root);
    if !d.primary.message.is_empty() {
        message.push_str(&format!(" ({})", relative(&d.primary.message, root)));
    }
    if let Some(h) = &d.help {
        message.push_str(&format!("\nhelp: {}", relative(h, root)));
    }
    let related: Vec<lsp::DiagnosticRelatedInformation> = d
        .secondary
        .iter()
        .map(|l| lsp::DiagnosticRelatedInformation {
            location: lsp::Location {
                uri: uri_of(&paths(l.span)),
                range: range(sources, l.span),
            },
            message: relative(&l.message, root),
        })
        .collect();
    lsp::Diagnostic {
        range: range(sources, d.primary.span),
        severity: Some(match d.severity {
            Severity::Error => lsp::DiagnosticSeverity::ERROR,
            Severity::Warning => lsp::DiagnosticSeverity::WARNING,
        }),
        code: Some(lsp::NumberOrString::String(d.code.to_string())),
        source: Some("fcmsim".to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..Default::default()
    }
}

/// `text` with every path below `root` named relative to it (a path elsewhere stays as it
/// is): the root followed by `/`, where no other path character comes before it.
pub fn relative(text: &str, root: Option<&Path>) -> String {
    let Some(root) = root else {
        return text.to_string();
    };
    let mut prefix = crate::cli::file_io::display(root);
    if !prefix.ends_with('/') {
        prefix.push('/');
    }
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(&prefix) {
        let before = rest[..i].chars().last().or_else(|| out.chars().last());
        out.push_str(&rest[..i]);
        let inside = before.is_some_and(|c| c.is_alphanumeric() || "/._-~".contains(c));
        if inside {
            out.push_str(&prefix);
        }
        rest = &rest[i + prefix.len()..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_below_the_root_are_named_relative_to_it() {
        let root = Some(Path::new("/ws"));
        assert_eq!(
            relative("cannot read `/ws/graphs/x.fcm` (see /ws/a.fcm)", root),
            "cannot read `graphs/x.fcm` (see a.fcm)"
        );
        // Another folder whose path holds the root's stays as it is.
        assert_eq!(
            relative("/x/ws/a.fcm, /ws2/a.fcm", root),
            "/x/ws/a.fcm, /ws2/a.fcm"
        );
        assert_eq!(relative("/ws/a.fcm", None), "/ws/a.fcm");
    }

    #[test]
    fn columns_count_utf16_units() {
        // `é` is one UTF-16 unit and two bytes; `😀` two units and four bytes.
        let text = "# é😀\nab\n";
        let index = LineIndex::new(text);
        let after = text.find('\n').unwrap();
        assert_eq!(position(text, &index, after), Position::new(0, 5));
        assert_eq!(offset(text, &index, Position::new(0, 5)), after);
        assert_eq!(offset(text, &index, Position::new(0, 3)), "# é".len());
        assert_eq!(offset(text, &index, Position::new(1, 1)), after + 2);
        // Past the end of a line, or of the file, clamps.
        assert_eq!(offset(text, &index, Position::new(1, 99)), after + 3);
        assert_eq!(offset(text, &index, Position::new(9, 0)), text.len());
    }

    #[test]
    fn uris_round_trip() {
        let p = Path::new("/tmp/a b/ü.fcm");
        let u = uri_of(p);
        assert_eq!(u.as_str(), "file:///tmp/a%20b/%C3%BC.fcm");
        assert_eq!(path_of(&u).unwrap(), p);
        assert_eq!(
            path_of(&Uri::from_str("untitled:Untitled-1").unwrap()),
            None
        );
    }
}
