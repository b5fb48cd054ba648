//! Experiment files (`experiments/*.ron`): hover and completion of keys and variants from
//! the format's reference table (`experiment::schema::SECTIONS`, the table
//! `experiments/README.md` prints), and go to definition of the graphs, worlds, layouts and
//! knowledge tables a condition names.
//!
//! NOTE: these read the text around the cursor rather than a RON tree, so that they answer
//! in a file that does not parse, which is most of the time while one types.

use crate::check::Checked;
use crate::check::uses::DefKind;
use crate::diag::Span;
use crate::experiment::schema::{Part, SECTIONS};

use super::complete::{Completion, What};
use super::{Hover, is_name_char, word_at};

/// The file names in the experiment's `sources: [...]`, as written (relative to the
/// experiment file).
pub fn sources(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let Some(at) = find_key(text, "sources") else {
        return out;
    };
    let rest = &text[at..];
    let Some(open) = rest.find('[') else {
        return out;
    };
    let close = rest[open..].find(']').map_or(rest.len(), |c| open + c);
    let list = &rest[open + 1..close];
    let mut parts = list.split('"');
    parts.next();
    while let Some(s) = parts.next() {
        out.push(s.to_string());
        parts.next();
    }
    out
}

/// Where the value of the first `key:` of `text` starts (a key is a name followed by `:`,
/// outside comments and strings).
fn find_key(text: &str, key: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = text[from..].find(key) {
        let at = from + i;
        let end = at + key.len();
        let before = text[..at].chars().next_back();
        let after = text[end..].trim_start();
        let line = &text[text[..at].rfind('\n').map_or(0, |l| l + 1)..at];
        if !before.is_some_and(is_name_char)
            && after.starts_with(':')
            && !line.contains("//")
            && line.matches('"').count().is_multiple_of(2)
        {
            return Some(end + (text[end..].len() - after.len()) + 1);
        }
        from = end;
    }
    None
}

/// What the key or variant under `offset` means: each section that has a key of that name
/// (its type, unit, default and doc), or the variant's doc.
pub fn hover(text: &str, file: crate::diag::FileId, offset: usize) -> Option<Hover> {
    let (start, end, word) = word_at(text, offset)?;
    let is_key = text[end..].trim_start().starts_with(':');
    let mut parts = Vec::new();
    for s in SECTIONS {
        match s.part {
            Part::Keys(keys) if is_key => {
                for k in keys.iter().filter(|k| k.key == word) {
                    parts.push(format!(
                        "**{}** `{}`: {}\n\n{}; unit {}; default {}",
                        s.name, k.key, k.doc, k.ty, k.unit, k.default
                    ));
                }
            }
            Part::Variants(vs) if !is_key => {
                for v in vs.iter().filter(|v| variant_name(v.form) == word) {
                    parts.push(format!("**{}** `{}`: {}", s.name, v.form, v.doc));
                }
            }
            _ => {}
        }
    }
    (!parts.is_empty()).then(|| Hover {
        span: Span::new(file, start, end),
        markdown: parts.join("\n\n---\n\n"),
    })
}

/// `Aggregated(k)` -> `Aggregated`.
fn variant_name(form: &str) -> &str {
    let end = form.find(|c: char| !is_name_char(c)).unwrap_or(form.len());
    &form[..end]
}

/// Every key (inserted as `key: `) and variant of the format that starts with the name
/// being typed at `offset`.
pub fn completion(text: &str, offset: usize) -> Vec<Completion> {
    let offset = offset.min(text.len());
    if !text.is_char_boundary(offset) {
        return Vec::new();
    }
    let before = &text[..offset];
    let start = before
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_name_char(c))
        .last()
        .map_or(offset, |(i, _)| i);
    let prefix = &text[start..offset];
    let mut out: Vec<Completion> = Vec::new();
    for s in SECTIONS {
        match s.part {
            Part::Keys(keys) => {
                for k in keys {
                    out.push(Completion {
                        label: k.key.to_string(),
                        what: What::Keyword,
                        detail: format!("{} key: {}", s.name, k.ty),
                        doc: format!("{}\n\nunit {}; default {}", k.doc, k.unit, k.default),
                        insert: Some(format!("{}: ", k.key)),
                    });
                }
            }
            Part::Variants(vs) => {
                for v in vs {
                    out.push(Completion {
                        label: variant_name(v.form).to_string(),
                        what: What::Node,
                        detail: format!("{} variant: {}", s.name, v.form),
                        doc: v.doc.to_string(),
                        insert: None,
                    });
                }
            }
        }
    }
    out.retain(|c| c.label.starts_with(prefix));
    out.sort_by(|a, b| a.label.cmp(&b.label));
    out.dedup_by(|a, b| a.label == b.label);
    out
}

/// The kinds of item a string after `key` may name (`graph: "x"`, `Prior("x")`), or none
/// when the key names no item.
fn kinds_of(key: &str) -> &'static [DefKind] {
    match key {
        "graph" => &[DefKind::Graph],
        "world" => &[DefKind::World],
        "layout" => &[DefKind::Layout],
        "Prior" | "Learned" | "knowledge" => &[DefKind::Knowledge],
        _ => &[],
    }
}

