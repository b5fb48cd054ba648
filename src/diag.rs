//! Diagnostics shared by every stage: source files, spans, severities, and their rendering
//! (miette, for people) and JSON form (for editors and CI).
//!
//! NOTE: stages build plain [`Diagnostic`] values; only rendering touches miette. Tests render
//! with the unicode, no-colour theme at a fixed width so snapshots are stable.

use std::fmt;
use std::sync::Arc;

/// Index of a file in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct FileId(pub u32);

/// A byte range in one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Span {
    pub file: FileId,
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        Span {
            file,
            start: start as u32,
            end: end as u32,
        }
    }
    /// The smallest span covering both (same file assumed).
    pub fn join(self, other: Span) -> Span {
        Span {
            file: self.file,
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
    pub fn len(&self) -> usize {
        (self.end - self.start) as usize
    }
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// One loaded source file. `name` is the path as the user gave it (relative paths stay
/// relative, so output does not depend on where the repository lives).
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub text: Arc<str>,
}

/// Every file loaded in one session, indexed by [`FileId`].
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl SourceMap {
    pub fn new() -> SourceMap {
        SourceMap::default()
    }
    /// Adds a file and returns its id.
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<Arc<str>>) -> FileId {
        self.files.push(SourceFile {
            name: name.into(),
            text: text.into(),
        });
        FileId(self.files.len() as u32 - 1)
    }
    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }
    pub fn files(&self) -> impl Iterator<Item = (FileId, &SourceFile)> {
        self.files
            .iter()
            .enumerate()
            .map(|(i, f)| (FileId(i as u32), f))
    }
    /// The id of the file with this name, if loaded.
    pub fn find(&self, name: &str) -> Option<FileId> {
        self.files
            .iter()
            .position(|f| f.name == name)
            .map(|i| FileId(i as u32))
    }
    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, file: FileId, offset: u32) -> (usize, usize) {
        let text = &self.get(file).text;
        let offset = (offset as usize).min(text.len());
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = text[line_start..offset].chars().count() + 1;
        (line, col)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    Warning,
    Error,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Warning => "warning",
            Severity::Error => "error",
        })
    }
}

/// A span with a short message, shown under the source line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

/// A finding about the sources.
///
/// Messages are short, lowercase, without a trailing period (ruff style). `code` is the
/// stable name of the lint or error (`unknown-name`, `syntax-error`, ...).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    /// The primary location, always in the file the diagnostic is about.
    pub primary: Label,
    pub secondary: Vec<Label>,
    /// How to fix it, when known.
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn error(code: &'static str, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(code, Severity::Error, span, message)
    }
    pub fn warning(code: &'static str, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(code, Severity::Warning, span, message)
    }
    pub fn new(
        code: &'static str,
        severity: Severity,
        span: Span,
        message: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic {
            code,
            severity,
            message: message.into(),
            primary: Label {
                span,
                message: String::new(),
            },
            secondary: Vec::new(),
            help: None,
        }
    }
    /// Sets the label text under the primary span.
    pub fn with_label(mut self, message: impl Into<String>) -> Diagnostic {
        self.primary.message = message.into();
        self
    }
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.secondary.push(Label {
            span,
            message: message.into(),
        });
        self
    }
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// How to draw diagnostics for people.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    pub width: usize,
    pub color: bool,
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            width: 100,
            color: false,
        }
    }
}

/// A diagnostic bound to its source, in the shape miette wants.
struct Report<'a> {
    diag: &'a Diagnostic,
    source: miette::NamedSource<Arc<str>>,
}

impl fmt::Debug for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for Report<'_> {}

impl miette::Diagnostic for Report<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(self.diag.code))
    }
    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diag.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }
    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.source)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let file = self.diag.primary.span.file;
        let label = |l: &Label, primary: bool| {
            let text = (!l.message.is_empty()).then(|| l.message.clone());
            let span = (l.span.start as usize, l.span.len());
            if primary {
                miette::LabeledSpan::new_primary_with_span(text, span)
            } else {
                miette::LabeledSpan::new_with_span(text, span)
            }
        };
        let primary = std::iter::once(label(&self.diag.primary, true));
        let secondary = self
            .diag
            .secondary
            .iter()
            .filter(move |l| l.span.file == file)
            .map(move |l| label(l, false));
        Some(Box::new(primary.chain(secondary)))
    }
}

/// Renders `diag` as miette draws it: the message, the file with line and column, the source
/// lines with labelled spans, and the help.
pub fn render(diag: &Diagnostic, sources: &SourceMap, options: RenderOptions) -> String {
    let file = sources.get(diag.primary.span.file);
    let report = Report {
        diag,
        source: miette::NamedSource::new(file.name.clone(), file.text.clone()),
    };
    let theme = if options.color {
        miette::GraphicalTheme::unicode()
    } else {
        miette::GraphicalTheme::unicode_nocolor()
    };
    let handler = miette::GraphicalReportHandler::new_themed(theme).with_width(options.width);
    let mut out = String::new();
    // NOTE: writing into a String cannot fail; a formatting error here would be a miette bug.
    let _ = handler.render_report(&mut out, &report);
    out
}

/// The JSON form of a diagnostic: `code`, `severity`, `message`, `file`, `line`, `column`
/// (1-based), `start`, `end` (byte offsets), `help` (string or null), `labels`.
pub fn to_json(diag: &Diagnostic, sources: &SourceMap) -> serde_json::Value {
    let span = diag.primary.span;
    let (line, column) = sources.line_col(span.file, span.start);
    let labels: Vec<serde_json::Value> = std::iter::once(&diag.primary)
        .chain(&diag.secondary)
        .map(|l| {
            let (line, column) = sources.line_col(l.span.file, l.span.start);
            serde_json::json!({
                "file": sources.get(l.span.file).name,
                "line": line,
                "column": column,
                "start": l.span.start,
                "end": l.span.end,
                "message": l.message,
            })
        })
        .collect();
    serde_json::json!({
        "code": diag.code,
        "severity": diag.severity.to_string(),
        "message": diag.message,
        "file": sources.get(span.file).name,
        "line": line,
        "column": column,
        "start": span.start,
        "end": span.end,
        "help": diag.help,
        "labels": labels,
    })
}

/// Did-you-mean, the crate's one: the candidate closest to `name`, if it is close enough to
/// be a plausible typo.
///
/// NOTE: Jaro-Winkler rewards shared prefixes, which fits identifiers like `left_front` /
/// `left_frnt`; a candidate must score at least 0.8, and ties keep the first (candidate
/// order, which callers keep stable), so suggestions are deterministic.
pub fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(&str, f64)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let score = strsim::jaro_winkler(name, c);
        if score >= 0.8 && best.is_none_or(|(_, s)| score > s) {
            best = Some((c, score));
        }
    }
    best.map(|(c, _)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_file_line_and_label() {
        let mut sources = SourceMap::new();
        let file = sources.add("graphs/x.fcm", "graph g {\n    a -> b : 2\n}\n");
        let diag = Diagnostic::warning(
            "weight-range",
            Span::new(file, 23, 24),
            "weight 2 is outside [-1, 1]",
        )
        .with_label("this weight")
        .with_help("scale the weights of this map into [-1, 1]");
        let text = render(&diag, &sources, RenderOptions::default());
        assert!(text.contains("graphs/x.fcm:2:14"), "{text}");
        assert!(text.contains("this weight"), "{text}");
        let json = to_json(&diag, &sources);
        assert_eq!(json["line"], 2);
        assert_eq!(json["column"], 14);
    }
}
