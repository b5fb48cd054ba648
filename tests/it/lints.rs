//! Lint fixtures (one per code, snapshotted rendered and as JSON) and clean-model shapes.
//!
//! Each `tests/fixtures/lints/<code>.{fcm,world}` must produce a diagnostic with its own
//! code. Lines `# override: PATH = QUANTITY` apply overrides when every graph of the fixture
//! is requested, so `unknown-override` has a fixture too; lines `# pair: KNOWLEDGE with WORLD`
//! run a table in a world as an experiment condition does, reported at the line, so
//! `knowledge-world-mismatch` has one.

use std::path::{Path, PathBuf};

use fcmsim::check::model::{
    BehaviourExpr, ConceptKind, Condition, GraphModel, RandomNode, Resample, SmallConcept,
    TimerNode,
};
use fcmsim::check::{self, Checked, Overrides, Quantity};
use fcmsim::diag::{self, Diagnostic, RenderOptions};

fn load(paths: &[PathBuf]) -> Checked {
    // As the CLI reads sources: a file that is not UTF-8 is a diagnostic, not a failure.
    let mut read = |p: &Path| {
        let bytes = std::fs::read(p)?;
        diag::decode_source(bytes)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
    };
    check::check(paths, &mut read)
}

fn render_all(c: &Checked, diags: &[Diagnostic]) -> String {
    let opts = RenderOptions {
        width: 80,
        color: false,
    };
    diags
        .iter()
        .map(|d| diag::render(d, c.sources(), opts))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The fixture's diagnostics: the check's, then those of requesting each graph with the
/// fixture's overrides (if it has any).
#[track_caller]
fn diagnostics_of(path: &Path) -> (Checked, Vec<Diagnostic>) {
    let text = String::from_utf8_lossy(&std::fs::read(path).unwrap()).into_owned();
    let mut overrides = Overrides::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# override:") {
            let (k, v) = rest
                .split_once('=')
                .expect("override line is `path = quantity`");
            overrides.insert(k.trim().to_string(), Quantity::parse(v).unwrap());
        }
    }
    let c = load(&[path.to_path_buf()]);
    let mut diags = c.diagnostics.clone();
    if !overrides.is_empty() {
        for g in c.graphs() {
            if let Err(e) = c.graph(g, &overrides) {
                diags.extend(e);
            }
        }
    }
    diags.extend(world_lints::pairings(&c, &text));
    (c, diags)
}

#[test]
fn lint_fixtures() {
    insta::glob!("../fixtures/lints", "*.*", |abs| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let path = abs.strip_prefix(root).unwrap_or(abs);
        // `CODE@case.fcm`: a further fixture of CODE (a new message of an existing lint).
        let stem = path.file_stem().unwrap().to_str().unwrap();
        let code = stem.split('@').next().unwrap();
        let (c, diags) = diagnostics_of(path);
        assert!(
            diags.iter().any(|d| d.code == code),
            "{} does not produce `{code}`:\n{}",
            path.display(),
            render_all(&c, &diags)
        );
        assert!(
            check::lint_doc(code).is_some(),
            "`{code}` is not in the lint registry"
        );
        insta::assert_snapshot!("rendered", render_all(&c, &diags));
        let json: Vec<_> = diags
            .iter()
            .map(|d| diag::to_json(d, c.sources()))
            .collect();
        insta::assert_json_snapshot!("json", json);
    });
}

