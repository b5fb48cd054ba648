//! Knowledge tables: resolved matrices, their lints, and lowering to [`KnowledgeSpec`].
//!
//! What counts as an error, a warning or fine per matrix kind is tabled in
//! [`super::lints::knowledge`]. State order is the order of the transition matrix's column
//! labels (the study's tables list rooms in order R1..R4).

use nalgebra::DMatrix;

use crate::diag::{Diagnostic, Severity, Span};
use crate::knowledge::table::{Emission, KnowledgeSpec, Learning};

use super::lints::{knowledge as lint, names};
use super::suggest;

/// Transition rows summing to within this of 1 are fine (the study's rows sum to 1.01).
pub const ROW_SUM_TOLERANCE: f64 = 0.02;

/// Hidden states of the learning model (section 6).
pub const LEARNING_STATES: [&str; 2] = ["Target", "NonTarget"];
/// The learning model's fixed transition matrix (section 6).
pub const LEARNING_TRANSITION: [[f64; 2]; 2] = [[0.7, 0.3], [0.3, 0.7]];
/// Default value every emission entry of the learning model starts at.
pub const DEFAULT_LEARNING_INITIAL: f64 = 0.1;
/// Default value a learned emission entry takes.
pub const DEFAULT_LEARNING_LEARNED: f64 = 0.7;

#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub value: f64,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct RowIr {
    pub label: String,
    pub label_span: Span,
    pub cells: Vec<Cell>,
    /// The whole row.
    pub span: Span,
}

