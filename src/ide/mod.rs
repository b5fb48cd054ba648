//! Editor features over one check session, as pure functions of a [`Checked`] and byte
//! offsets: hover, go to definition, references, rename, outline, semantic tokens,
//! completion, code actions and formatting, for `.fcm`/`.world` files ([`complete`] has
//! completion and code actions, [`ron`] the features of experiment files).
//!
//! Everything a name means comes from the checker's table of definitions and uses
//! ([`crate::check::uses`]), built once by the resolver: nothing here resolves a name
//! again. Positions are byte offsets into a file of the session's source map; the language
//! server (`cli/lsp`) converts them to the editor's lines and UTF-16 columns at its edge.
//! Nothing here touches files.

pub mod complete;
pub mod ron;

use crate::check::Checked;
use crate::check::uses::{Def, DefKind};
use crate::diag::{FileId, Span};
use crate::nodes::device::{DEVICES, DeviceSpec};
use crate::syntax::ast;

/// Whether `c` may be part of a name.
pub fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The name (run of name characters) touching byte `offset` of `text`, with its range.
pub fn word_at(text: &str, offset: usize) -> Option<(usize, usize, &str)> {
    let offset = offset.min(text.len());
    if !text.is_char_boundary(offset) {
        return None;
    }
    let start = text[..offset]
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_name_char(c))
        .last()
        .map_or(offset, |(i, _)| i);
    let end = text[offset..]
        .char_indices()
        .find(|&(_, c)| !is_name_char(c))
        .map_or(text.len(), |(i, _)| offset + i);
    (start < end).then(|| (start, end, &text[start..end]))
}

fn point(file: FileId, offset: usize) -> Span {
    Span::new(file, offset, offset)
}

/// Where a definition is, as `file:line`.
fn location(checked: &Checked, span: Span) -> String {
    let (line, _) = checked.sources().line_col(span.file, span.start);
    format!("{}:{line}", checked.sources().get(span.file).name)
}

/// The comments written with the statement (or item) that defines `def`: those on the lines
/// just above it and the one at the end of its line.
pub fn doc_comments(checked: &Checked, def: Span) -> Vec<String> {
    fn in_block<K>(b: &ast::Block<K>, def: Span) -> Option<&ast::Trivia> {
        b.stmts
            .iter()
            .find(|s| s.span.start <= def.start && def.end <= s.span.end)
            .map(|s| &s.trivia)
    }
    let items = checked.program.items(def.file);
    let Some(item) = items
        .iter()
        .find(|i| i.span.start <= def.start && def.end <= i.span.end)
    else {
        return Vec::new();
    };
    let own = item.kind.name().is_some_and(|n| n.span == def);
    let trivia = if own {
        Some(&item.trivia)
    } else {
        match &item.kind {
            ast::ItemKind::Graph(g) => in_block(&g.body, def),
            ast::ItemKind::Behaviour(b) => in_block(&b.body, def),
            ast::ItemKind::World(w) => in_block(&w.body, def),
            ast::ItemKind::Layout(l) => in_block(&l.body, def),
            ast::ItemKind::Knowledge(k) => in_block(&k.body, def),
            _ => None,
        }
    };
    let Some(t) = trivia else {
        return Vec::new();
    };
    t.leading
        .iter()
        .chain(&t.trailing)
        .map(|c| c.text.trim().to_string())
        .collect()
}

/// A hover: the range it is about and its markdown.
#[derive(Clone, Debug, PartialEq)]
pub struct Hover {
    pub span: Span,
    pub markdown: String,
}

/// What is under byte `offset` of `file`: a name's kind and what the checker knows of it
/// (a concept's kind, unit, range and where its value comes from; a constant's value; a
/// room's corner and size; a knowledge table's shape) with its comments, or a device's or
/// node kind's catalogue entry.
pub fn hover(checked: &Checked, file: FileId, offset: usize) -> Option<Hover> {
    if let Some((span, def)) = checked.uses.at(point(file, offset)) {
        let mut md = format!("**{}** `{}`", def.kind.noun(), def.name);
        let detail = match def.kind {
            DefKind::Knowledge => knowledge_shape(checked, def.span).unwrap_or_default(),
            _ => def.detail.clone(),
        };
        if !detail.is_empty() {
            md.push_str("\n\n");
            md.push_str(&detail);
        }
        let docs = doc_comments(checked, def.span);
        if !docs.is_empty() {
            md.push_str("\n\n");
            md.push_str(&docs.join("\n"));
        }
        md.push_str(&format!("\n\n*defined at {}*", location(checked, def.span)));
        return Some(Hover { span, markdown: md });
    }
    let text = &checked.sources().get(file).text;
    let (start, end, word) = word_at(text, offset)?;
    let span = Span::new(file, start, end);
    if let Some(d) = DEVICES.iter().find(|d| d.name == word) {
        return Some(Hover {
            span,
            markdown: device_markdown(d),
        });
    }
    if let Some(sig) = crate::nodes::Kind::ALL
        .iter()
        .map(|k| k.signature())
        .find(|s| s.call == word)
    {
        let args: Vec<String> = sig
            .args
            .iter()
            .map(|a| format!("- `{}`: {}", a.name, a.doc))
            .collect();
        return Some(Hover {
            span,
            markdown: format!(
                "**node** `{} x = {}(...)`\n\n{}\n\n{}",
                sig.keyword,
                sig.call,
                sig.doc,
                args.join("\n")
            ),
        });
    }
    None
}