#[test]
fn every_lint_has_a_fixture() {
    let dir = Path::new("tests/fixtures/lints");
    // Reported on experiment files, not on `.fcm`/`.world` sources: their fixtures are
    // `tests/fixtures/experiments/bad/*.ron` (tests/experiments.rs); `compile-error` is a
    // model the checker passed and the compiler rejects, which no source reaches today
    // (the compiler's own tests cover each `CompileError`).
    let experiment = [
        &check::lints::experiment::EXPERIMENT_SYNTAX,
        &check::lints::experiment::EXPERIMENT_INVALID,
        &check::lints::experiment::BAD_OVERRIDE,
        &check::lints::experiment::COMPILE_ERROR,
        &check::lints::experiment::PARAMETER_RANGE,
        &check::lints::experiment::STOP_UNREACHABLE,
        &check::lints::experiment::SELF_COMPARISON,
    ];
    for doc in check::lint_docs() {
        if experiment.iter().any(|l| l.code == doc.code) {
            continue;
        }
        let found = ["fcm", "world"]
            .iter()
            .any(|ext| dir.join(format!("{}.{ext}", doc.code)).exists());
        assert!(found, "no fixture for `{}`", doc.code);
    }
}

fn clean() -> Checked {
    let c = load(&[
        PathBuf::from("tests/fixtures/clean/search.fcm"),
        PathBuf::from("tests/fixtures/clean/four_rooms.world"),
    ]);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
    c
}

fn names(m: &GraphModel) -> Vec<&str> {
    m.concepts.iter().map(|c| c.name.as_str()).collect()
}

fn id(m: &GraphModel, name: &str) -> u32 {
    m.concepts
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no concept {name}")) as u32
}

#[test]
fn clean_graph_resolves_to_the_expected_model() {
    let c = clean();
    let m = c.graph("semantic_search", &Overrides::new()).unwrap();
    let n = names(&m);
    for want in [
        "ps0",
        "left_front",
        "cornered",
        "room",
        "room.in_target",
        "pace",
        "pace.turn",
        "turn.spin_left",
        "turn.spin_right",
    ] {
        assert!(n.contains(&want), "{want} not in {n:?}");
    }
    let inst: Vec<_> = m.instances.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(inst, ["avoid", "walk", "turn", "escape"]);
    // Biases of `walk` are gated edges from the constant 1, owned by `walk`.
    let lw = id(&m, "left_wheel");
    let walk_bias: Vec<_> = m
        .edges
        .iter()
        .filter(|e| e.from == m.one && e.to.0 == lw && e.owner.map(|o| o.0) == Some(1))
        .collect();
    assert_eq!(walk_bias.len(), 1);
    assert!((walk_bias[0].weight - 0.2).abs() < 1e-6);
    // Obstacle avoidance: left_front -> right_wheel : -0.5 m/s, owned by avoid.
    let e = m
        .edges
        .iter()
        .find(|e| e.from.0 == id(&m, "left_front") && e.to.0 == id(&m, "right_wheel"))
        .unwrap();
    assert_eq!((e.weight, e.owner.map(|o| o.0)), (-0.5, Some(0)));
    // The wheels' default range.
    assert_eq!(m.concepts[lw as usize].range, (-0.2, 0.2));
    assert!(matches!(
        m.concepts[lw as usize].kind,
        ConceptKind::Wheel(_)
    ));
    // One top-level select: escape, detailed_search = select{turn, walk} + avoid, go.
    let [BehaviourExpr::Select(top)] = m.drivers.as_slice() else {
        panic!("{:?}", m.drivers)
    };
    let labels: Vec<_> = top.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(labels, ["escape", "detailed_search", "go_to_next_room"]);
    assert_eq!(
        top[0].when,
        Condition::When {
            concept: fcmsim::check::model::ConceptId(id(&m, "cornered")),
            negate: false
        }
    );
    assert_eq!(top[2].when, Condition::Always);
    let BehaviourExpr::Sum(parts) = &top[1].behaviour else {
        panic!()
    };
    assert!(matches!(&parts[0], BehaviourExpr::Select(inner) if inner.len() == 2));
    // Timer durations in seconds, from a constant.
    let ConceptKind::Small(SmallConcept::Timer(TimerNode { phases })) =
        &m.concepts[id(&m, "pace") as usize].kind
    else {
        panic!()
    };
    assert_eq!(phases.len(), 2);
    assert_eq!(phases[1].0, "turn");
}