/// A labelled matrix as written.
#[derive(Clone, Debug, PartialEq)]
pub struct MatrixIr {
    pub columns: Vec<(String, Span)>,
    pub rows: Vec<RowIr>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum EmissionIr {
    Table(MatrixIr),
    /// `emission 0.1`: every entry, over the world's objects.
    Constant {
        value: f64,
        span: Span,
    },
    Uniform {
        lo: f64,
        hi: f64,
        span: Span,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct LearningIr {
    pub initial: f64,
    pub learned: f64,
    pub span: Span,
}

/// A knowledge item with quantities evaluated, names not yet checked.
#[derive(Clone, Debug, PartialEq)]
pub struct KnowledgeIr {
    pub name: String,
    pub span: Span,
    /// `for WORLD`: the world's rooms (resolved by the caller) and the objects of all its
    /// layouts; `None` for a learning model.
    pub world: Option<WorldFacts>,
    /// `states A, B`: explicit state names and order.
    pub states: Option<Vec<(String, Span)>>,
    pub initial: Option<(String, Span)>,
    pub target: Option<(String, Span)>,
    pub transition: Option<MatrixIr>,
    pub emission: Option<EmissionIr>,
    pub learning: Option<LearningIr>,
}

/// What a knowledge table needs to know of its world.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldFacts {
    pub name: String,
    pub rooms: Vec<String>,
    /// Object classes of every layout of the world.
    pub objects: Vec<String>,
}

fn fmt3(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.into()
    }
}

/// Checks that `m` is square over `states` (rows and columns), one cell per column.
fn check_shape(
    m: &MatrixIr,
    what: &str,
    row_names: &[String],
    col_names: Option<&[String]>,
    out: &mut Vec<Diagnostic>,
) -> bool {
    let mut ok = true;
    let mut seen: Vec<&str> = Vec::new();
    for (c, span) in &m.columns {
        if seen.contains(&c.as_str()) {
            out.push(
                names::DUPLICATE_DEFINITION
                    .at(*span, format!("column `{c}` appears twice in the {what}"))
                    .with_label("repeated column"),
            );
            ok = false;
        }
        seen.push(c);
        if let Some(cols) = col_names
            && !cols.contains(c)
        {
            let help = suggest::help_for(c, cols.iter().map(String::as_str));
            let mut d = names::UNKNOWN_NAME
                .at(*span, format!("unknown state `{c}`"))
                .with_label("not a room of the world");
            d.help = help;
            out.push(d);
            ok = false;
        }
    }
    let mut seen_rows: Vec<&str> = Vec::new();
    for row in &m.rows {
        if seen_rows.contains(&row.label.as_str()) {
            out.push(
                names::DUPLICATE_DEFINITION
                    .at(
                        row.label_span,
                        format!("row `{}` appears twice in the {what}", row.label),
                    )
                    .with_label("repeated row"),
            );
            ok = false;
        }
        seen_rows.push(&row.label);
        if !row_names.contains(&row.label) {
            let help = suggest::help_for(&row.label, row_names.iter().map(String::as_str));
            let mut d = names::UNKNOWN_NAME
                .at(row.label_span, format!("unknown state `{}`", row.label))
                .with_label("not a state of this table");
            d.help = help;
            out.push(d);
            ok = false;
        }
        if row.cells.len() != m.columns.len() {
            out.push(
                lint::MATRIX_DIMENSION
                    .at(
                        row.span,
                        format!(
                            "row `{}` has {} entries for {} columns",
                            row.label,
                            row.cells.len(),
                            m.columns.len()
                        ),
                    )
                    .with_label(format!("expected {} entries", m.columns.len())),
            );
            ok = false;
        }
    }
    for s in row_names {
        if !m.rows.iter().any(|r| &r.label == s) {
            out.push(
                lint::MATRIX_DIMENSION
                    .at(m.span, format!("the {what} has no row for `{s}`"))
                    .with_label(format!("add a row `{s}`")),
            );
            ok = false;
        }
    }
    ok
}

fn check_entries(m: &MatrixIr, transition: bool, out: &mut Vec<Diagnostic>) {
    for row in &m.rows {
        for c in &row.cells {
            let v = c.value;
            if !v.is_finite() {
                out.push(lint::BAD_PROBABILITY.at(c.span, "probability is not finite"));
            } else if v < 0.0 {
                out.push(
                    lint::BAD_PROBABILITY
                        .at(c.span, format!("probability {} is negative", fmt3(v)))
                        .with_label("must be in [0, 1]"),
                );
            } else if v > 1.0 && transition {
                out.push(
                    lint::BAD_PROBABILITY
                        .at(
                            c.span,
                            format!("transition probability {} is above 1", fmt3(v)),
                        )
                        .with_label("must be in [0, 1]"),
                );
            } else if v > 1.0 {
                out.push(
                    lint::BAD_PROBABILITY
                        .with_severity(
                            Severity::Warning,
                            c.span,
                            format!("emission likelihood {} is above 1", fmt3(v)),
                        )
                        .with_label("only ratios between states matter")
                        .with_help("scale this object's column into [0, 1]"),
                );
            }
        }
    }
}

fn check_row_sums(m: &MatrixIr, out: &mut Vec<Diagnostic>) {
    for row in &m.rows {
        let sum: f64 = row.cells.iter().map(|c| c.value).sum();
        if !sum.is_finite() || row.cells.iter().any(|c| c.value < 0.0) {
            continue;
        }
        if sum == 0.0 {
            out.push(
                lint::PROBABILITY_ROW_SUM
                    .with_severity(
                        Severity::Error,
                        row.span,
                        format!("transition row `{}` sums to 0", row.label),
                    )
                    .with_label("the belief would vanish after one step")
                    .with_help(format!(
                        "give `{}` to `{}` a probability, e.g. 1",
                        row.label, row.label
                    )),
            );
        } else if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            let normalised: Vec<String> = row.cells.iter().map(|c| fmt3(c.value / sum)).collect();
            out.push(
                lint::PROBABILITY_ROW_SUM
                    .at(
                        row.span,
                        format!("transition row `{}` sums to {}", row.label, fmt3(sum)),
                    )
                    .with_label(format!("expected 1 ± {ROW_SUM_TOLERANCE}"))
                    .with_help(format!("normalised: {}", normalised.join("  "))),
            );
        }
    }
}

fn to_matrix(m: &MatrixIr, rows: &[String], cols: &[String]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| {
        let row = m.rows.iter().find(|r| r.label == rows[i]);
        let col = m.columns.iter().position(|(c, _)| c == &cols[j]);
        match (row, col) {
            (Some(r), Some(c)) => r.cells.get(c).map_or(0.0, |c| c.value),
            _ => 0.0,
        }
    })
}