/// A device's catalogue entry.
pub fn device_markdown(d: &DeviceSpec) -> String {
    let unit = match d.unit.symbol() {
        "" => "dimensionless".to_string(),
        u => u.to_string(),
    };
    format!(
        "**device** `{}`\n\n{}\n\nunit {unit}; range [{}, {}]",
        d.name, d.doc, d.range.0, d.range.1
    )
}

/// A knowledge table's shape: its states and the size of its tables.
fn knowledge_shape(checked: &Checked, def: Span) -> Option<String> {
    let item = checked
        .program
        .items(def.file)
        .iter()
        .find_map(|i| match &i.kind {
            ast::ItemKind::Knowledge(k) if k.name.span == def => Some(k),
            _ => None,
        })?;
    let mut parts = Vec::new();
    if let Some(w) = &item.world {
        parts.push(format!("for world `{}`", w.name));
    }
    for st in &item.body.stmts {
        match &st.kind {
            ast::KnowledgeStmtKind::Learning(_) => parts.push("the learning model".to_string()),
            ast::KnowledgeStmtKind::States(s) => parts.push(format!(
                "{} states ({})",
                s.len(),
                s.iter()
                    .map(|i| i.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            ast::KnowledgeStmtKind::Transition(g) => parts.push(format!(
                "transition {} x {}",
                g.rows.len(),
                g.columns.kind.len()
            )),
            ast::KnowledgeStmtKind::Emission(ast::Emission::Grid(g)) => parts.push(format!(
                "emission {} x {}",
                g.rows.len(),
                g.columns.kind.len()
            )),
            ast::KnowledgeStmtKind::Emission(_) => parts.push("emission by rule".to_string()),
            _ => {}
        }
    }
    Some(format!("HMM knowledge table: {}", parts.join("; ")))
}

/// The definition of the name at `offset` (a use, or the definition itself).
pub fn definition(checked: &Checked, file: FileId, offset: usize) -> Option<Span> {
    checked.uses.at(point(file, offset)).map(|(_, d)| d.span)
}

/// Every use of the name at `offset`, across the session's files, in file and position
/// order, with its definition first when `declaration` is set.
pub fn references(checked: &Checked, file: FileId, offset: usize, declaration: bool) -> Vec<Span> {
    let Some((_, def)) = checked.uses.at(point(file, offset)) else {
        return Vec::new();
    };
    let mut out: Vec<Span> = checked.uses.uses_of(def.span).collect();
    out.sort();
    if declaration {
        out.insert(0, def.span);
    }
    out
}

pub use crate::syntax::KEYWORDS;

/// What `prepareRename` answers: the range of the name at `offset` that a rename would
/// change, or why it cannot be renamed.
pub fn prepare_rename(checked: &Checked, file: FileId, offset: usize) -> Result<Span, String> {
    match checked.uses.at(point(file, offset)) {
        Some((span, _)) => Ok(span),
        None => Err(
            "nothing to rename here: put the cursor on a name the checker resolves (a concept, constant, template, instance, parameter, port, graph, world, layout, knowledge table, room or object)"
                .to_string(),
        ),
    }
}

/// The top-level item of the session that contains `span`, by its span.
fn item_of(checked: &Checked, span: Span) -> Option<Span> {
    checked
        .program
        .items(span.file)
        .iter()
        .find(|i| i.span.start <= span.start && span.end <= i.span.end)
        .map(|i| i.span)
}

fn is_item_kind(k: DefKind) -> bool {
    matches!(
        k,
        DefKind::Constant
            | DefKind::Template
            | DefKind::Graph
            | DefKind::World
            | DefKind::Layout
            | DefKind::Knowledge
    )
}

/// Whether `def` is a top-level item (a constant may be local to a graph).
fn is_top_level(checked: &Checked, def: &Def) -> bool {
    is_item_kind(def.kind)
        && checked
            .program
            .items(def.span.file)
            .iter()
            .any(|i| i.kind.name().is_some_and(|n| n.span == def.span))
}

/// The edits that rename the name at `offset` to `new` in every file of the session:
/// `(range, new text)`, or why not: `new` is no name, a keyword, or the name of another
/// definition the renamed one would clash with (the same kind of top-level item anywhere in
/// the session, or any name of the same graph, template, world or layout).
pub fn rename(
    checked: &Checked,
    file: FileId,
    offset: usize,
    new: &str,
) -> Result<Vec<(Span, String)>, String> {
    let Some((_, def)) = checked.uses.at(point(file, offset)) else {
        return Err(prepare_rename(checked, file, offset).unwrap_err());
    };
    let valid = new
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && new.chars().all(is_name_char)
        && new.len() <= crate::syntax::MAX_NAME_CHARS;
    if !valid {
        return Err(format!(
            "`{new}` is not a name: a name is a letter or `_`, then letters, digits or `_`"
        ));
    }
    if KEYWORDS.contains(&new) {
        return Err(format!("`{new}` is a keyword of the language"));
    }
    if new == def.name {
        return Ok(Vec::new());
    }
    let top = is_top_level(checked, def);
    let container = item_of(checked, def.span);
    let clash = checked.uses.defs.values().find(|d| {
        d.name == new
            && if matches!(
                (def.kind, d.kind),
                (DefKind::Object, DefKind::Object | DefKind::Room)
                    | (DefKind::Room, DefKind::Object)
            ) {
                // An object's uses span every layout and knowledge table of its world, whose
                // grids name rooms and objects alike (conservative: any world's).
                true
            } else if top {
                d.kind == def.kind && is_top_level(checked, d)
            } else {
                item_of(checked, d.span) == container
            }
    });
    if let Some(c) = clash {
        return Err(format!(
            "cannot rename `{}` to `{new}`: {} `{new}` is already defined at {}",
            def.name,
            c.kind.noun(),
            location(checked, c.span)
        ));
    }
    let mut edits: Vec<(Span, String)> = std::iter::once(def.span)
        .chain(checked.uses.uses_of(def.span))
        .map(|s| (s, new.to_string()))
        .collect();
    edits.sort_by_key(|(s, _)| *s);
    edits.dedup();
    Ok(edits)
}

/// One entry of a file's outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbol {
    pub name: String,
    pub kind: DefKind,
    pub detail: String,
    /// The whole item or statement.
    pub span: Span,
    /// The name.
    pub name_span: Span,
    pub children: Vec<Symbol>,
}

/// The outline of `file`: its items, each with the names defined inside it (concepts,
/// constants, instances, behaviours, parameters, ports, rooms).
pub fn symbols(checked: &Checked, file: FileId) -> Vec<Symbol> {
    let mut out = Vec::new();
    for item in checked.program.items(file) {
        let Some(name) = item.kind.name() else {
            continue;
        };
        let Some(def) = checked.uses.defs.get(&name.span) else {
            continue;
        };
        let children = checked
            .uses
            .defs
            .values()
            .filter(|d| {
                d.span.file == file
                    && d.span != name.span
                    && d.kind != DefKind::Local
                    && item.span.start <= d.span.start
                    && d.span.end <= item.span.end
            })
            .map(|d| Symbol {
                name: d.name.clone(),
                kind: d.kind,
                detail: d.detail.clone(),
                span: statement_of(item, d.span),
                name_span: d.span,
                children: Vec::new(),
            })
            .collect();
        out.push(Symbol {
            name: name.name.clone(),
            kind: def.kind,
            detail: def.detail.clone(),
            span: item.span,
            name_span: name.span,
            children,
        });
    }
    out
}

/// The span of the statement of `item` that contains `span` (the name's own span when no
/// statement of the item's block does).
fn statement_of(item: &ast::Item, span: Span) -> Span {
    fn find<K>(b: &ast::Block<K>, span: Span) -> Option<Span> {
        b.stmts
            .iter()
            .find(|s| s.span.start <= span.start && span.end <= s.span.end)
            .map(|s| s.span)
    }
    match &item.kind {
        ast::ItemKind::Graph(g) => find(&g.body, span),
        ast::ItemKind::Behaviour(b) => find(&b.body, span),
        ast::ItemKind::World(w) => find(&w.body, span),
        ast::ItemKind::Layout(l) => find(&l.body, span),
        ast::ItemKind::Knowledge(k) => find(&k.body, span),
        _ => None,
    }
    .unwrap_or(span)
}

/// The semantic token types the server announces, in this order (indices of
/// [`Token::kind`]).
pub const TOKEN_TYPES: &[&str] = &[
    "variable",   // concept
    "parameter",  // parameter, port
    "macro",      // constant
    "class",      // template
    "namespace",  // graph, world, layout, knowledge table
    "property",   // instance, behaviour
    "enumMember", // room
    "type",       // object
];
/// The token modifiers, as bits of [`Token::modifiers`].
pub const TOKEN_MODIFIERS: &[&str] = &["declaration", "readonly"];

/// A classified name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Token {
    pub span: Span,
    /// Index into [`TOKEN_TYPES`].
    pub kind: u32,
    /// Bits of [`TOKEN_MODIFIERS`].
    pub modifiers: u32,
}

fn token_type(k: DefKind) -> Option<u32> {
    Some(match k {
        DefKind::Concept => 0,
        DefKind::Parameter | DefKind::Port => 1,
        DefKind::Constant => 2,
        DefKind::Template => 3,
        DefKind::Graph | DefKind::World | DefKind::Layout | DefKind::Knowledge => 4,
        DefKind::Instance | DefKind::Behaviour => 5,
        DefKind::Room => 6,
        DefKind::Object => 7,
        DefKind::Local => return None,
    })
}

/// Every name of `file` the checker resolved, classified by what it names (definitions
/// marked `declaration`, constants `readonly`), in position order, none overlapping.
pub fn semantic_tokens(checked: &Checked, file: FileId) -> Vec<Token> {
    let defs = checked.uses.defs.values().filter(|d| d.span.file == file);
    let mut out: Vec<Token> = defs
        .filter_map(|d| {
            let kind = token_type(d.kind)?;
            Some(Token {
                span: d.span,
                kind,
                modifiers: 1 | readonly(d.kind),
            })
        })
        .collect();
    for (u, d) in &checked.uses.uses {
        if u.file != file {
            continue;
        }
        let Some(def) = checked.uses.defs.get(d) else {
            continue;
        };
        if let Some(kind) = token_type(def.kind) {
            out.push(Token {
                span: *u,
                kind,
                modifiers: readonly(def.kind),
            });
        }
    }
    out.sort();
    // A token never overlaps the one before it (editors reject overlapping tokens).
    let mut end = 0;
    out.retain(|t| {
        let keep = t.span.start >= end && t.span.start < t.span.end;
        if keep {
            end = t.span.end;
        }
        keep
    });
    out
}

fn readonly(k: DefKind) -> u32 {
    if matches!(k, DefKind::Constant | DefKind::Parameter) {
        2
    } else {
        0
    }
}

/// The canonical layout of `text` (file `file` of no session), or `None` when it does not
/// parse: a broken file is never reformatted, so no text is lost.
pub fn format(text: &str) -> Option<String> {
    let tree = crate::syntax::parse(FileId(0), text).ok()?;
    Some(crate::syntax::format(&tree, text))
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use super::*;

    /// A check of one shipped file (and its imports), read from the repository.
    fn shipped(path: &str) -> (Checked, FileId) {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut read = |p: &Path| std::fs::read_to_string(root.join(p));
        let checked = crate::check::check(&[PathBuf::from(path)], &mut read);
        let id = checked.sources().find(path).expect("loaded");
        (checked, id)
    }

    /// The byte offsets of `word` as a whole name outside comments.
    fn words(text: &str, word: &str) -> Vec<usize> {
        let mut out = Vec::new();
        let mut at = 0;
        for line in text.split_inclusive('\n') {
            let code = line.split('#').next().unwrap_or("");
            let mut from = 0;
            while let Some(i) = code[from..].find(word) {
                let s = from + i;
                let e = s + word.len();
                let before = code[..s].chars().next_back().is_some_and(is_name_char);
                let after = code[e..].chars().next().is_some_and(is_name_char);
                if !before && !after {
                    out.push(at + s);
                }
                from = e;
            }
            at += line.len();
        }
        out
    }

    #[test]
    fn renaming_a_room_renames_every_use_in_its_world_layouts_and_tables() {
        let (checked, id) = shipped("worlds/four_rooms.world");
        let text = checked.sources().get(id).text.clone();
        let uses = words(&text, "R1");
        assert!(uses.len() >= 8, "{uses:?}");
        let edits = rename(&checked, id, uses[0], "Entrance").expect("renamed");
        let mut at: Vec<usize> = edits.iter().map(|(s, _)| s.start as usize).collect();
        at.sort();
        assert_eq!(at, uses);
        assert!(
            rename(&checked, id, uses[0], "R2")
                .unwrap_err()
                .contains("already defined")
        );
    }

    #[test]
    fn a_knowledge_table_hovers_with_its_shape() {
        let (checked, id) = shipped("worlds/four_rooms.world");
        let text = &checked.sources().get(id).text;
        let at = text.find("knowledge one_to_one").unwrap() + "knowledge ".len();
        let h = hover(&checked, id, at).expect("a hover");
        assert!(h.markdown.contains("transition 4 x 4"), "{}", h.markdown);
        assert!(
            h.markdown.contains("for world `four_rooms`"),
            "{}",
            h.markdown
        );
    }
}
