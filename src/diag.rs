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
///
/// NOTE: every file carries its line-start table, built once when it is added, as rustc's and
/// codespan's source maps do: every line and column (JSON, the renderer's excerpts) is a
/// binary search in it, so reporting N diagnostics costs O(N log lines), not O(N * file).
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub text: Arc<str>,
    lines: Arc<LineIndex>,
}

impl SourceFile {
    /// The file's line-start table.
    pub fn lines(&self) -> &LineIndex {
        &self.lines
    }
}

/// The byte offset of the start of every line of a text, and whether each line is ASCII.
///
/// A line ends at `\n`, `\r\n` or a lone `\r`: the grammar's `NEWLINE` and miette's
/// renderer count lines the same way, so line numbers agree everywhere.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LineIndex {
    starts: Vec<u32>,
    /// Per line: all of its bytes are ASCII (a column is then a byte difference).
    ascii: Vec<bool>,
}

impl LineIndex {
    pub fn new(text: &str) -> LineIndex {
        let bytes = text.as_bytes();
        let mut starts = vec![0u32];
        let mut ascii = Vec::new();
        let mut line_ascii = true;
        let mut i = 0;
        while i < bytes.len() {
            let b = bytes[i];
            let brk = match b {
                b'\n' => Some(i + 1),
                b'\r' if bytes.get(i + 1) == Some(&b'\n') => Some(i + 2),
                b'\r' => Some(i + 1),
                _ => {
                    line_ascii &= b.is_ascii();
                    None
                }
            };
            match brk {
                Some(next) => {
                    ascii.push(line_ascii);
                    line_ascii = true;
                    starts.push(next as u32);
                    i = next;
                }
                None => i += 1,
            }
        }
        ascii.push(line_ascii);
        LineIndex { starts, ascii }
    }
    /// Number of lines (a text without a line break has one).
    pub fn len(&self) -> usize {
        self.starts.len()
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    /// 0-based line of a byte offset (an offset at a line's start belongs to that line).
    pub fn line_of(&self, offset: usize) -> usize {
        let offset = offset.min(u32::MAX as usize) as u32;
        self.starts.partition_point(|&s| s <= offset) - 1
    }
    /// Byte offset where 0-based `line` starts (the text's length past the last line).
    pub fn start(&self, line: usize, text: &str) -> usize {
        self.starts.get(line).map_or(text.len(), |&s| s as usize)
    }
    /// Byte range of 0-based `line` without its line break.
    pub fn line_range(&self, line: usize, text: &str) -> (usize, usize) {
        let start = self.start(line, text);
        let mut end = self.start(line + 1, text);
        let bytes = text.as_bytes();
        if end > start && bytes.get(end - 1) == Some(&b'\n') {
            end -= 1;
        }
        if end > start && bytes.get(end - 1) == Some(&b'\r') {
            end -= 1;
        }
        (start, end)
    }
    /// 1-based line and column (in characters) of a byte offset of `text` (the text this
    /// index was built from). Offsets past the end, or inside a character, are clamped.
    pub fn line_col(&self, text: &str, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self.line_of(offset);
        let start = self.start(line, text).min(offset);
        let col = if self.ascii.get(line).copied().unwrap_or(false) {
            offset - start
        } else {
            text[start..offset].chars().count()
        };
        (line + 1, col + 1)
    }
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
        let text: Arc<str> = text.into();
        self.files.push(SourceFile {
            name: name.into(),
            lines: Arc::new(LineIndex::new(&text)),
            text,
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
    /// 1-based line and column (in characters) of a byte offset (through the file's
    /// [`LineIndex`]: a binary search, plus a character count on non-ASCII lines).
    pub fn line_col(&self, file: FileId, offset: u32) -> (usize, usize) {
        let f = self.get(file);
        f.lines.line_col(&f.text, offset as usize)
    }
}

/// Largest source file (`.fcm`, `.world`, `.ron`) the language reads, in bytes. The shipped
/// files are below 20 KiB; the limit keeps every span offset far inside `u32` and a mistaken
/// path (a log, a binary) from being loaded whole.
pub const MAX_SOURCE_BYTES: usize = 4 * 1024 * 1024;

/// Why the bytes of a file are not a source text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SourceError {
    /// Not UTF-8: `valid` is the text before the first bad byte, at byte `offset`.
    NotUtf8 {
        valid: String,
        offset: usize,
        byte: u8,
    },
    /// Longer than [`MAX_SOURCE_BYTES`] (`len` is at least the bytes read).
    TooLarge { len: usize },
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SourceError::NotUtf8 {
                valid,
                offset,
                byte,
            } => {
                let (line, col) = LineIndex::new(valid).line_col(valid, valid.len());
                write!(
                    f,
                    "not UTF-8 text: byte 0x{byte:02x} at byte offset {offset} (line {line}, column {col})"
                )
            }
            SourceError::TooLarge { len } => write!(
                f,
                "larger than the {} MiB a source file may have ({len} bytes or more)",
                MAX_SOURCE_BYTES >> 20
            ),
        }
    }
}