/// Checks a knowledge item and, when it has no errors, lowers it.
pub fn check_knowledge(k: &KnowledgeIr, out: &mut Vec<Diagnostic>) -> Option<KnowledgeSpec> {
    let before = out.iter().filter(|d| d.is_error()).count();
    if let Some(given) = &k.states {
        for (i, (n, span)) in given.iter().enumerate() {
            if given[..i].iter().any(|(m, _)| m == n) {
                out.push(
                    names::DUPLICATE_DEFINITION
                        .at(*span, format!("state `{n}` is listed twice"))
                        .with_label("repeated state"),
                );
            }
        }
    }
    let states: Vec<String> = match (&k.states, &k.world) {
        (Some(given), _) => given.iter().map(|(n, _)| n.clone()).collect(),
        (None, Some(w)) => match &k.transition {
            Some(t) => {
                let cols: Vec<String> = t.columns.iter().map(|(c, _)| c.clone()).collect();
                if cols.iter().all(|c| w.rooms.contains(c)) {
                    cols
                } else {
                    w.rooms.clone()
                }
            }
            None => w.rooms.clone(),
        },
        (None, None) => LEARNING_STATES.iter().map(|s| s.to_string()).collect(),
    };
    // Transition columns are checked against the world's rooms unless states are explicit.
    let rooms = match &k.states {
        Some(_) => Some(states.clone()),
        None => k.world.as_ref().map(|w| w.rooms.clone()),
    };
    let transition = match &k.transition {
        Some(t) => {
            let shape_ok = check_shape(t, "transition", &states, rooms.as_deref(), out);
            if let Some(rooms) = &rooms {
                for r in rooms {
                    if !t.columns.iter().any(|(c, _)| c == r) {
                        out.push(
                            lint::MATRIX_DIMENSION
                                .at(t.span, format!("the transition has no column for `{r}`"))
                                .with_label(format!("add a column `{r}`")),
                        );
                    }
                }
            }
            check_entries(t, true, out);
            if shape_ok {
                check_row_sums(t, out);
            }
            to_matrix(t, &states, &states)
        }
        None if k.world.is_none() && states.len() == 2 => {
            DMatrix::from_fn(2, 2, |i, j| LEARNING_TRANSITION[i][j])
        }
        None => {
            out.push(
                lint::MATRIX_DIMENSION
                    .at(
                        k.span,
                        format!("knowledge `{}` has no transition matrix", k.name),
                    )
                    .with_label("add a `transition` table over the world's rooms"),
            );
            DMatrix::zeros(states.len(), states.len())
        }
    };
    let objects = k
        .world
        .as_ref()
        .map(|w| w.objects.clone())
        .unwrap_or_default();
    let (observations, emission) = match &k.emission {
        Some(EmissionIr::Table(e)) => {
            let cols: Vec<String> = e.columns.iter().map(|(c, _)| c.clone()).collect();
            check_shape(e, "emission", &states, None, out);
            check_entries(e, false, out);
            // NOTE: with no layout of the world loaded there is nothing to compare against.
            if let Some(w) = k.world.as_ref().filter(|w| !w.objects.is_empty()) {
                for (c, span) in &e.columns {
                    if !w.objects.contains(c) {
                        let mut d = lint::UNKNOWN_OBSERVATION
                            .at(*span, format!("no layout of `{}` has object `{c}`", w.name))
                            .with_label("never observed");
                        d.help = suggest::help_for(c, w.objects.iter().map(String::as_str));
                        out.push(d);
                    }
                }
            }
            let m = to_matrix(e, &states, &cols);
            for (j, (c, span)) in e.columns.iter().enumerate() {
                let column = m.column(j);
                if column.iter().all(|v| *v == 0.0) && !m.is_empty() {
                    out.push(
                        lint::BAD_PROBABILITY
                            .at(
                                *span,
                                format!("object `{c}` has likelihood 0 in every state"),
                            )
                            .with_label("seeing it would empty the belief"),
                    );
                }
            }
            (cols, Emission::Table(m))
        }
        Some(EmissionIr::Constant { value, span }) => {
            if !value.is_finite() || *value <= 0.0 {
                out.push(
                    lint::BAD_PROBABILITY
                        .at(*span, format!("emission {} must be above 0", fmt3(*value)))
                        .with_label("every object would empty the belief"),
                );
            } else if *value > 1.0 {
                out.push(lint::BAD_PROBABILITY.with_severity(
                    Severity::Warning,
                    *span,
                    format!("emission likelihood {} is above 1", fmt3(*value)),
                ));
            }
            (
                objects.clone(),
                Emission::Table(DMatrix::from_element(states.len(), objects.len(), *value)),
            )
        }
        Some(EmissionIr::Uniform { lo, hi, span }) => {
            if !(lo.is_finite() && hi.is_finite()) || *lo < 0.0 || lo >= hi {
                out.push(
                    lint::BAD_PROBABILITY
                        .at(
                            *span,
                            format!("bad bounds uniform({}, {})", fmt3(*lo), fmt3(*hi)),
                        )
                        .with_label("need 0 <= lo < hi"),
                );
            } else if *hi > 1.0 {
                out.push(
                    lint::BAD_PROBABILITY
                        .with_severity(Severity::Warning, *span, "emission bound above 1")
                        .with_label("only ratios between states matter"),
                );
            }
            (objects.clone(), Emission::Uniform { lo: *lo, hi: *hi })
        }
        None if k.learning.is_some() || k.world.is_none() => (
            objects.clone(),
            Emission::Table(DMatrix::from_element(
                states.len(),
                objects.len(),
                k.learning
                    .as_ref()
                    .map_or(DEFAULT_LEARNING_INITIAL, |l| l.initial),
            )),
        ),
        None => {
            out.push(
                lint::MATRIX_DIMENSION
                    .at(
                        k.span,
                        format!("knowledge `{}` has no emission matrix", k.name),
                    )
                    .with_label("add an `emission` table or `emission uniform(0, 1)`"),
            );
            (Vec::new(), Emission::Uniform { lo: 0.0, hi: 1.0 })
        }
    };
    if let Some(l) = &k.learning {
        for (what, v) in [("initial", l.initial), ("learned", l.learned)] {
            if !(0.0..=1.0).contains(&v) {
                out.push(lint::BAD_PROBABILITY.at(
                    l.span,
                    format!("learning {what} value {} is outside [0, 1]", fmt3(v)),
                ));
            }
        }
    }
    let find = |slot: &Option<(String, Span)>, what: &str, out: &mut Vec<Diagnostic>| {
        let (name, span) = slot.as_ref()?;
        let i = states.iter().position(|s| s == name);
        if i.is_none() {
            let mut d = lint::BAD_TARGET
                .at(*span, format!("{what} `{name}` is not a state"))
                .with_label(format!("states are {}", states.join(", ")));
            d.help = suggest::help_for(name, states.iter().map(String::as_str));
            out.push(d);
        }
        i
    };
    let initial = find(&k.initial, "initial", out);
    let target = find(&k.target, "target", out);
    // NOTE: a learning model without `target` targets its first state (`Target`).
    let default_target = if k.world.is_none() { Some(0) } else { None };
    let target = match target.or(default_target) {
        Some(t) => t,
        None => {
            if k.target.is_none() {
                out.push(
                    lint::BAD_TARGET
                        .at(k.span, format!("knowledge `{}` has no target", k.name))
                        .with_label("add `target ROOM`"),
                );
            }
            0
        }
    };
    let n = states.len();
    let initial = match initial {
        Some(i) => (0..n).map(|j| if j == i { 1.0 } else { 0.0 }).collect(),
        // NOTE: without `initial`, the belief starts uniform.
        None => vec![1.0 / n.max(1) as f64; n],
    };
    let errors = out.iter().filter(|d| d.is_error()).count();
    (errors == before).then(|| KnowledgeSpec {
        name: k.name.clone(),
        states,
        observations,
        transition,
        emission,
        initial,
        target,
        learning: k.learning.as_ref().map(|l| Learning {
            initial: l.initial,
            learned: l.learned,
        }),
    })
}

