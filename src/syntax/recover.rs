//! Tolerant parsing: a file that does not parse whole is split at its top-level items and
//! each piece parsed on its own, so that one broken `graph {}` hides nothing else and every
//! broken item reports its syntax error.
//!
//! A piece starts at a line that begins, in its first column, with an item keyword
//! (`import`, `const`, `behaviour`, `graph`, `world`, `layout`, `knowledge`), together with
//! the comment lines just above it (its leading comments); the text before the first item
//! is a piece of its own. The formatter writes every item so, and statements inside blocks
//! are indented, so the split falls between items in any formatted file. A file that
//! parses whole is parsed once, exactly as [`super::parse`] does.

use super::ITEM_KEYWORDS;
use super::ast::File;
use super::parser;
use crate::diag::{Diagnostic, FileId, Span};

/// Parses `src` as far as it can: the tree of every item that parses (spans into `src`) and
/// one `syntax-error` diagnostic per piece that does not, in file order.
pub fn parse(file: FileId, src: &str) -> (File, Vec<Diagnostic>) {
    let whole = Span::new(file, 0, src.len());
    match parser::parse(file, src) {
        Ok(tree) => return (tree, Vec::new()),
        // Nesting beyond the limit is judged over the whole file; pieces would each pass.
        Err(d) if d.message.starts_with("brackets nested") => {
            return (empty(file, whole), vec![d]);
        }
        Err(_) => {}
    }
    let mut out = empty(file, whole);
    let mut errors = Vec::new();
    for (start, end) in pieces(src) {
        match parser::parse_at(file, &src[start..end], start) {
            Ok(tree) => {
                out.items.extend(tree.items);
                out.dangling = tree.dangling;
            }
            Err(d) => errors.push(d),
        }
    }
    if errors.is_empty() {
        // Every piece parses but the whole does not (a block item closed on the line of the
        // next one): the whole file's own error says what is wrong.
        if let Err(d) = parser::parse(file, src) {
            errors.push(d);
        }
    }
    (out, errors)
}

fn empty(file: FileId, span: Span) -> File {
    File {
        file,
        items: Vec::new(),
        dangling: Vec::new(),
        span,
    }
}

/// Whether a line starts a top-level item.
fn starts_item(line: &str) -> bool {
    ITEM_KEYWORDS.iter().any(|k| {
        line.strip_prefix(k)
            .is_some_and(|rest| !rest.starts_with(|c: char| c.is_ascii_alphanumeric() || c == '_'))
    })
}

/// The byte ranges of the pieces of `src`, in order, covering it whole.
fn pieces(src: &str) -> Vec<(usize, usize)> {
    let mut cuts = vec![0];
    // The start of the run of comment lines just above the current line, if any.
    let mut comments_from: Option<usize> = None;
    let mut at = 0;
    for line in src.split_inclusive('\n') {
        if starts_item(line) {
            let cut = comments_from.unwrap_or(at);
            if cut > *cuts.last().unwrap_or(&0) {
                cuts.push(cut);
            }
            comments_from = None;
        } else if line.trim_start().starts_with('#') {
            comments_from.get_or_insert(at);
        } else {
            comments_from = None;
        }
        at += line.len();
    }
    cuts.push(src.len());
    cuts.windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|(a, b)| a < b)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_broken_item_hides_nothing_else() {
        let src = "const a = 1\n\ngraph g {\n    sensor x = \n}\n\n# the world\nworld w {\n    arena 1 m x 1 m\n}\n\ngraph h {\n    concept c ->\n}\n";
        let (tree, errors) = parse(FileId(0), src);
        assert_eq!(errors.len(), 2, "{errors:?}");
        let names: Vec<String> = tree
            .items
            .iter()
            .map(|i| format!("{:?}", std::mem::discriminant(&i.kind)))
            .collect();
        assert_eq!(names.len(), 2, "const and world parse: {:?}", tree.items);
        // Spans point into the whole file.
        let world = &tree.items[1];
        assert_eq!(&src[world.span.start as usize..][..7], "world w");
        assert_eq!(world.trivia.leading[0].text.trim(), "the world");
        assert!(errors[0].primary.span.start as usize > src.find("graph g").unwrap());
        assert!(errors[1].primary.span.start as usize > src.find("graph h").unwrap());
    }

    #[test]
    fn a_file_that_parses_is_parsed_once_as_a_whole() {
        let src = "const a = 1\n";
        let (tree, errors) = parse(FileId(0), src);
        assert!(errors.is_empty());
        assert_eq!(Ok(tree), parser::parse(FileId(0), src));
    }

    #[test]
    fn pieces_cover_the_file() {
        let src = "# head\n\nimport \"a.fcm\"\n# doc\nconst b = 2\ngraph g {\n  const c = 1\n}\n";
        let p = pieces(src);
        assert_eq!(p.first().unwrap().0, 0);
        assert_eq!(p.last().unwrap().1, src.len());
        let texts: Vec<&str> = p.iter().map(|&(a, b)| &src[a..b]).collect();
        assert_eq!(
            texts,
            [
                "# head\n\n",
                "import \"a.fcm\"\n",
                "# doc\nconst b = 2\n",
                "graph g {\n  const c = 1\n}\n"
            ]
        );
    }
}
