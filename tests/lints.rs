//! Lint fixtures (one per code, snapshotted rendered and as JSON) and clean-model shapes.

use std::path::{Path, PathBuf};

use fcmsim::check::model::{BehaviourExpr, ConceptKind, Condition, GraphModel};
use fcmsim::check::{self, Checked, Overrides, Quantity};
use fcmsim::diag::{self, RenderOptions};

fn load(paths: &[&Path]) -> Checked {
    let roots: Vec<PathBuf> = paths.iter().map(|p| p.to_path_buf()).collect();
    let mut read = |p: &Path| std::fs::read_to_string(p);
    check::check(&roots, &mut read)
}

fn rendered(c: &Checked) -> String {
    let opts = RenderOptions {
        width: 80,
        color: false,
    };
    c.diagnostics
        .iter()
        .map(|d| diag::render(d, c.sources(), opts))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Fixture paths relative to the crate root, so rendered file names are stable.
fn fixture(name: &str) -> PathBuf {
    PathBuf::from("tests/fixtures").join(name)
}

#[test]
fn debug_clean() {
    let c = load(&[
        &fixture("clean/search.fcm"),
        &fixture("clean/four_rooms.world"),
    ]);
    eprintln!("{}", rendered(&c));
    let m = c.graph("semantic_search", &Overrides::new()).unwrap();
    eprintln!("{:#?}", m.drivers);
}