impl std::error::Error for SourceError {}

/// The text of a source file from its bytes (at most [`MAX_SOURCE_BYTES`] + 1 of them need
/// be read): UTF-8 and within the size limit, or why not.
pub fn decode_source(bytes: Vec<u8>) -> Result<String, SourceError> {
    if bytes.len() > MAX_SOURCE_BYTES {
        return Err(SourceError::TooLarge { len: bytes.len() });
    }
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.into_bytes();
        let byte = bytes[offset];
        let valid = String::from_utf8(bytes[..offset].to_vec()).unwrap_or_default();
        SourceError::NotUtf8 {
            valid,
            offset,
            byte,
        }
    })
}

/// The [`SourceError`] an I/O error carries, if a reader built it from one.
pub fn source_error(e: &std::io::Error) -> Option<&SourceError> {
    e.get_ref()
        .and_then(|inner| inner.downcast_ref::<SourceError>())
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

/// Longest source line (in bytes) drawn in full under a diagnostic. A label on a longer line,
/// or next to one, is drawn on an excerpt of its line: a window around the primary span with
/// `…` at the cut ends, the span itself cut to [`MAX_LABEL_CHARS`]. (miette pads underlines
/// with `{:width$}`, whose width is a `u16`: a label past column 65535 would panic there.)
pub const MAX_RENDERED_LINE: usize = 1024;
/// Longest primary span (in characters) drawn on an excerpt of a long line.
pub const MAX_LABEL_CHARS: usize = 200;
/// Characters of context kept on each side of the span on an excerpt of a long line.
const EXCERPT_CONTEXT: usize = 60;

/// A diagnostic bound to its source, in the shape miette wants. With `note`, it is the note
/// that shows the diagnostic's labels in another file: that headline, without code or help.
struct Report<'a> {
    diag: &'a Diagnostic,
    note: Option<&'a str>,
    source: Excerpt<'a>,
    labels: Vec<miette::LabeledSpan>,
}

impl Report<'_> {
    fn message(&self) -> &str {
        self.note.unwrap_or(&self.diag.message)
    }
}

/// The text miette reads: a file (or an excerpt of one of its lines), answering every
/// `read_span` from the line index. Each request is handed to miette's own reader on a slice
/// of a few lines around the span, and the answer shifted back: the same contents as miette
/// reading the whole file, without rescanning the file from byte 0 per diagnostic.
struct Excerpt<'a> {
    name: &'a str,
    text: &'a str,
    lines: &'a LineIndex,
    /// The real 0-based line of `text`'s first line, and the real column (in characters)
    /// that the first line's first character stands for (0 unless `text` is an excerpt).
    line_base: usize,
    col_base: usize,
}