#[test]
fn overrides_change_parameters_and_constants() {
    let c = clean();
    let mut o = Overrides::new();
    o.insert("avoid.w".into(), Quantity::parse("-0.3 m/s").unwrap());
    o.insert("turn_time".into(), Quantity::parse("2 s").unwrap());
    let m = c.graph("semantic_search", &o).unwrap();
    let e = m
        .edges
        .iter()
        .find(|e| e.from.0 == id(&m, "left_front") && e.to.0 == id(&m, "right_wheel"))
        .unwrap();
    assert!((e.weight + 0.3).abs() < 1e-6);
    let ConceptKind::Small(SmallConcept::Timer(TimerNode { phases })) =
        &m.concepts[id(&m, "pace") as usize].kind
    else {
        panic!()
    };
    assert_eq!(phases[1].1, fcmsim::check::model::Operand::Const(2.0));
    let mut bad = Overrides::new();
    bad.insert("avoid.speed".into(), Quantity::parse("1").unwrap());
    let err = c.graph("semantic_search", &bad).unwrap_err();
    assert_eq!(err[0].code, "unknown-override");
}

#[test]
fn clean_world_lowers_with_knowledge() {
    let c = clean();
    let w = c
        .world("four_rooms", Some("one_to_one"), &Overrides::new())
        .unwrap();
    assert_eq!(w.spec.rooms.len(), 4);
    assert_eq!(w.spec.blobs.len(), 4);
    assert_eq!(w.spec.placements.len(), 4);
    assert_eq!(w.spec.paint.len(), 4);
    assert!(w.spec.target.is_some());
    let k = c.knowledge("prior", &Overrides::new()).unwrap();
    assert_eq!(k.states, ["R1", "R2", "R3", "R4"]);
    assert_eq!(k.target, 2);
    assert_eq!(k.observations, ["O1", "O2", "O3", "O4"]);
    let cols = fcmsim::check::knowledge::observation_columns(&k, &w.spec);
    assert_eq!(cols, [Some(0), Some(1), Some(2), Some(3)]);
    assert!(c.graph("nope", &Overrides::new()).is_err());
}

/// Every `.fcm` and `.world` file under `dir`, sorted.
fn shipped(dir: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    out.retain(|p| {
        matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("fcm" | "world")
        )
    });
    out.sort();
    out
}

#[test]
fn shipped_files_have_no_diagnostics() {
    let mut files = shipped("graphs");
    files.extend(shipped("worlds"));
    assert!(!files.is_empty(), "no shipped files found");
    let c = load(&files);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
    for g in c.graphs() {
        c.graph(g, &Overrides::new())
            .unwrap_or_else(|e| panic!("{g}: {}", render_all(&c, &e)));
    }
    for w in c.worlds() {
        for l in c.layouts(w) {
            c.world(w, Some(l), &Overrides::new())
                .unwrap_or_else(|e| panic!("{w}/{l}: {}", render_all(&c, &e)));
        }
    }
    for k in c.knowledge_tables() {
        c.knowledge(k, &Overrides::new())
            .unwrap_or_else(|e| panic!("{k}: {}", render_all(&c, &e)));
    }
}

