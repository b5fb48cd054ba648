//! The table of definitions and uses of one check session: every name the resolver
//! resolved, with the span of the use and the span of the definition it resolved to, and
//! every definition with what it is. Built once, by the resolver, as it resolves (names are
//! looked up nowhere else), and shared by `fcmsim check`'s callers: the language server's
//! go to definition, references, rename, hover and semantic tokens read it
//! ([`super::Checked::uses`]).
//!
//! NOTE: a template's body is resolved once per instance; its uses are recorded once (the
//! table is a set), pointing at the template's own definitions (its concepts, parameters and
//! ports), never at the concept of a graph that binds a port.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

use crate::diag::Span;

use super::model::{Activation, Combine, Concept, ConceptKind};
use super::units::Dim;

/// What a definition defines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DefKind {
    Constant,
    Template,
    Graph,
    World,
    Layout,
    Knowledge,
    /// A concept of a graph or template (sensor, actuator, concept, node).
    Concept,
    /// A template's parameter.
    Parameter,
    /// A template's `in`/`out` port.
    Port,
    /// A behaviour instance (`use T as name`).
    Instance,
    /// A named behaviour expression (`behaviour x = a + b`).
    Behaviour,
    Room,
    /// An object class of a world's layouts (defined where it is first named).
    Object,
    /// A name defined in a graph's scope whose kind the resolver did not settle (it failed
    /// to resolve).
    Local,
}

impl DefKind {
    pub fn noun(self) -> &'static str {
        match self {
            DefKind::Constant => "constant",
            DefKind::Template => "behaviour template",
            DefKind::Graph => "graph",
            DefKind::World => "world",
            DefKind::Layout => "layout",
            DefKind::Knowledge => "knowledge table",
            DefKind::Concept => "concept",
            DefKind::Parameter => "parameter",
            DefKind::Port => "port",
            DefKind::Instance => "behaviour instance",
            DefKind::Behaviour => "behaviour",
            DefKind::Room => "room",
            DefKind::Object => "object",
            DefKind::Local => "name",
        }
    }
}

/// One definition: the name as written where it is defined.
#[derive(Clone, Debug, PartialEq)]
pub struct Def {
    pub span: Span,
    pub name: String,
    pub kind: DefKind,
    /// What the resolver knows of it, one line (a concept's kind, unit and range; a
    /// constant's value; an instance's template), or empty.
    pub detail: String,
}

/// The finished table, sorted by span.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Uses {
    /// Every definition, by its span.
    pub defs: BTreeMap<Span, Def>,
    /// `(use, definition)`, sorted by use.
    pub uses: Vec<(Span, Span)>,
}

impl Uses {
    /// The definition of the name at `offset` of the file of `at` (a use or the definition
    /// itself), with the span of the name found there.
    pub fn at(&self, at: Span) -> Option<(Span, &Def)> {
        let inside = |s: &Span| s.file == at.file && s.start <= at.start && at.start <= s.end;
        if let Some((u, d)) = self.uses.iter().find(|(u, _)| inside(u)) {
            return self.defs.get(d).map(|def| (*u, def));
        }
        self.defs
            .iter()
            .find(|(s, _)| inside(s))
            .map(|(s, d)| (*s, d))
    }

    /// Every use of the definition at `def`, in span order.
    pub fn uses_of(&self, def: Span) -> impl Iterator<Item = Span> + '_ {
        self.uses
            .iter()
            .filter(move |(_, d)| *d == def)
            .map(|(u, _)| *u)
    }
}

/// The table while the resolver fills it.
#[derive(Debug, Default)]
pub struct Recorder {
    defs: RefCell<BTreeMap<Span, Def>>,
    uses: RefCell<BTreeSet<(Span, Span)>>,
}

impl Recorder {
    /// Records a definition; a later record of the same span with a settled kind or a detail
    /// refines it (a name `define`d first, then declared as a concept).
    pub fn def(&self, span: Span, name: &str, kind: DefKind, detail: impl Into<String>) {
        let detail = detail.into();
        let mut defs = self.defs.borrow_mut();
        match defs.get_mut(&span) {
            Some(d) => {
                if kind != DefKind::Local {
                    d.kind = kind;
                }
                if !detail.is_empty() {
                    d.detail = detail;
                }
            }
            None => {
                defs.insert(
                    span,
                    Def {
                        span,
                        name: name.to_string(),
                        kind,
                        detail,
                    },
                );
            }
        }
    }

    /// The kind recorded for the definition at `span`, if any.
    pub fn kind(&self, span: Span) -> Option<DefKind> {
        self.defs.borrow().get(&span).map(|d| d.kind)
    }

    /// Records that the name at `at` resolved to the definition at `def`.
    pub fn use_of(&self, at: Span, def: Span) {
        if at != def {
            self.uses.borrow_mut().insert((at, def));
        }
    }

    pub fn finish(self) -> Uses {
        let defs = self.defs.into_inner();
        // A use of a name the table holds no definition for (never happens by construction,
        // but a dangling use would break rename) is dropped.
        let uses = self
            .uses
            .into_inner()
            .into_iter()
            .filter(|(_, d)| defs.contains_key(d))
            .collect();
        Uses { defs, uses }
    }
}

/// One line on a concept: where its value comes from, its unit and range, and (for a concept
/// of edges) how it combines and activates.
pub fn describe_concept(c: &Concept, dim: Dim) -> String {
    let source = match &c.kind {
        ConceptKind::Sensor(_) | ConceptKind::Stream(_) => format!(
            "sensor: read from `{}` each tick",
            c.kind.binding().map(|b| b.name()).unwrap_or_default()
        ),
        ConceptKind::Wheel(_) | ConceptKind::Broadcast => format!(
            "actuator: drives `{}` from its incoming edges",
            c.kind.binding().map(|b| b.name()).unwrap_or_default()
        ),
        ConceptKind::Intermediate => {
            let combine = match c.combine {
                Combine::Sum => "sum",
                Combine::Max => "max",
                Combine::Min => "min",
            };
            let act = match c.activation {
                Activation::Linear => "linear".to_string(),
                Activation::Sigmoid(l) => format!("sigmoid({l})"),
                Activation::Tanh(l) => format!("tanh({l})"),
                Activation::Bivalent => "bivalent".to_string(),
                Activation::Trivalent => "trivalent".to_string(),
                Activation::Threshold(t) => format!("threshold({t})"),
            };
            format!("concept: the {combine} of its incoming edges, activation {act}")
        }
        ConceptKind::Small(n) => n.describe(),
        ConceptKind::Knowledge(n) => n.describe(),
        ConceptKind::Output { kind, output, .. } => {
            let sig = kind.signature();
            match sig.outputs.get(*output as usize) {
                Some(o) => format!("an output of a `{}` node: {}", sig.call, o.doc),
                // Not the signature's: a phase of its call (`timer`).
                None => format!(
                    "{} phase: 1 while its {} is in it",
                    sig.keyword, sig.keyword
                ),
            }
        }
    };
    let bias = if c.bias != 0.0 {
        format!(", bias {}", c.bias)
    } else {
        String::new()
    };
    format!(
        "{source}; unit {dim}; range [{}, {}]{bias}",
        c.range.0, c.range.1
    )
}