/// A learning model bound to the world it runs in: its observations become the world's
/// object classes (not landmarks), every emission entry the learning model's initial value.
/// Tables with observations already are returned unchanged.
pub fn bind_to_world(
    spec: &KnowledgeSpec,
    world: &crate::sim::world_spec::WorldSpec,
) -> KnowledgeSpec {
    let mut out = spec.clone();
    let Some(l) = &spec.learning else {
        return out;
    };
    if !spec.observations.is_empty() {
        return out;
    }
    out.observations = world
        .blobs
        .iter()
        .filter(|b| !b.landmark)
        .map(|b| b.name.clone())
        .collect();
    out.emission = Emission::Table(DMatrix::from_element(
        spec.states.len(),
        out.observations.len(),
        l.initial,
    ));
    out
}

/// Why a table written for one world does not fit `other`, if it does not: its states must be
/// exactly `other`'s rooms (any order), and each of its observations an object class of some
/// layout of `other` (when `other` has layouts; without any, no object is ever seen).
pub fn world_mismatch(spec: &KnowledgeSpec, other: &WorldFacts) -> Option<String> {
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let same_rooms = spec.states.len() == other.rooms.len()
        && spec.states.iter().all(|s| other.rooms.contains(s));
    if !same_rooms {
        return Some(format!(
            "its states are {}; the rooms of `{}` are {}",
            list(&spec.states),
            other.name,
            list(&other.rooms)
        ));
    }
    if other.objects.is_empty() {
        return None;
    }
    let missing: Vec<String> = spec
        .observations
        .iter()
        .filter(|o| !other.objects.contains(o))
        .cloned()
        .collect();
    (!missing.is_empty()).then(|| {
        format!(
            "no layout of `{}` has its object{} {}",
            other.name,
            if missing.len() == 1 { "" } else { "s" },
            list(&missing)
        )
    })
}