#[test]
fn learning_graph_and_mixed_world_resolve() {
    let c = load(&[
        PathBuf::from("tests/fixtures/clean/learning.fcm"),
        PathBuf::from("tests/fixtures/clean/mixed.world"),
    ]);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
    let m = c.graph("learner", &Overrides::new()).unwrap();
    assert!(matches!(
        m.update,
        fcmsim::check::model::UpdateRule::Kosko { iterations: 10, .. }
    ));
    let ConceptKind::Knowledge(fcmsim::check::model::KnowledgeConcept::Hmm(h)) =
        &m.concepts[id(&m, "room") as usize].kind
    else {
        panic!()
    };
    assert!(h.learn);
    assert_eq!(h.exchange, fcmsim::check::model::Exchange::Learned);
    assert_eq!(h.radio.map(|r| r.0), Some(id(&m, "radio")));
    assert_eq!(h.messages.map(|r| r.0), Some(id(&m, "inbox")));
    let jitter = &m.concepts[id(&m, "jitter") as usize];
    assert_eq!(jitter.range, (-0.05, 0.05));
    assert!(matches!(
        jitter.kind,
        ConceptKind::Small(SmallConcept::Random(RandomNode { resample: Resample::Every(t), .. }))
            if t == 2.0
    ));
    assert!(m.edges.iter().any(|e| e.delayed));
    assert_eq!(
        m.concepts[id(&m, "drive") as usize].activation,
        fcmsim::check::model::Activation::Sigmoid(5.0)
    );

    let k = c.knowledge("learned", &Overrides::new()).unwrap();
    assert_eq!(k.states, ["Target", "NonTarget"]);
    assert_eq!((k.target, k.initial.clone()), (0, vec![0.0, 1.0]));
    assert!(k.learning.is_some());
    let w = c
        .world("four_rooms_mixed", Some("mixed"), &Overrides::new())
        .unwrap();
    // O1, O5, O6, O2, O3, O4, O9 then L1..L4.
    let blobs: Vec<_> = w.spec.blobs.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(
        blobs,
        [
            "O1", "O5", "O6", "O2", "O3", "O4", "O9", "L1", "L2", "L3", "L4"
        ]
    );
    assert_eq!(w.random.len(), 4);
    let bound = fcmsim::check::knowledge::bind_to_world(&k, &w.spec);
    assert_eq!(bound.observations.len(), 7);
    let mut rng = fcmsim::rng::derive(7, &[1]);
    let trial = w.for_trial(&mut rng);
    let drawn: u32 = trial.placements.iter().map(|p| p.count).sum();
    let fixed: u32 = w.spec.placements.iter().map(|p| p.count).sum();
    assert_eq!(drawn - fixed, 16);
    let r = c.knowledge("randomised", &Overrides::new()).unwrap();
    assert_eq!(r.observations.len(), 7);
}

#[test]
fn a_template_library_alone_is_clean() {
    let c = load(&[PathBuf::from("graphs/behaviours.fcm")]);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
    let c = load(&[PathBuf::from("tests/fixtures/clean/behaviours.fcm")]);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
}

#[test]
fn parameters_list_the_sweepable_paths() {
    let c = clean();
    let p = c.parameters("semantic_search");
    let keys: Vec<_> = p.keys().map(String::as_str).collect();
    assert_eq!(keys, ["avoid.w", "turn.max", "turn_time", "walk.speed"]);
    assert_eq!(p["turn_time"], Quantity::parse("1 s").unwrap());
    let mut typo = Overrides::new();
    typo.insert("avoid.ww".into(), Quantity::parse("-0.3 m/s").unwrap());
    let err = c.graph("semantic_search", &typo).unwrap_err();
    assert_eq!(err[0].help.as_deref(), Some("did you mean `avoid.w`?"));
}

mod robustness {
    use super::*;
    use proptest::prelude::*;

