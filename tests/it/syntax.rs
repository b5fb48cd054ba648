//! Syntax tests: every fixture and shipped file round-trips through the formatter, the
//! formatter is idempotent, syntax errors render in words, and no input makes parse or format
//! panic.

use std::path::Path;

use fcmsim::diag::{FileId, RenderOptions, SourceMap, render};
use fcmsim::syntax::{self, ast};
use proptest::prelude::*;

#[track_caller]
fn parse_ok(name: &str, src: &str) -> ast::File {
    match syntax::parse(FileId(0), src) {
        Ok(f) => f,
        Err(d) => {
            let mut sources = SourceMap::new();
            sources.add(name, src);
            panic!(
                "{}",
                render(
                    &d,
                    &sources,
                    RenderOptions {
                        width: 80,
                        color: false
                    }
                )
            );
        }
    }
}

/// The tree's structure with every span erased, for comparing trees parsed from different
/// texts.
fn shape(file: &ast::File) -> String {
    let debug = format!("{file:?}");
    let mut out = String::with_capacity(debug.len());
    let mut rest = debug.as_str();
    while let Some(i) = rest.find("Span { file: ") {
        out.push_str(&rest[..i]);
        out.push_str("Span");
        let after = &rest[i..];
        let close = after.find('}').expect("span debug closes");
        rest = &after[close + 1..];
    }
    out.push_str(rest);
    out
}

/// Parse, format, parse again: same tree; format again: same text.
#[track_caller]
fn round_trip(name: &str, src: &str) -> String {
    let tree = parse_ok(name, src);
    let formatted = syntax::format(&tree, src);
    let reparsed = parse_ok(&format!("{name} (formatted)"), &formatted);
    assert_eq!(
        shape(&tree),
        shape(&reparsed),
        "{name}: the formatted text parses to a different tree:\n{formatted}"
    );
    let again = syntax::format(&reparsed, &formatted);
    assert_eq!(formatted, again, "{name}: formatting is not idempotent");
    formatted
}

#[test]
fn fixtures_round_trip_and_format() {
    insta::glob!("../fixtures/syntax", "*.fcm", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        let formatted = round_trip(&path.display().to_string(), &src);
        insta::assert_snapshot!(formatted);
    });
}

#[test]
fn shipped_graphs_round_trip() {
    insta::glob!("../../graphs", "*.fcm", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        round_trip(&path.display().to_string(), &src);
    });
}

#[test]
fn shipped_worlds_round_trip() {
    insta::glob!("../../worlds", "*.world", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        round_trip(&path.display().to_string(), &src);
    });
}

/// The shipped files are kept in canonical form: formatting them changes nothing.
#[test]
fn shipped_files_are_formatted() {
    for dir in ["graphs", "worlds"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        let mut entries: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for path in entries {
            let src = std::fs::read_to_string(&path).unwrap();
            let tree = parse_ok(&path.display().to_string(), &src);
            assert_eq!(
                syntax::format(&tree, &src),
                src,
                "{} is not in canonical form",
                path.display()
            );
        }
    }
}

#[test]
fn syntax_errors_render_in_words() {
    insta::glob!("../fixtures/syntax/errors", "*.fcm", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        let name = format!("errors/{}", path.file_name().unwrap().to_string_lossy());
        let mut sources = SourceMap::new();
        let id = sources.add(name, src.clone());
        let d = syntax::parse(id, &src).expect_err("an error fixture parsed");
        assert_eq!(d.code, "syntax-error");
        let text = render(
            &d,
            &sources,
            RenderOptions {
                width: 80,
                color: false,
            },
        );
        assert!(
            !text.contains("_stmt") && !text.contains("kw_") && !text.contains("Rule"),
            "a rule name leaked into the message:\n{text}"
        );
        insta::assert_snapshot!(text);
    });
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let src = format!(
        "graph g {{\n    behaviour b = {}walk{}\n}}\n",
        "(".repeat(10_000),
        ")".repeat(10_000)
    );
    let d = syntax::parse(FileId(0), &src).expect_err("deep nesting parsed");
    assert_eq!(d.code, "syntax-error");
    assert!(d.message.contains("nested"), "{}", d.message);
    // Nesting up to the limit is fine: parentheses, and selects inside selects.
    let src = format!(
        "graph g {{\n    behaviour b = {}walk + avoid{}\n}}\n",
        "(".repeat(47),
        ")".repeat(47)
    );
    round_trip("parentheses at the limit", &src);
    let src = format!(
        "graph g {{\n    behaviour b = {}walk otherwise{}\n}}\n",
        "select { ".repeat(47),
        " } otherwise".repeat(46) + " }"
    );
    round_trip("selects at the limit", &src);
}

#[test]
fn numbers_are_printed_as_written() {
    let src = "const a = 0.70\nconst b = 1e-3\nconst c = -0.50 m/s\nconst d = 1E+2 deg\n";
    assert_eq!(round_trip("numbers", src), src);
}