/// The `knowledge-world-mismatch` error of running table `spec`, written `for` the world named
/// at `written_for`, in `other`, if the two do not agree by name ([`world_mismatch`]). `at` is
/// where the pairing is made (an experiment's condition, the command line).
pub fn check_world_pairing(
    spec: &KnowledgeSpec,
    written_for: &(String, Span),
    other: &WorldFacts,
    at: Span,
    fitting: &[&str],
) -> Option<Diagnostic> {
    if written_for.0 == other.name {
        return None;
    }
    let why = world_mismatch(spec, other)?;
    let help = if fitting.is_empty() {
        format!(
            "write a table `for {}`, or run this one in `{}`",
            other.name, written_for.0
        )
    } else {
        let names: Vec<String> = fitting.iter().map(|n| format!("`{n}`")).collect();
        format!("tables written for `{}`: {}", other.name, names.join(", "))
    };
    let message = format!(
        "knowledge `{}` is written for world `{}`, not `{}`",
        spec.name, written_for.0, other.name
    );
    // NOTE: a pairing with no place of its own (the command line's, an empty span) is shown
    // at the table's `for WORLD`.
    let d = if at.is_empty() {
        lint::KNOWLEDGE_WORLD_MISMATCH
            .at(written_for.1, message)
            .with_label(why)
    } else {
        lint::KNOWLEDGE_WORLD_MISMATCH
            .at(at, message)
            .with_label(why)
            .with_secondary(
                written_for.1,
                format!("`{}` is written for `{}` here", spec.name, written_for.0),
            )
    };
    Some(d.with_help(help))
}