    /// Lines of every fixture and shipped file: shuffled, dropped and repeated lines make
    /// plausible broken programs.
    fn corpus() -> Vec<String> {
        let mut files = shipped("graphs");
        files.extend(shipped("worlds"));
        files.extend(shipped("tests/fixtures/lints"));
        files.extend(shipped("tests/fixtures/clean"));
        files
            .iter()
            .flat_map(|f| {
                std::fs::read_to_string(f)
                    .unwrap_or_default()
                    .lines()
                    .map(String::from)
                    .collect::<Vec<_>>()
            })
            .filter(|l| !l.trim_start().starts_with("import"))
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
        #[test]
        fn check_never_panics_on_recombined_sources(picks in proptest::collection::vec(any::<prop::sample::Index>(), 1..80)) {
            let lines = corpus();
            let text: String = picks.iter().map(|i| format!("{}\n", lines[i.index(lines.len())])).collect();
            let mut read = |_: &Path| Ok(text.clone());
            let c = check::check(&[PathBuf::from("fuzz.fcm")], &mut read);
            for g in c.graphs() {
                let _ = c.graph(g, &Overrides::new());
                let _ = c.parameters(g);
            }
            for w in c.worlds() {
                let _ = c.world(w, None, &Overrides::new());
                for l in c.layouts(w) {
                    let _ = c.world(w, Some(l), &Overrides::new());
                }
            }
            for k in c.knowledge_tables() {
                let _ = c.knowledge(k, &Overrides::new());
            }
            // Diagnostics come sorted by file and position.
            let keys: Vec<_> = c.diagnostics.iter().map(|d| (d.primary.span.file, d.primary.span.start)).collect();
            let mut sorted = keys.clone();
            sorted.sort();
            prop_assert_eq!(keys, sorted);
        }

        #[test]
        fn check_never_panics_on_mutated_files(
            file in any::<prop::sample::Index>(),
            drop in any::<prop::sample::Index>(),
            copy in any::<prop::sample::Index>(),
            to in any::<prop::sample::Index>(),
        ) {
            let mut files = shipped("worlds");
            files.extend(shipped("tests/fixtures/clean"));
            files.extend(shipped("tests/fixtures/lints"));
            let f = &files[file.index(files.len())];
            // Lossy: one fixture (`not-utf8.fcm`) is not UTF-8 on purpose.
            let mut lines: Vec<String> = String::from_utf8_lossy(&std::fs::read(f).unwrap()).lines().map(String::from).collect();
            lines.remove(drop.index(lines.len()));
            let dup = lines[copy.index(lines.len())].clone();
            lines.insert(to.index(lines.len() + 1), dup);
            let text = lines.join("\n") + "\n";
            let name = f.clone();
            let mut read = |p: &Path| if p == name { Ok(text.clone()) } else { std::fs::read_to_string(p) };
            let c = check::check(std::slice::from_ref(f), &mut read);
            for g in c.graphs() {
                let _ = c.graph(g, &Overrides::new());
            }
            for w in c.worlds() {
                for l in c.layouts(w) {
                    let _ = c.world(w, Some(l), &Overrides::new());
                }
            }
            for k in c.knowledge_tables() {
                let _ = c.knowledge(k, &Overrides::new());
            }
            let opts = RenderOptions { width: 80, color: false };
            for d in &c.diagnostics {
                let _ = diag::render(d, c.sources(), opts);
            }
        }
    }
}

#[test]
fn a_template_with_its_own_select_travels_with_its_instance() {
    let c = load(&[PathBuf::from("tests/fixtures/clean/nested.fcm")]);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
    let m = c.graph("nested", &Overrides::new()).unwrap();
    let inst: Vec<_> = m
        .instances
        .iter()
        .map(|i| (i.name.as_str(), i.parent.map(|p| p.0)))
        .collect();
    assert_eq!(
        inst,
        [
            ("roam", None),
            ("roam.walk", Some(0)),
            ("roam.turn", Some(0)),
            ("escape", None)
        ]
    );
    let [BehaviourExpr::Select(top)] = m.drivers.as_slice() else {
        panic!("{:?}", m.drivers)
    };
    let BehaviourExpr::Sum(parts) = &top[1].behaviour else {
        panic!("{:?}", top[1].behaviour)
    };
    assert_eq!(
        parts[0],
        BehaviourExpr::Instance(fcmsim::check::model::InstanceId(0))
    );
    let BehaviourExpr::Select(inner) = &parts[1] else {
        panic!()
    };
    let labels: Vec<_> = inner.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(labels, ["turn", "walk"]);
    assert_eq!(
        inner[0].when,
        Condition::When {
            concept: fcmsim::check::model::ConceptId(id(&m, "roam.pace.turn")),
            negate: false
        }
    );
    let ConceptKind::Small(SmallConcept::Timer(TimerNode { phases })) =
        &m.concepts[id(&m, "roam.pace") as usize].kind
    else {
        panic!()
    };
    assert_eq!(phases[1].1, fcmsim::check::model::Operand::Const(2.0));
}