#[test]
fn empty_and_comment_only_files() {
    assert_eq!(round_trip("empty", ""), "");
    assert_eq!(round_trip("blank", "\n\n\n"), "");
    assert_eq!(round_trip("comments", "# a\n\n\n# b"), "# a\n\n# b\n");
}

#[test]
fn windows_line_endings_parse() {
    let src = "graph g {\r\n    a -> b : 1  # c\r\n}\r\n";
    assert_eq!(
        round_trip("crlf", src),
        "graph g {\n    a -> b : 1  # c\n}\n"
    );
}

fn shipped_sources() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["graphs", "worlds", "tests/fixtures/syntax"] {
        if let Ok(entries) = std::fs::read_dir(root.join(dir)) {
            let mut paths: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
            paths.sort();
            for p in paths {
                if p.is_file() {
                    out.push(std::fs::read_to_string(p).unwrap());
                }
            }
        }
    }
    out
}

/// Parse, and format whatever parses; neither may panic. What parses must round-trip.
fn never_panics(src: &str) {
    if let Ok(tree) = syntax::parse(FileId(0), src) {
        let formatted = syntax::format(&tree, src);
        let reparsed = syntax::parse(FileId(0), &formatted)
            .unwrap_or_else(|d| panic!("formatted output does not parse: {d:?}\n{formatted}"));
        assert_eq!(shape(&tree), shape(&reparsed), "{formatted}");
    }
}

proptest! {
    // 512 cases by default; `PROPTEST_CASES=20000 cargo test --test syntax` for a longer hunt.
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512)
    ))]

    #[test]
    fn arbitrary_strings_never_panic(src in "\\PC{0,200}") {
        never_panics(&src);
    }

    #[test]
    fn language_like_strings_never_panic(
        src in "([a-z_]{1,6}|[0-9.]{1,4}|->|<-|[ {}()\\[\\],:;=|+#.\"-]|\n| m/s| s){0,60}"
    ) {
        never_panics(&src);
    }

    #[test]
    fn mutated_shipped_files_never_panic(
        which in 0usize..64,
        edits in prop::collection::vec((0usize..100_000, any::<u8>(), 0u8..3), 1..8),
    ) {
        let sources = shipped_sources();
        prop_assume!(!sources.is_empty());
        let mut bytes = sources[which % sources.len()].clone().into_bytes();
        for (pos, byte, op) in edits {
            if bytes.is_empty() {
                bytes.push(byte);
                continue;
            }
            let pos = pos % bytes.len();
            match op {
                0 => bytes[pos] = byte,
                1 => bytes.insert(pos, byte),
                _ => { bytes.remove(pos); }
            }
        }
        let src = String::from_utf8_lossy(&bytes);
        never_panics(&src);
    }
}

/// Every complete example in grammar/README.md parses (the reference cannot drift from the
/// grammar). Fragments (the item overview, graph statement lists, error output) are skipped.
#[test]
fn readme_examples_parse() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("grammar/README.md"))
            .unwrap();
    let mut parsed = 0;
    for block in readme.split("```").skip(1).step_by(2) {
        let block = block.strip_prefix('\n').unwrap_or(block);
        let first = block.trim_start();
        let first_line = first.lines().next().unwrap_or("");
        let complete = ["world ", "layout ", "knowledge "]
            .iter()
            .any(|k| first.starts_with(k))
            && first_line.ends_with('{');
        if complete {
            round_trip("README example", block);
            parsed += 1;
        } else if first.starts_with("behaviour detailed_search") {
            round_trip("README example", &format!("graph g {{\n{block}}}\n"));
            parsed += 1;
        }
    }
    assert!(parsed >= 5, "only {parsed} README examples found");
}

#[test]
fn byte_order_mark_is_ignored() {
    assert_eq!(round_trip("bom", "\u{feff}const a = 1\n"), "const a = 1\n");
}

/// Keywords are reserved only where the grammar expects them.
#[test]
fn keywords_serve_as_names_elsewhere() {
    let src = "graph g {\n    concept target\n    random -> target : 1\n    in -> select : 0.5\n    use random_turn as random\n}\n";
    let tree = parse_ok("keywords", src);
    let ast::ItemKind::Graph(g) = &tree.items[0].kind else {
        panic!("not a graph")
    };
    assert!(matches!(g.body.stmts[1].kind, ast::GraphStmtKind::Edge(_)));
    assert!(matches!(g.body.stmts[2].kind, ast::GraphStmtKind::Edge(_)));
    assert_eq!(round_trip("keywords", src), src);
}