impl miette::SourceCode for Excerpt<'_> {
    fn read_span<'b>(
        &'b self,
        span: &miette::SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'b> + 'b>, miette::MietteError> {
        let start = span.offset();
        let end = start
            .checked_add(span.len())
            .filter(|&e| e <= self.text.len())
            .ok_or(miette::MietteError::OutOfBounds)?;
        let first = self.lines.line_of(start).saturating_sub(before);
        let last = self
            .lines
            .line_of(end)
            .saturating_add(after)
            .saturating_add(3);
        let lo = self.lines.start(first, self.text);
        let hi = self.lines.start(last, self.text);
        let slice = &self.text.as_bytes()[lo..hi];
        let local = miette::SourceSpan::new((start - lo).into(), span.len());
        let c = <[u8] as miette::SourceCode>::read_span(slice, &local, before, after)?;
        let line = first + c.line();
        // NOTE: miette counts a column in bytes; ours are characters, as in the JSON form.
        let column = if before == 0 {
            let (_, col) = self.lines.line_col(self.text, start);
            col - 1 + if line == 0 { self.col_base } else { 0 }
        } else {
            c.column()
        };
        let offset = c.span().offset() + lo;
        let len = c.span().len();
        let data: &'b [u8] = &self.text.as_bytes()[offset..offset + len];
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.name.to_string(),
            data,
            (offset, len).into(),
            line + self.line_base,
            column,
            c.line_count() + first + self.line_base,
        )))
    }
}

impl fmt::Debug for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for Report<'_> {}

impl miette::Diagnostic for Report<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        match self.note {
            Some(_) => None,
            None => Some(Box::new(self.diag.code)),
        }
    }
    fn severity(&self) -> Option<miette::Severity> {
        Some(match (self.note, self.diag.severity) {
            (Some(_), _) => miette::Severity::Advice,
            (None, Severity::Error) => miette::Severity::Error,
            (None, Severity::Warning) => miette::Severity::Warning,
        })
    }
    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        match self.note {
            Some(_) => None,
            None => self
                .diag
                .help
                .as_ref()
                .map(|h| Box::new(h) as Box<dyn fmt::Display>),
        }
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.source)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().cloned()))
    }
}

fn labeled(message: &str, primary: bool, start: usize, len: usize) -> miette::LabeledSpan {
    let text = (!message.is_empty()).then(|| message.to_string());
    if primary {
        miette::LabeledSpan::new_primary_with_span(text, (start, len))
    } else {
        miette::LabeledSpan::new_with_span(text, (start, len))
    }
}

fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The byte offset `n` characters after (`forward`) or before `from`, within `[lo, hi]`.
fn chars_from(text: &str, from: usize, n: usize, forward: bool, lo: usize, hi: usize) -> usize {
    if forward {
        text[from..hi]
            .char_indices()
            .nth(n)
            .map_or(hi, |(i, _)| from + i)
    } else {
        text[lo..from]
            .char_indices()
            .rev()
            .nth(n.saturating_sub(1))
            .map_or(lo, |(i, _)| lo + i)
    }
}

/// Renders `diag` as miette draws it: the message, the file with line and column, the source
/// lines with labelled spans, and the help; then, for each other file that a secondary label
/// points into (an import, a first definition), a note with that file's labels, headed by the
/// first one's message. Never panics, whatever the spans and lines: a label on a line longer
/// than [`MAX_RENDERED_LINE`] is drawn on an excerpt of that line.
pub fn render(diag: &Diagnostic, sources: &SourceMap, options: RenderOptions) -> String {
    let theme = if options.color {
        miette::GraphicalTheme::unicode()
    } else {
        miette::GraphicalTheme::unicode_nocolor()
    };
    let handler = miette::GraphicalReportHandler::new_themed(theme).with_width(options.width);
    let home = file_id(diag);
    let in_file = |f: FileId| diag.secondary.iter().filter(move |l| l.span.file == f);
    let labels: Vec<&Label> = std::iter::once(&diag.primary)
        .chain(in_file(home))
        .collect();
    let mut out = render_labels(diag, None, &labels, sources, &handler);
    let mut others: Vec<FileId> = Vec::new();
    for l in &diag.secondary {
        if l.span.file != home && !others.contains(&l.span.file) {
            others.push(l.span.file);
        }
    }
    for f in others {
        let labels: Vec<&Label> = in_file(f).collect();
        let Some(note) = labels.first().map(|l| l.message.as_str()) else {
            continue;
        };
        out.push_str(&render_labels(diag, Some(note), &labels, sources, &handler));
    }
    out
}

