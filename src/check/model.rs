//! The checked model: what `check` hands to `compile`. Names are resolved, templates are
//! instantiated, units are normalised to SI and gone, every id is valid.
//!
//! A model exists only for sources without errors; it is a faithful description of the
//! controller, not yet an evaluation order (that is `compile`'s job).

use crate::math::Real;

// The vocabulary lives in the node catalogue; re-exported so that a model reads whole.
pub use crate::nodes::{
    Binding, Dominate, Exchange, GatewayRule, HmmNode, Kind, KnowledgeConcept, KnowledgeOutput,
    LandmarkNode, LandmarkOutput, Review, SensorDevice, Side, SmallConcept, StreamDevice,
};
// The small kinds' concepts, each defined in its kind's file, and the ids and operands they
// name (a concept's index in [`GraphModel::concepts`], a value fixed or read from a concept).
pub use crate::nodes::{
    counter::CounterNode,
    latch::LatchNode,
    random::{RandomNode, Resample},
    slot::{ConceptId, Operand},
    timer::TimerNode,
};

/// Index of a behaviour instance in [`GraphModel::instances`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct InstanceId(pub u32);

/// Byte range in a source file, kept so that `fcmsim plan` and runtime errors can point back.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Origin {
    /// Index into the loaded file list of the check session.
    pub file: u32,
    pub start: u32,
    pub end: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpdateRule {
    FeedForward,
    Kosko { epsilon: Real, iterations: u32 },
    ModifiedKosko { epsilon: Real, iterations: u32 },
    Rescaled { epsilon: Real, iterations: u32 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    Linear,
    Sigmoid(Real),
    Tanh(Real),
    Bivalent,
    Trivalent,
    Threshold(Real),
}

impl Activation {
    /// The value of the activation at `x`, before clamping to the concept's range (a NaN gives
    /// NaN for linear, sigmoid and tanh, 0 for the others).
    #[inline(always)]
    pub fn apply(self, x: Real) -> Real {
        match self {
            Activation::Linear => x,
            Activation::Sigmoid(l) => 1.0 / (1.0 + crate::math::exp(-l * x)),
            Activation::Tanh(l) => crate::math::tanh(l * x),
            Activation::Bivalent => (x > 0.0) as u8 as Real,
            Activation::Trivalent => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Activation::Threshold(t) => (x >= t) as u8 as Real,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    Sum,
    Max,
    Min,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ConceptKind {
    Sensor(SensorDevice),
    Stream(StreamDevice),
    Wheel(Side),
    Broadcast,
    /// Ordinary concept: value from its incoming edges.
    Intermediate,
    /// A small node kind's concept (`timer`, `random`, `latch`, `counter`), each defined in
    /// its kind's file.
    Small(SmallConcept),
    /// A knowledge kind's concept (`hmm`, `landmarks`), each defined in its kind's file.
    Knowledge(KnowledgeConcept),
    /// Output `output` of the node `node` of kind `kind`, reached as `node.NAME`: for a kind
    /// with an [`ArgType::Phases`](crate::nodes::ArgType::Phases) argument (`timer`), 1
    /// while in phase `output`; else its signature's output `output` (`room.confidence`).
    Output {
        node: ConceptId,
        kind: Kind,
        output: u32,
    },
}

impl ConceptKind {
    /// A node's kind and how many outputs `x.NAME` it has (`None`: not a node).
    pub fn node(&self) -> Option<(Kind, usize)> {
        Some(match self {
            ConceptKind::Small(n) => (n.kind(), n.outputs()),
            ConceptKind::Knowledge(n) => (n.kind(), n.kind().signature().outputs.len()),
            _ => return None,
        })
    }

    /// The device the concept binds, if it is a sensor, stream or actuator.
    pub fn binding(&self) -> Option<Binding> {
        Some(match *self {
            ConceptKind::Sensor(d) => Binding::Sensor(d),
            ConceptKind::Stream(d) => Binding::Stream(d),
            ConceptKind::Wheel(s) => Binding::Wheel(s),
            ConceptKind::Broadcast => Binding::Broadcast,
            _ => return None,
        })
    }

    /// The broadcast actuator a knowledge node sends through, if any.
    pub fn radio(&self) -> Option<ConceptId> {
        match self {
            ConceptKind::Knowledge(n) => n.radio(),
            _ => None,
        }
    }

    /// Appends the concepts this kind reads besides its edges (operands, device inputs, the
    /// node behind an output) to `out`, in a fixed order.
    pub fn inputs(&self, out: &mut Vec<ConceptId>) {
        match self {
            ConceptKind::Small(n) => n.inputs(out),
            ConceptKind::Knowledge(n) => n.inputs(out),
            ConceptKind::Output { node, .. } => out.push(*node),
            _ => {}
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Concept {
    /// Qualified name: `left_front`, `avoid.x`, `pace.turn`.
    pub name: String,
    pub kind: ConceptKind,
    /// Value range (SI units); values are clamped to it.
    pub range: (Real, Real),
    pub activation: Activation,
    pub combine: Combine,
    /// Constant term (ungated; gated biases of instances are edges from [`GraphModel::one`]).
    pub bias: Real,
    /// The behaviour instance that declared the concept, if any.
    pub owner: Option<InstanceId>,
    pub origin: Origin,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    pub from: ConceptId,
    pub to: ConceptId,
    pub weight: Real,
    /// Reads `from`'s value of the previous tick.
    pub delayed: bool,
    /// The instance whose body wrote the edge. Edges into actuators with an owner are gated by
    /// selection; edges with no owner always drive.
    pub owner: Option<InstanceId>,
    pub origin: Origin,
}

/// A behaviour instance (`use T(...) as name`).
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    pub name: String,
    pub template: String,
    /// The instance this one was instantiated inside (templates may `use` templates).
    pub parent: Option<InstanceId>,
    pub origin: Origin,
}

/// A behaviour expression, as written in `behaviour x = ...` and `select { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub enum BehaviourExpr {
    Instance(InstanceId),
    /// `a + b + ...`: all enabled together.
    Sum(Vec<BehaviourExpr>),
    /// Priority order, first highest.
    Select(Vec<SelectEntry>),
}

impl BehaviourExpr {
    /// Appends the concepts of every `when` condition in this expression to `out`, depth
    /// first, in source order.
    pub fn conditions(&self, out: &mut Vec<ConceptId>) {
        match self {
            BehaviourExpr::Instance(_) => {}
            BehaviourExpr::Sum(parts) => parts.iter().for_each(|p| p.conditions(out)),
            BehaviourExpr::Select(entries) => {
                for s in entries {
                    if let Condition::When { concept, .. } = s.when {
                        out.push(concept);
                    }
                    s.behaviour.conditions(out);
                }
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct SelectEntry {
    pub behaviour: BehaviourExpr,
    pub when: Condition,
    /// Name shown in traces (`escape`, `detailed_search`).
    pub label: String,
    pub origin: Origin,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Condition {
    Always,
    /// Holds when the concept's value is above 0.5 (or not, when `negate`).
    When {
        concept: ConceptId,
        negate: bool,
    },
}

impl GraphModel {
    /// The same-tick dependency graph: `succ[a]` holds `b` for every non-delayed edge
    /// `a -> b` (in edge order), then for every concept `b` that reads `a` besides its edges
    /// ([`ConceptKind::inputs`]). The one graph behind the feedforward-cycle lint and the
    /// compiler's evaluation order. Ids out of range are skipped (the compiler reports them).
    pub fn dependencies(&self) -> Vec<Vec<u32>> {
        let n = self.concepts.len();
        let mut succ: Vec<Vec<u32>> = vec![Vec::new(); n];
        for e in &self.edges {
            if !e.delayed
                && (e.to.0 as usize) < n
                && let Some(s) = succ.get_mut(e.from.0 as usize)
            {
                s.push(e.to.0);
            }
        }
        let mut deps = Vec::new();
        for (i, c) in self.concepts.iter().enumerate() {
            deps.clear();
            c.kind.inputs(&mut deps);
            for d in &deps {
                if let Some(s) = succ.get_mut(d.0 as usize) {
                    s.push(i as u32);
                }
            }
        }
        succ
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct GraphModel {
    pub name: String,
    pub update: UpdateRule,
    pub concepts: Vec<Concept>,
    pub edges: Vec<Edge>,
    pub instances: Vec<Instance>,
    /// The graph's top-level `select` blocks (usually one).
    pub drivers: Vec<BehaviourExpr>,
    /// A constant-1 concept: a gated bias `bias x : b` inside an instance becomes the edge
    /// `one -> x : b` owned by that instance.
    pub one: ConceptId,
}