#[test]
fn world_constants_are_overridable() {
    let c = load(&[PathBuf::from("tests/fixtures/clean/swept.world")]);
    assert!(
        c.diagnostics.is_empty(),
        "{}",
        render_all(&c, &c.diagnostics)
    );
    let p = c.world_parameters("corridor", None);
    assert_eq!(p.keys().collect::<Vec<_>>(), ["gateway_width"]);
    let mut o = Overrides::new();
    o.insert("gateway_width".into(), Quantity::parse("2 m").unwrap());
    let w = c.world("corridor", None, &o).unwrap();
    let fcmsim::sim::world_spec::PaintShape::Rect(r) = w.spec.paint[0].shape else {
        panic!()
    };
    assert!((r.size().y - 2.0).abs() < 1e-5, "{r:?}");
    o.insert("gateway_width".into(), Quantity::parse("2 s").unwrap());
    assert_eq!(
        c.world("corridor", None, &o).unwrap_err()[0].code,
        "unknown-override"
    );
}

// ---------------------------------------------------------------------------------------------
// World and knowledge checks (issue 11): pairings of tables with worlds, placement and
// reachability at check time agreeing with the simulator.

mod world_lints {
    use super::*;
    use fcmsim::diag::Span;
    use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
    use fcmsim::experiment::trial;

    /// The diagnostics of the fixture's `# pair: KNOWLEDGE with WORLD` lines, each at its line.
    pub fn pairings(c: &Checked, text: &str) -> Vec<Diagnostic> {
        // A file that did not load (not UTF-8, too large) has no root and no pairings.
        let Some(&file) = c.program.roots.first() else {
            return Vec::new();
        };
        let mut out = Vec::new();
        let mut offset = 0;
        for line in text.split_inclusive('\n') {
            if let Some(rest) = line.strip_prefix("# pair:") {
                let (k, w) = rest
                    .split_once(" with ")
                    .expect("pair line is `# pair: KNOWLEDGE with WORLD`");
                let at = Span::new(file, offset, offset + line.trim_end().len());
                out.extend(c.knowledge_world(k.trim(), w.trim(), at));
            }
            offset += line.len();
        }
        out
    }

    fn load_text(name: &str, text: &str) -> Checked {
        let owned = text.to_string();
        let mut read = |_: &Path| Ok(owned.clone());
        check::check(&[PathBuf::from(name)], &mut read)
    }

    fn condition(world: &str, layout: Option<&str>, knowledge: KnowledgeChoice) -> Condition {
        Condition {
            name: "c".into(),
            graph: "g".into(),
            world: world.into(),
            layout: layout.map(str::to_string),
            knowledge,
            robots: 1,
            start: None,
            stop: Stop::AllFound,
            max_ticks: 10,
            overrides: Default::default(),
            span: Span::default(),
        }
    }