/// One report of `diag`: `labels` (all in one file, the first drawn as primary) under the
/// diagnostic's message, or under `note` (see [`Report`]).
fn render_labels(
    diag: &Diagnostic,
    note: Option<&str>,
    labels: &[&Label],
    sources: &SourceMap,
    handler: &miette::GraphicalReportHandler,
) -> String {
    let Some(&first) = labels.first() else {
        return String::new();
    };
    let file = sources.get(first.span.file);
    let text: &str = &file.text;
    let lines = file.lines();
    let in_file = labels;
    // A note's headline is its first label's message: not drawn a second time.
    fn label_text<'l>(note: Option<&str>, l: &'l Label, i: usize) -> &'l str {
        if note.is_some() && i == 0 {
            ""
        } else {
            &l.message
        }
    }
    // A line is too long to draw if it, or a line next to it (drawn as context), is long.
    let too_long = |offset: usize| {
        let l = lines.line_of(offset);
        (l.saturating_sub(1)..=l + 1).any(|k| {
            k < lines.len() && {
                let (a, b) = lines.line_range(k, text);
                b - a > MAX_RENDERED_LINE
            }
        })
    };
    let long = in_file.iter().any(|l| {
        let (s, e) = (l.span.start as usize, l.span.end as usize);
        s <= text.len() && e <= text.len() && (too_long(s) || too_long(e))
    });
    let mut out = String::new();
    if !long {
        let labels = in_file
            .iter()
            .enumerate()
            .map(|(i, l)| {
                labeled(
                    label_text(note, l, i),
                    i == 0,
                    l.span.start as usize,
                    l.span.len(),
                )
            })
            .collect();
        let report = Report {
            diag,
            note,
            source: Excerpt {
                name: &file.name,
                text,
                lines,
                line_base: 0,
                col_base: 0,
            },
            labels,
        };
        // NOTE: writing into a String cannot fail; a formatting error here would be a miette bug.
        let _ = handler.render_report(&mut out, &report);
        return out;
    }
    // An excerpt of the primary span's line: the span (cut to MAX_LABEL_CHARS) with
    // EXCERPT_CONTEXT characters on each side; secondary labels inside the window are kept.
    let p = first.span;
    let ps = floor_boundary(text, p.start as usize);
    let line = lines.line_of(ps);
    let (ls, le) = lines.line_range(line, text);
    let ps = ps.clamp(ls, le);
    let pe = floor_boundary(text, (p.end as usize).clamp(ps, le));
    let pe = pe.min(chars_from(text, ps, MAX_LABEL_CHARS, true, ps, le));
    let a = chars_from(text, ps, EXCERPT_CONTEXT, false, ls, ps);
    let b = chars_from(text, pe, EXCERPT_CONTEXT, true, pe, le);
    let prefix = if a > ls { "…" } else { "" };
    let suffix = if b < le { "…" } else { "" };
    let excerpt = format!("{prefix}{}{suffix}", &text[a..b]);
    let shift = |i: usize| i - a + prefix.len();
    let mut labels = vec![labeled(
        label_text(note, first, 0),
        true,
        shift(ps),
        pe - ps,
    )];
    for l in in_file.iter().skip(1) {
        let (s, e) = (l.span.start as usize, l.span.end as usize);
        if s >= a && e <= b && text.is_char_boundary(s) && text.is_char_boundary(e) {
            labels.push(labeled(&l.message, false, shift(s), e - s));
        }
    }
    let excerpt_lines = LineIndex::new(&excerpt);
    let col_base = text[ls..a].chars().count() - prefix.chars().count();
    let report = Report {
        diag,
        note,
        source: Excerpt {
            name: &file.name,
            text: &excerpt,
            lines: &excerpt_lines,
            line_base: line,
            col_base,
        },
        labels,
    };
    let _ = handler.render_report(&mut out, &report);
    out
}

