//! Completion and code actions for `.fcm`/`.world` files.

use crate::check::Checked;
use crate::check::uses::DefKind;
use crate::diag::{Diagnostic, FileId, Span};
use crate::nodes::device::DEVICES;
use crate::syntax::ast;

use super::{KEYWORDS, device_markdown, is_name_char};

/// What a completion offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum What {
    Keyword,
    Device,
    Node,
    /// A name the checker defined, of this kind.
    Name(DefKind),
    /// A template's parameter, as `name = `.
    Argument,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Completion {
    pub label: String,
    pub what: What,
    pub detail: String,
    /// Markdown.
    pub doc: String,
    /// The text to insert, when it is not the label.
    pub insert: Option<String>,
}

/// The template call the cursor is inside, as `use NAME(` up to an unclosed `(`: its name.
fn template_call(line: &str) -> Option<&str> {
    let open = line.rfind('(')?;
    if line[open..].contains(')') {
        return None;
    }
    let before = line[..open].trim_end();
    let name_start = before
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_name_char(c))
        .last()?
        .0;
    let head = before[..name_start].trim_end();
    (head.ends_with("use") || head.ends_with("=")).then_some(&before[name_start..])
}

/// Completions at byte `offset` of `file`, for the name being typed there (the run of name
/// characters before the cursor): the arguments of the template whose `use NAME(` the
/// cursor is in; else the keywords, devices, node kinds, and the templates, constants,
/// graphs, worlds, layouts and knowledge tables visible from the file, with the concepts,
/// instances, behaviours, parameters and ports of the item the cursor is in and the rooms
/// of the session's worlds.
pub fn completion(checked: &Checked, file: FileId, offset: usize) -> Vec<Completion> {
    let text = &checked.sources().get(file).text;
    let offset = offset.min(text.len());
    if !text.is_char_boundary(offset) {
        return Vec::new();
    }
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = &text[line_start..offset];
    if line.trim_start().starts_with('#') {
        return Vec::new();
    }
    let prefix_start = line
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_name_char(c))
        .last()
        .map_or(line.len(), |(i, _)| i);
    let prefix = &line[prefix_start..];
    let mut out = Vec::new();
    if let Some(name) = template_call(&line[..prefix_start]) {
        for f in checked.program.visible(file) {
            for item in checked.program.items(f) {
                if let ast::ItemKind::Behaviour(t) = &item.kind
                    && t.name.name == name
                {
                    for p in &t.params {
                        let detail = match &p.default {
                            Some(d) => format!("default {d}"),
                            None => "required".to_string(),
                        };
                        out.push(Completion {
                            label: p.name.name.clone(),
                            what: What::Argument,
                            detail,
                            doc: format!("parameter of template `{name}`"),
                            insert: Some(format!("{} = ", p.name.name)),
                        });
                    }
                }
            }
        }
        if !out.is_empty() {
            return filtered(out, prefix);
        }
    }
    for k in KEYWORDS {
        out.push(Completion {
            label: k.to_string(),
            what: What::Keyword,
            detail: "keyword".to_string(),
            doc: String::new(),
            insert: None,
        });
    }
    for d in DEVICES {
        out.push(Completion {
            label: d.name.to_string(),
            what: What::Device,
            detail: "device".to_string(),
            doc: device_markdown(d),
            insert: None,
        });
    }
    for k in crate::nodes::Kind::ALL {
        let sig = k.signature();
        out.push(Completion {
            label: sig.call.to_string(),
            what: What::Node,
            detail: format!("{} node", sig.keyword),
            doc: sig.doc.to_string(),
            insert: None,
        });
    }
    let visible = checked.program.visible(file);
    let here = checked
        .program
        .items(file)
        .iter()
        .find(|i| i.span.start as usize <= offset && offset <= i.span.end as usize)
        .map(|i| i.span);
    let top: Vec<Span> = visible
        .iter()
        .flat_map(|&f| checked.program.items(f))
        .filter_map(|i| i.kind.name().map(|n| n.span))
        .collect();
    for d in checked.uses.defs.values() {
        let inside =
            |s: Span| s.file == d.span.file && s.start <= d.span.start && d.span.end <= s.end;
        let offered = match d.kind {
            DefKind::Room | DefKind::Object => true,
            _ if top.contains(&d.span) => true,
            _ => here.is_some_and(inside),
        };
        if offered {
            out.push(Completion {
                label: d.name.clone(),
                what: What::Name(d.kind),
                detail: d.kind.noun().to_string(),
                doc: d.detail.clone(),
                insert: None,
            });
        }
    }
    filtered(out, prefix)
}

/// The completions that start with `prefix`, each label once, in a stable order.
fn filtered(mut all: Vec<Completion>, prefix: &str) -> Vec<Completion> {
    all.retain(|c| c.label.starts_with(prefix));
    all.sort_by(|a, b| (&a.label, a.what).cmp(&(&b.label, b.what)));
    all.dedup_by(|a, b| a.label == b.label);
    all
}

/// A fix for a diagnostic: a title and its edits.
#[derive(Clone, Debug, PartialEq)]
pub struct Fix {
    pub title: String,
    /// The diagnostic it fixes.
    pub code: &'static str,
    pub edits: Vec<(Span, String)>,
}

/// The fixes of the diagnostics given (those at the editor's cursor or selection), for every
/// lint whose fix is known: a did-you-mean (`help: did you mean `x`?`, from
/// `check::suggest::help_for`, the one place such help is written) replaces the name with
/// the suggestion; `unused-import` removes the import's line.
pub fn code_actions(checked: &Checked, diags: &[Diagnostic]) -> Vec<Fix> {
    let mut out = Vec::new();
    for d in diags {
        let span = d.primary.span;
        if let Some(help) = &d.help
            && let Some(rest) = help.strip_prefix("did you mean `")
            && let Some(name) = rest.strip_suffix("`?")
        {
            out.push(Fix {
                title: format!("Replace with `{name}`"),
                code: d.code,
                edits: vec![(span, name.to_string())],
            });
        }
        if d.code == "unused-import" {
            let text = &checked.sources().get(span.file).text;
            let start = text[..span.start as usize].rfind('\n').map_or(0, |i| i + 1);
            let end = text[span.end as usize..]
                .find('\n')
                .map_or(text.len(), |i| span.end as usize + i + 1);
            out.push(Fix {
                title: "Remove the unused import".to_string(),
                code: d.code,
                edits: vec![(Span::new(span.file, start, end), String::new())],
            });
        }
    }
    out
}