/// For each blob of `world` (by [`BlobId`](crate::sim::world_spec::BlobId) index), the emission
/// column of `spec` it is evidence for; `None` for blobs the table does not mention
/// (landmarks, objects without a column), which the filter ignores.
pub fn observation_columns(
    spec: &KnowledgeSpec,
    world: &crate::sim::world_spec::WorldSpec,
) -> Vec<Option<usize>> {
    world
        .blobs
        .iter()
        .map(|b| spec.observations.iter().position(|o| *o == b.name))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;

    fn sp() -> Span {
        Span::new(FileId(0), 0, 1)
    }

    fn matrix(cols: &[&str], rows: &[(&str, &[f64])]) -> MatrixIr {
        MatrixIr {
            columns: cols.iter().map(|c| (c.to_string(), sp())).collect(),
            rows: rows
                .iter()
                .map(|(l, v)| RowIr {
                    label: l.to_string(),
                    label_span: sp(),
                    cells: v.iter().map(|&value| Cell { value, span: sp() }).collect(),
                    span: sp(),
                })
                .collect(),
            span: sp(),
        }
    }

    fn prior(transition: MatrixIr, emission: MatrixIr) -> KnowledgeIr {
        KnowledgeIr {
            name: "prior".into(),
            span: sp(),
            states: None,
            world: Some(WorldFacts {
                name: "four_rooms".into(),
                rooms: ["R1", "R2", "R3", "R4"].map(String::from).to_vec(),
                objects: ["O1", "O2", "O3", "O4"].map(String::from).to_vec(),
            }),
            initial: Some(("R1".into(), sp())),
            target: Some(("R3".into(), sp())),
            transition: Some(transition),
            emission: Some(EmissionIr::Table(emission)),
            learning: None,
        }
    }

    fn study_transition() -> MatrixIr {
        matrix(
            &["R1", "R2", "R3", "R4"],
            &[
                ("R1", &[0.7, 0.15, 0.01, 0.15]),
                ("R2", &[0.15, 0.7, 0.15, 0.01]),
                ("R3", &[0.01, 0.15, 0.7, 0.15]),
                ("R4", &[0.15, 0.01, 0.15, 0.7]),
            ],
        )
    }

    #[test]
    fn study_tables_pass_unchanged() {
        // Emission rows sum to 2.0 (a general object in all rooms), transition rows to 1.01.
        let e = matrix(
            &["O1", "O2", "O3", "O4"],
            &[
                ("R1", &[0.7, 0.1, 0.6, 0.6]),
                ("R2", &[0.1, 0.7, 0.6, 0.6]),
                ("R3", &[0.1, 0.1, 0.6, 0.1]),
                ("R4", &[0.1, 0.1, 0.1, 0.1]),
            ],
        );
        let mut d = Vec::new();
        let spec = check_knowledge(&prior(study_transition(), e), &mut d).expect("clean");
        assert!(d.is_empty(), "{d:?}");
        assert_eq!(spec.target, 2);
        assert_eq!(spec.initial, vec![1.0, 0.0, 0.0, 0.0]);
        assert!((spec.transition[(0, 2)] - 0.01).abs() < 1e-12);
    }

    #[test]
    fn bad_tables_are_diagnosed() {
        let t = matrix(
            &["R1", "R2", "R3", "R4"],
            &[
                ("R1", &[0.9, 0.4, 0.0, 0.0]),
                ("R2", &[0.0, 0.0, 0.0, 0.0]),
                ("R3", &[0.0, 0.5, 0.5]),
                ("R4", &[0.15, 0.01, 0.15, 0.7]),
            ],
        );
        let e = matrix(
            &["O1", "Q2"],
            &[
                ("R1", &[-0.1, 1.5]),
                ("R2", &[0.0, 0.1]),
                ("R3", &[0.0, 0.1]),
                ("R4", &[0.0, 0.1]),
            ],
        );
        let mut k = prior(t, e);
        k.target = Some(("R5".into(), sp()));
        let mut d = Vec::new();
        assert!(check_knowledge(&k, &mut d).is_none());
        let codes: Vec<_> = d.iter().map(|d| (d.code, d.severity)).collect();
        for want in [
            ("matrix-dimension", Severity::Error),
            ("bad-probability", Severity::Error),
            ("bad-probability", Severity::Warning),
            ("unknown-observation", Severity::Warning),
            ("bad-target", Severity::Error),
        ] {
            assert!(codes.contains(&want), "{want:?} not in {codes:?}");
        }
        // Row sums are not judged on a malformed matrix; a well-formed one is.
        let t = matrix(
            &["R1", "R2", "R3", "R4"],
            &[
                ("R1", &[0.9, 0.4, 0.0, 0.0]),
                ("R2", &[0.0, 0.0, 0.0, 0.0]),
                ("R3", &[0.01, 0.15, 0.7, 0.15]),
                ("R4", &[0.15, 0.01, 0.15, 0.7]),
            ],
        );
        let e = matrix(
            &["O1"],
            &[
                ("R1", &[0.1]),
                ("R2", &[0.1]),
                ("R3", &[0.1]),
                ("R4", &[0.1]),
            ],
        );
        let mut d = Vec::new();
        check_knowledge(&prior(t, e), &mut d);
        let sums: Vec<_> = d
            .iter()
            .filter(|d| d.code == "probability-row-sum")
            .map(|d| (d.severity, d.help.clone()))
            .collect();
        assert_eq!(sums.len(), 2, "{d:?}");
        assert_eq!(sums[0].0, Severity::Warning);
        assert_eq!(sums[0].1.as_deref(), Some("normalised: 0.692  0.308  0  0"));
        assert_eq!(sums[1].0, Severity::Error);
    }
}