/// The key (or variant) a string starting at byte `start` (after its opening quote)
/// belongs to: the last name before it.
fn key_before(text: &str, start: usize) -> &str {
    let before = text[..start.saturating_sub(1)].trim_end_matches([' ', ':', '(']);
    let key_start = before
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_name_char(c))
        .last()
        .map_or(before.len(), |(i, _)| i);
    &before[key_start..]
}

/// A name an experiment file gives to an item of its sources: a graph, world, layout or
/// knowledge table, as a quoted string after its key.
#[derive(Clone, Debug, PartialEq)]
pub struct Mention {
    /// Byte range of the name (inside the quotes).
    pub start: usize,
    pub end: usize,
    pub name: String,
    pub kinds: &'static [DefKind],
}

/// Every item an experiment file names (`graph: "semantic_search"`, `world:`, `layout:`,
/// `knowledge: Prior("one_to_one")`), outside comments, in order. Read from the text, so a
/// file that does not parse still has them.
pub fn mentions(text: &str) -> Vec<Mention> {
    let mut out = Vec::new();
    let mut in_string: Option<usize> = None;
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match (in_string, c) {
            (None, '/') if chars.peek().is_some_and(|&(_, n)| n == '/') => {
                // A comment: to the end of the line.
                for (_, n) in chars.by_ref() {
                    if n == '\n' {
                        break;
                    }
                }
            }
            (None, '"') => in_string = Some(i + 1),
            (Some(_), '\\') => {
                chars.next();
            }
            (Some(start), '"') => {
                in_string = None;
                let name = &text[start..i];
                let kinds = kinds_of(key_before(text, start));
                let is_name = !name.is_empty() && name.chars().all(is_name_char);
                if is_name && !kinds.is_empty() {
                    out.push(Mention {
                        start,
                        end: i,
                        name: name.to_string(),
                        kinds,
                    });
                }
            }
            _ => {}
        }
    }
    out
}

/// What is under `offset` in an experiment file: an item it names, or one of its
/// `sources` (the path as written, without quotes).
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    Item(Mention),
    Source(String),
}

/// The item name or source path under `offset`.
pub fn target_at(text: &str, offset: usize) -> Option<Target> {
    if let Some(m) = mentions(text)
        .into_iter()
        .find(|m| m.start <= offset && offset <= m.end)
    {
        return Some(Target::Item(m));
    }
    // A source path: a string inside `sources: [...]`.
    let at = find_key(text, "sources")?;
    let close = text[at..].find(']').map_or(text.len(), |c| at + c);
    if offset < at || offset > close {
        return None;
    }
    let open = text[..offset].rfind('"')?;
    let shut = offset + text[offset..].find('"')?;
    // An odd number of quotes from the list's start to the opening one: it opens a string.
    let quotes = text[at..open].matches('"').count();
    (open >= at && quotes.is_multiple_of(2) && shut <= close)
        .then(|| Target::Source(text[open + 1..shut].to_string()))
}

/// The definition of the graph, world, layout or knowledge table named by the string under
/// `offset` (`graph: "semantic_search"`, `knowledge: Prior("one_to_one")`), in `checked`,
/// the session of the experiment's sources.
pub fn definition(checked: &Checked, text: &str, offset: usize) -> Option<Span> {
    let Some(Target::Item(m)) = target_at(text, offset) else {
        return None;
    };
    checked
        .uses
        .defs
        .values()
        .find(|d| d.name == m.name && m.kinds.contains(&d.kind))
        .map(|d| d.span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_are_read_from_a_broken_file() {
        let t = "Experiment(\n  // sources: [\"no.fcm\"]\n  sources: [\"../graphs/a.fcm\", \"../worlds/w.world\"],\n  seed: ";
        assert_eq!(sources(t), ["../graphs/a.fcm", "../worlds/w.world"]);
    }

    #[test]
    fn mentions_and_sources_are_found_outside_comments() {
        let t = "Experiment(\n  // graph: \"commented\"\n  sources: [\"../graphs/a.fcm\", \"w.world\"],\n  defaults: (world: \"four\", layout: \"one\"),\n  conditions: [(name: \"prior\", graph: \"g\", knowledge: Prior(\"k\"))],\n  plots: [BoxPlot(title: \"graph\")],\n";
        let m: Vec<(&str, &[DefKind])> = mentions(t)
            .iter()
            .map(|m| (&t[m.start..m.end], m.kinds))
            .collect();
        assert_eq!(
            m,
            [
                ("four", &[DefKind::World][..]),
                ("one", &[DefKind::Layout][..]),
                ("g", &[DefKind::Graph][..]),
                ("k", &[DefKind::Knowledge][..]),
            ]
        );
        let at = t.find("w.world").unwrap() + 2;
        assert_eq!(target_at(t, at), Some(Target::Source("w.world".into())));
        let at = t.find("a.fcm").unwrap();
        assert_eq!(
            target_at(t, at),
            Some(Target::Source("../graphs/a.fcm".into()))
        );
        assert_eq!(target_at(t, t.find("prior").unwrap()), None);
    }

    #[test]
    fn keys_hover_with_their_doc() {
        let t = "Experiment(seed: 1)";
        let h = hover(t, crate::diag::FileId(0), 13).unwrap();
        assert!(h.markdown.contains("root seed"), "{}", h.markdown);
    }
}
