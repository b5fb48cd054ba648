//! Syntax tests: parsing every construct, round trips through the formatter, error rendering.

use fcmsim::diag::FileId;
use fcmsim::syntax::{self, ast};

#[track_caller]
fn parse_ok(src: &str) -> ast::File {
    match syntax::parse(FileId(0), src) {
        Ok(f) => f,
        Err(d) => panic!("unexpected syntax error: {d:?}"),
    }
}

#[test]
fn parses_every_construct() {
    let src = include_str!("fixtures/syntax/all_constructs.fcm");
    let f = parse_ok(src);
    assert_eq!(f.items.len(), 11);
    println!("{f:#?}");
}

#[test]
fn errors_are_in_words() {
    use fcmsim::diag::{RenderOptions, SourceMap, render};
    for entry in std::fs::read_dir("tests/fixtures/syntax/errors").unwrap() {
        let path = entry.unwrap().path();
        let src = std::fs::read_to_string(&path).unwrap();
        let mut sources = SourceMap::new();
        let id = sources.add(path.display().to_string(), src.clone());
        let d = syntax::parse(id, &src).expect_err("error fixture parsed");
        assert_eq!(d.code, "syntax-error");
        let text = render(
            &d,
            &sources,
            RenderOptions {
                width: 80,
                color: false,
            },
        );
        assert!(!text.contains("_stmt") && !text.contains("kw_"), "{text}");
    }
}