/// The tree of the all-constructs fixture has the expected shape: item names, comments where
/// they were written, tables with their labels and numbers as written.
#[test]
fn all_constructs_tree() {
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/syntax/all_constructs.fcm"),
    )
    .unwrap();
    let tree = parse_ok("all_constructs", &src);
    let names: Vec<&str> = tree
        .items
        .iter()
        .map(|i| i.kind.name().map_or("<import>", |n| n.name.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            "<import>",
            "turn_time",
            "tiny",
            "obstacle_avoidance",
            "pivot",
            "everything",
            "four_rooms",
            "one_to_one",
            "prior",
            "randomised",
            "learned"
        ]
    );
    assert_eq!(
        tree.items[0].trivia.leading[0].text,
        " Every construct of the language, once."
    );
    assert_eq!(
        tree.items[1].trivia.trailing.as_ref().unwrap().text,
        " trailing"
    );
    assert_eq!(tree.dangling[0].text, " the end");

    let ast::ItemKind::Graph(g) = &tree.items[5].kind else {
        panic!("item 5 is not a graph")
    };
    let ast::GraphStmtKind::Select(sel) = &g.body.stmts.last().unwrap().kind else {
        panic!("the graph does not end with a select")
    };
    assert_eq!(sel.entries.stmts.len(), 4);
    assert!(!sel.one_line);
    assert!(sel.entries.stmts[2].trivia.blank_before);
    assert!(matches!(
        sel.entries.stmts[2].kind.condition,
        ast::Condition::When { negated: true, .. }
    ));

    let ast::ItemKind::Knowledge(k) = &tree.items[8].kind else {
        panic!("item 8 is not knowledge")
    };
    assert_eq!(k.world.as_ref().unwrap().name, "four_rooms");
    let ast::KnowledgeStmtKind::Transition(t) = &k.body.stmts[2].kind else {
        panic!("third knowledge statement is not a transition")
    };
    let labels: Vec<&str> = t.columns.kind.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(labels, ["R1", "R2", "R3", "R4"]);
    assert_eq!(t.rows.len(), 2);
    let texts: Vec<&str> = t.rows[0]
        .kind
        .values
        .iter()
        .map(|q| q.text.as_str())
        .collect();
    assert_eq!(texts, ["0.70", "0.15", "0.01", "0.15"]);
    assert_eq!(t.rows[1].trivia.leading[0].text, " a comment inside");
    assert_eq!(
        t.rows[1].trivia.trailing.as_ref().unwrap().text,
        " trailing row"
    );
    assert_eq!(
        t.open_comment.as_ref().unwrap().text,
        " rows from, columns to"
    );
}

/// Spans point at the text they stand for.
#[test]
fn spans_cover_their_text() {
    let src = "graph g {\n    left_front -> right_wheel : -0.5 m/s delayed\n}\n";
    let tree = parse_ok("spans", src);
    let ast::ItemKind::Graph(g) = &tree.items[0].kind else {
        panic!("not a graph")
    };
    let text = |s: fcmsim::diag::Span| &src[s.start as usize..s.end as usize];
    let stmt = &g.body.stmts[0];
    assert_eq!(
        text(stmt.span),
        "left_front -> right_wheel : -0.5 m/s delayed"
    );
    let ast::GraphStmtKind::Edge(e) = &stmt.kind else {
        panic!("not an edge")
    };
    assert_eq!(text(e.from.span), "left_front");
    assert_eq!(text(e.to.segments[0].span), "right_wheel");
    assert_eq!(text(e.weight.span), "-0.5 m/s");
    let ast::ExprKind::Quantity(q) = &e.weight.kind else {
        panic!("not a quantity")
    };
    assert_eq!(q.value, -0.5);
    assert_eq!(q.unit, Some(ast::Unit::MPerS));
    assert!(e.delayed);
}

#[test]
fn arithmetic_parses_with_precedence_and_formats_as_written() {
    let src = "const a = (side-4 m)/2\nconst b = 1 m + 2 m * 3 - -c\nlayout l for w {\n    landmarks n/4 in (a, side - corner) size 1 m x 1 m  # kept\n    R1: 2*k O1, k-1 O2\n    R2: k random of O1\n}\n";
    let canonical = round_trip("arith.world", src);
    assert_eq!(
        canonical,
        "const a = (side - 4 m) / 2\nconst b = 1 m + 2 m * 3 - -c\n\nlayout l for w {\n    landmarks n / 4 in (a, side - corner) size 1 m x 1 m  # kept\n    R1: 2 * k O1, k - 1 O2\n    R2: k random of O1\n}\n"
    );
    let file = parse_ok("arith.world", &canonical);
    let ast::ItemKind::Const(b) = &file.items[1].kind else {
        panic!("not a constant")
    };
    // `1 m + 2 m * 3 - -c` is `(1 m + (2 m * 3)) - (-c)`.
    let ast::ExprKind::Binary { op, lhs, rhs } = &b.value.kind else {
        panic!("not arithmetic: {:?}", b.value)
    };
    assert_eq!(*op, ast::BinOp::Sub);
    assert!(matches!(rhs.kind, ast::ExprKind::Neg(_)));
    let ast::ExprKind::Binary {
        op, rhs: product, ..
    } = &lhs.kind
    else {
        panic!("not a sum")
    };
    assert_eq!(*op, ast::BinOp::Add);
    assert!(matches!(
        product.kind,
        ast::ExprKind::Binary {
            op: ast::BinOp::Mul,
            ..
        }
    ));
    assert_eq!(
        &canonical[b.value.span.start as usize..b.value.span.end as usize],
        "1 m + 2 m * 3 - -c"
    );
}