    const GRAPH: &str = "\
graph g {
    sensor   ps0 = proximity(0)
    sensor   sightings = camera
    actuator left_wheel  = wheel(left)
    actuator right_wheel = wheel(right)
    knowledge room = hmm(prior) <- sightings
    ps0 -> left_wheel : 0.1 m/s
    room.in_target -> right_wheel : 0.1 m/s
}
";

    #[test]
    fn the_fixture_reports_each_mismatched_pairing_and_not_the_fitting_one() {
        let path = Path::new("tests/fixtures/lints/knowledge-world-mismatch.world");
        let (c, diags) = diagnostics_of(path);
        let found: Vec<_> = diags
            .iter()
            .filter(|d| d.code == "knowledge-world-mismatch")
            .map(|d| d.message.as_str())
            .collect();
        assert_eq!(
            found,
            [
                "knowledge `one_to_one` is written for world `four_rooms`, not `two_rooms`",
                "knowledge `one_to_one` is written for world `four_rooms`, not `other_objects`",
            ],
            "{}",
            render_all(&c, &diags)
        );
    }

    #[test]
    fn a_condition_pairing_a_table_with_another_world_does_not_prepare() {
        let fixture =
            std::fs::read_to_string("tests/fixtures/lints/knowledge-world-mismatch.world").unwrap();
        let c = load_text("pair.world", &format!("{GRAPH}\n{fixture}"));
        assert!(!c.has_errors(), "{}", render_all(&c, &c.diagnostics));
        let prior = || KnowledgeChoice::Prior("one_to_one".into());
        let at = Span::new(c.program.roots[0], 0, 5);
        let err = trial::prepare(&c, &condition("two_rooms", None, prior()), at).unwrap_err();
        assert_eq!(err.len(), 1, "{err:?}");
        assert_eq!(err[0].code, "knowledge-world-mismatch");
        assert_eq!(err[0].primary.span, at);
        // The table's own world and a world that matches it by name both run.
        for (world, layout) in [("four_rooms", "one_to_one"), ("twin", "mirrored")] {
            let p = trial::prepare(&c, &condition(world, Some(layout), prior()), at)
                .unwrap_or_else(|e| panic!("{world}: {}", render_all(&c, &e)));
            p.start(1).expect("placement");
        }
    }

    #[test]
    fn an_experiment_condition_gets_the_mismatch_at_its_knowledge() {
        let ron = "tests/fixtures/lints/support/knowledge-world-mismatch.ron";
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_fcmsim"))
            .args(["check", "--format", "json", ron])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        let stdout = String::from_utf8(out.stdout).unwrap();
        let src = std::fs::read_to_string(ron).unwrap();
        let errors: Vec<serde_json::Value> = stdout
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(errors.len(), 1, "{stdout}");
        let e = &errors[0];
        assert_eq!(e["code"], "knowledge-world-mismatch");
        let (a, b) = (e["start"].as_u64().unwrap(), e["end"].as_u64().unwrap());
        // On the knowledge of the condition `away`, not on `home`'s.
        assert_eq!(&src[a as usize..b as usize], "\"one_to_one\"");
        assert_eq!(e["line"], 12);
        insta::assert_json_snapshot!("experiment_knowledge_world_mismatch", errors);
    }

    #[test]
    fn a_point_start_places_its_one_robot_there() {
        let world = "\
world dot {
    arena 4 m x 4 m
    room A at (0 m, 0 m) size 4 m x 4 m
    start at (1 m, 3 m)
}
";
        let c = load_text("dot.fcm", &format!("{GRAPH}\n{world}"));
        assert!(!c.has_errors(), "{}", render_all(&c, &c.diagnostics));
        let p = trial::prepare(
            &c,
            &condition("dot", None, KnowledgeChoice::None),
            Span::default(),
        )
        .unwrap_or_else(|e| panic!("{}", render_all(&c, &e)));
        let (sim, _) = p.start(3).expect("placement");
        let at = sim.pose(0).pos;
        assert!(
            (at.x - 1.0).abs() < 1e-3 && (at.y - 3.0).abs() < 1e-3,
            "{at:?}"
        );
        // Two robots do not fit on one point: said before any trial runs.
        let mut two = condition("dot", None, KnowledgeChoice::None);
        two.robots = 2;
        let err = trial::prepare(&c, &two, Span::default()).unwrap_err();
        assert_eq!(err[0].code, "overcrowded");
    }
}