fn file_id(diag: &Diagnostic) -> FileId {
    diag.primary.span.file
}

/// Diagnostics drawn per file in human output; the rest of that file's are counted in one
/// line ([`more_line`]). JSON output lists every diagnostic.
pub const MAX_SHOWN_PER_FILE: usize = 100;

/// Which of `diags` human output draws: at most [`MAX_SHOWN_PER_FILE`] per file (of the
/// primary span), in order; and per file with more, how many errors and warnings were left out.
pub fn shown_per_file(diags: &[Diagnostic]) -> (Vec<bool>, Vec<(FileId, usize, usize)>) {
    let mut count: std::collections::BTreeMap<FileId, (usize, usize, usize)> =
        std::collections::BTreeMap::new();
    let shown = diags
        .iter()
        .map(|d| {
            let c = count.entry(d.primary.span.file).or_default();
            c.0 += 1;
            if c.0 <= MAX_SHOWN_PER_FILE {
                return true;
            }
            match d.severity {
                Severity::Error => c.1 += 1,
                Severity::Warning => c.2 += 1,
            }
            false
        })
        .collect();
    let hidden = count
        .into_iter()
        .filter(|(_, c)| c.1 + c.2 > 0)
        .map(|(f, c)| (f, c.1, c.2))
        .collect();
    (shown, hidden)
}

