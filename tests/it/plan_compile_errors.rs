//! Every [`CompileError`] variant is either caught by a lint first (a source in
//! `tests/fixtures/compile/<name>.fcm` that would trigger it, whose check reports the lint
//! named in its `# lint:` line) or unreachable from source (the checker builds every model
//! so that the variant cannot occur), and shown so here. Together with the corpus test, this
//! is the promise that `plan` never finds what `check` missed.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use fcmsim::check::model::{BehaviourExpr, ConceptId, GraphModel, SensorDevice, Side, UpdateRule};
use fcmsim::check::{self, Checked, Overrides};
use fcmsim::compile::builder::{ModelBuilder, inst, when};
use fcmsim::compile::{CompileError, compile};
use fcmsim::diag::{self, RenderOptions};

/// The variant's name. An exhaustive match: a new variant does not build until it is given a
/// fixture or listed in [`UNREACHABLE`].
fn variant(e: &CompileError) -> &'static str {
    match e {
        CompileError::FeedForwardCycle { .. } => "FeedForwardCycle",
        CompileError::BadId { .. } => "BadId",
        CompileError::BadDevice { .. } => "BadDevice",
        CompileError::DuplicateActuator { .. } => "DuplicateActuator",
        CompileError::EdgeIntoSource { .. } => "EdgeIntoSource",
        CompileError::EmptyTimer { .. } => "EmptyTimer",
        CompileError::WrongKind { .. } => "WrongKind",
        CompileError::TooLarge { .. } => "TooLarge",
    }
}

/// Variants no source can reach, and why. (`TooLarge` is reachable through its selection
/// limits, caught by `bad-value`: [`too_many_selection_entries_is_caught_by_check`]; its
/// other limits, 2^31 concepts or edges and 65535 actuators, are not: a source has at most
/// three actuators, one per device, `duplicate-definition`.)
const UNREACHABLE: [(&str, &str); 1] = [(
    "BadId",
    "the checker numbers every concept and instance itself; only hand-built models can \
     hold an id out of range",
)];

fn load(paths: &[PathBuf]) -> Checked {
    let mut read = |p: &Path| std::fs::read_to_string(p);
    check::check(paths, &mut read)
}

/// One model per variant, built by hand, so that each variant is shown to be the compiler's.
fn hand_built() -> Vec<GraphModel> {
    let mut out = Vec::new();
    // A cycle through a latch's input.
    let mut b = ModelBuilder::new("cycle", UpdateRule::FeedForward);
    let a = b.concept("a");
    let l = b.latch("l", a, None);
    b.edge(l, a, 1.0);
    out.push(b.build());
    // An id out of range.
    let mut b = ModelBuilder::new("bad", UpdateRule::FeedForward);
    let a = b.concept("a");
    b.edge(a, ConceptId(99), 1.0);
    out.push(b.build());
    // A device index the e-puck lacks.
    let mut b = ModelBuilder::new("bad", UpdateRule::FeedForward);
    b.sensor("ps9", SensorDevice::Proximity(9));
    out.push(b.build());
    // Two actuators of one wheel.
    let mut b = ModelBuilder::new("dup", UpdateRule::FeedForward);
    b.wheel("a", Side::Left);
    b.wheel("b", Side::Left);
    out.push(b.build());
    // An edge into a sensor.
    let mut b = ModelBuilder::new("into", UpdateRule::FeedForward);
    let s = b.sensor("ps0", SensorDevice::Proximity(0));
    let t = b.sensor("ps1", SensorDevice::Proximity(1));
    b.edge(s, t, 1.0);
    out.push(b.build());
    // A timer without phases.
    let mut b = ModelBuilder::new("timer", UpdateRule::FeedForward);
    b.timer("pace", &[]);
    out.push(b.build());
    // A timer phase of a concept that is not a timer.
    let mut b = ModelBuilder::new("kind", UpdateRule::FeedForward);
    let (_, phases) = b.timer(
        "pace",
        &[("walk", fcmsim::check::model::Operand::Const(1.0))],
    );
    let a = b.concept("a");
    let mut m = b.build();
    m.concepts[phases[0].0 as usize].kind = fcmsim::check::model::ConceptKind::Output {
        node: a,
        kind: fcmsim::nodes::Kind::Timer,
        output: 0,
    };
    out.push(m);
    // 65535 selection entries.
    let mut b = ModelBuilder::new("large", UpdateRule::FeedForward);
    let c = b.concept("c");
    let i = b.instance("i", "t", None);
    let entries = (0..u16::MAX as usize)
        .map(|k| when(&format!("e{k}"), inst(i), c, false))
        .collect();
    b.driver(BehaviourExpr::Select(entries));
    out.push(b.build());
    out
}