/// The line that stands for a file's diagnostics left out of human output.
pub fn more_line(sources: &SourceMap, file: FileId, errors: usize, warnings: usize) -> String {
    let plural = |n: usize, w: &str| format!("{n} more {w}{}", if n == 1 { "" } else { "s" });
    let what = match (errors, warnings) {
        (e, 0) => plural(e, "error"),
        (0, w) => plural(w, "warning"),
        (e, w) => format!("{} and {}", plural(e, "error"), plural(w, "warning")),
    };
    format!(
        "{}: and {what}, not shown (human output draws the first {MAX_SHOWN_PER_FILE} per file; `--format json` lists all)",
        sources.get(file).name
    )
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

    #[test]
    fn line_index_counts_every_line_break_and_characters() {
        let text = "ab\ncé\r\nd\re";
        let idx = LineIndex::new(text);
        assert_eq!(idx.len(), 4);
        assert_eq!(idx.line_col(text, 0), (1, 1));
        assert_eq!(idx.line_col(text, 3), (2, 1));
        // `é` is two bytes and one column.
        assert_eq!(idx.line_col(text, 6), (2, 3));
        assert_eq!(idx.line_col(text, 8), (3, 1));
        assert_eq!(idx.line_col(text, 10), (4, 1));
        // Past the end, and inside a character, are clamped.
        assert_eq!(idx.line_col(text, 99), (4, 2));
        assert_eq!(idx.line_col(text, 5), (2, 2));
        assert_eq!(idx.line_range(1, text), (3, 6));
        assert_eq!(LineIndex::new("").len(), 1);
    }

    #[test]
    fn a_label_past_column_65535_renders_on_an_excerpt() {
        let mut sources = SourceMap::new();
        let line = format!("{} ?", "a".repeat(70_000));
        let text = format!("graph g {{\n{line}\n}}\n");
        let file = sources.add("long.fcm", text.as_str());
        let at = 10 + 70_001;
        let diag = Diagnostic::error("syntax-error", Span::new(file, at, at + 1), "unexpected")
            .with_label("here")
            .with_secondary(Span::new(file, 10, 11), "far away");
        let out = render(&diag, &sources, RenderOptions::default());
        assert!(out.contains("long.fcm:2:70002"), "{out}");
        assert!(out.contains("…aaaa"), "{out}");
        assert!(out.contains("here"), "{out}");
        assert!(out.lines().all(|l| l.chars().count() < 200), "{out}");
    }

    #[test]
    fn labels_in_other_files_are_drawn_in_a_note_per_file() {
        let mut sources = SourceMap::new();
        let a = sources.add("a.fcm", "graph g {\n    x -> y : 1\n}\n");
        let b = sources.add("b.fcm", "import \"a.fcm\"\n\ngraph g {\n}\n");
        let c = sources.add("c.fcm", "\n\n\n\n\n// g\n");
        let diag = Diagnostic::error("duplicate-definition", Span::new(a, 6, 7), "defined twice")
            .with_label("second definition")
            .with_secondary(Span::new(b, 22, 23), "first definition")
            .with_secondary(Span::new(c, 8, 9), "mentioned here")
            .with_secondary(Span::new(b, 7, 14), "imported here")
            .with_help("rename one of them");
        let out = render(&diag, &sources, RenderOptions::default());
        // The diagnostic in its own file, then one note per other file, in label order.
        let (main, notes) = out.split_once("☞ first definition").unwrap_or_default();
        assert!(
            main.contains("a.fcm:1:7") && main.contains("second definition"),
            "{out}"
        );
        assert!(main.contains("help: rename one of them"), "{out}");
        assert!(!main.contains("b.fcm") && !main.contains("c.fcm"), "{out}");
        let (b_note, c_note) = notes.split_once("☞ mentioned here").unwrap_or_default();
        assert!(
            b_note.contains("b.fcm:3:7") && b_note.contains("imported here"),
            "{out}"
        );
        assert!(c_note.contains("c.fcm:6:4"), "{out}");
        // A note has no code and no help of its own.
        assert_eq!(out.matches("duplicate-definition").count(), 1, "{out}");
        assert_eq!(out.matches("help:").count(), 1, "{out}");
    }

    #[test]
    fn human_output_is_capped_per_file() {
        let mut sources = SourceMap::new();
        let a = sources.add("a.fcm", "x");
        let b = sources.add("b.fcm", "x");
        let mut diags: Vec<Diagnostic> = (0..MAX_SHOWN_PER_FILE + 3)
            .map(|_| Diagnostic::error("syntax-error", Span::new(a, 0, 1), "e"))
            .collect();
        diags.push(Diagnostic::warning(
            "unused-sensor",
            Span::new(a, 0, 1),
            "w",
        ));
        diags.push(Diagnostic::error("syntax-error", Span::new(b, 0, 1), "e"));
        let (shown, hidden) = shown_per_file(&diags);
        assert_eq!(shown.iter().filter(|&&s| s).count(), MAX_SHOWN_PER_FILE + 1);
        assert!(
            shown[MAX_SHOWN_PER_FILE + 4],
            "the other file's diagnostic is shown"
        );
        assert_eq!(hidden, vec![(a, 3, 1)]);
        assert_eq!(
            more_line(&sources, a, 3, 1),
            format!(
                "a.fcm: and 3 more errors and 1 more warning, not shown (human output draws the first {MAX_SHOWN_PER_FILE} per file; `--format json` lists all)"
            )
        );
    }

    #[test]
    fn sources_are_utf8_and_bounded() {
        assert_eq!(decode_source(b"ok".to_vec()), Ok("ok".to_string()));
        let e = decode_source(b"ab\ncaf\xe9".to_vec()).unwrap_err();
        assert_eq!(
            e,
            SourceError::NotUtf8 {
                valid: "ab\ncaf".into(),
                offset: 6,
                byte: 0xe9
            }
        );
        assert_eq!(
            e.to_string(),
            "not UTF-8 text: byte 0xe9 at byte offset 6 (line 2, column 4)"
        );
        let big = vec![b' '; MAX_SOURCE_BYTES + 1];
        assert!(matches!(
            decode_source(big),
            Err(SourceError::TooLarge { .. })
        ));
    }
}