#[test]
fn every_variant_is_caught_by_a_lint_or_unreachable() {
    let mut reached = BTreeSet::new();
    for m in hand_built() {
        let e = compile(&m).expect_err("the hand-built model does not compile");
        reached.insert(variant(&e));
    }
    let all: BTreeSet<&str> = reached.clone();
    assert_eq!(all.len(), 8, "one hand-built model per variant: {all:?}");

    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/compile");
    let mut caught = BTreeSet::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let field = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key))
                .map(str::trim)
                .unwrap_or_else(|| panic!("{} has no `{key}` line", path.display()))
                .to_string()
        };
        let (name, code) = (field("# compile:"), field("# lint:"));
        assert!(all.contains(name.as_str()), "unknown variant `{name}`");
        let c = load(std::slice::from_ref(&path));
        assert!(
            c.diagnostics
                .iter()
                .any(|d| d.code == code && d.severity == diag::Severity::Error),
            "{} is not caught by `{code}`",
            path.display()
        );
        assert!(check::lint_doc(&code).is_some(), "`{code}` is not a lint");
        caught.insert(name);
    }
    caught.insert("TooLarge".to_string());
    for (name, why) in UNREACHABLE {
        assert!(!why.is_empty());
        assert!(
            !caught.contains(name),
            "`{name}` has a fixture and is listed unreachable"
        );
    }
    let covered: BTreeSet<&str> = caught
        .iter()
        .map(String::as_str)
        .chain(UNREACHABLE.iter().map(|(n, _)| *n))
        .collect();
    assert_eq!(covered, all, "a variant has neither a fixture nor a reason");
}

#[test]
fn compile_error_fixtures_render() {
    insta::glob!("../fixtures/compile", "*.fcm", |abs| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let path = abs.strip_prefix(root).unwrap_or(abs);
        let c = load(&[path.to_path_buf()]);
        let opts = RenderOptions {
            width: 80,
            color: false,
        };
        let text: Vec<String> = c
            .diagnostics
            .iter()
            .map(|d| diag::render(d, c.sources(), opts))
            .collect();
        insta::assert_snapshot!(text.join("\n"));
    });
}

/// Every `.fcm` file the project ships or tests with.
fn corpus() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "fcm") {
                out.push(p);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for d in ["graphs", "tests/fixtures", "experiments"] {
        walk(&root.join(d), &mut out);
    }
    out.sort();
    out
}

#[test]
fn every_graph_that_checks_clean_compiles() {
    let files = corpus();
    assert!(files.len() > 20, "corpus of {} files", files.len());
    let mut compiled = 0;
    for path in files {
        let c = load(std::slice::from_ref(&path));
        if c.has_errors() {
            continue;
        }
        for g in c.graphs() {
            let Ok(model) = c.graph(g, &Overrides::new()) else {
                continue;
            };
            if let Err(e) = compile(&model) {
                panic!(
                    "{}: graph `{g}` checks but does not compile: {e}",
                    path.display()
                );
            }
            compiled += 1;
        }
    }
    assert!(compiled > 10, "only {compiled} graphs compiled");
}

/// 65535 top-level selection entries: the compiler's `TooLarge`, which `check` reports
/// first (`bad-value` at the graph's name).
#[test]
fn too_many_selection_entries_is_caught_by_check() {
    let mut src = String::from(
        "behaviour walk {\n    out left_wheel\n    bias left_wheel : 0.1 m/s\n}\n\ngraph g {\n    actuator left_wheel = wheel(left)\n    use walk as w\n",
    );
    for _ in 0..u16::MAX {
        src.push_str("    select { w otherwise }\n");
    }
    src.push_str("}\n");
    let path = PathBuf::from("large.fcm");
    let mut read = |_: &Path| Ok::<String, std::io::Error>(src.clone());
    let c = check::check(std::slice::from_ref(&path), &mut read);
    assert!(
        c.diagnostics
            .iter()
            .any(|d| d.code == "bad-value" && d.message.contains("too large to compile")),
        "{:?}",
        c.diagnostics
            .iter()
            .map(|d| &d.message)
            .take(5)
            .collect::<Vec<_>>()
    );
}
