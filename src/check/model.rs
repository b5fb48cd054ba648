//! The checked model: what `check` hands to `compile`. Names are resolved, templates are
//! instantiated, units are normalised to SI and gone, every id is valid.
//!
//! A model exists only for sources without errors; it is a faithful description of the
//! controller, not yet an evaluation order (that is `compile`'s job).

use crate::math::Real;

// The vocabulary lives in the node catalogue; re-exported so that a model reads whole.
pub use crate::nodes::{
    Binding, Dominate, Exchange, KnowledgeOutput, LandmarkOutput, Review, SensorDevice, Side,
    SmallConcept, StreamDevice,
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

/// The Room Confidence node (an HMM forward filter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HmmNode {
    /// Section 6 learning: label objects seen in the target room after finding the target.
    pub learn: bool,
    pub exchange: Exchange,
    pub sightings: ConceptId,
    pub on_target: Option<ConceptId>,
    pub on_gateway: Option<ConceptId>,
    pub messages: Option<ConceptId>,
    pub radio: Option<ConceptId>,
}

/// The semantic landmark labelling node (study section 8, item 7), `landmarks(...)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkNode {
    /// Labelling distance, m.
    pub threshold: Real,
    /// Abandon a description beyond this distance from where it was got, m.
    pub belief: Real,
    pub dominate: Dominate,
    /// Which robots label the landmarks they remember on reaching the target.
    pub review: Review,
    /// Remember, label and recognise landmarks; `false` is the random-walk baseline (which
    /// keeps descriptions, hop-counts and the neighbour heading term).
    pub record: bool,
    /// Hop-count of a robot on the target.
    pub hops: u8,
    /// Step lengths (s) by description: near, far, unclear.
    pub near_step: Real,
    pub far_step: Real,
    pub unclear_step: Real,
    pub sightings: ConceptId,
    pub odometry: ConceptId,
    pub on_target: Option<ConceptId>,
    pub messages: Option<ConceptId>,
    pub radio: Option<ConceptId>,
    /// Rising edge: choose a new heading.
    pub turn: Option<ConceptId>,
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
    /// 1 while `timer` is in phase `phase`.
    TimerPhase {
        timer: ConceptId,
        phase: u32,
    },
    Knowledge(HmmNode),
    KnowledgeOut {
        node: ConceptId,
        output: KnowledgeOutput,
    },
    Landmarks(LandmarkNode),
    LandmarkOut {
        node: ConceptId,
        output: LandmarkOutput,
    },
}

impl ConceptKind {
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
            ConceptKind::Knowledge(h) => h.radio,
            ConceptKind::Landmarks(m) => m.radio,
            _ => None,
        }
    }

    /// Appends the concepts this kind reads besides its edges (operands, device inputs, the
    /// node behind an output) to `out`, in a fixed order.
    pub fn inputs(&self, out: &mut Vec<ConceptId>) {
        match self {
            ConceptKind::Small(n) => n.inputs(out),
            ConceptKind::TimerPhase { timer, .. } => out.push(*timer),
            ConceptKind::Knowledge(h) => {
                out.push(h.sightings);
                out.extend(h.on_target);
                out.extend(h.on_gateway);
                out.extend(h.messages);
            }
            ConceptKind::KnowledgeOut { node, .. } => out.push(*node),
            ConceptKind::Landmarks(m) => {
                out.push(m.sightings);
                out.push(m.odometry);
                out.extend(m.on_target);
                out.extend(m.messages);
                out.extend(m.turn);
            }
            ConceptKind::LandmarkOut { node, .. } => out.push(*node),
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
            if !e.delayed && (e.to.0 as usize) < n {
                if let Some(s) = succ.get_mut(e.from.0 as usize) {
                    s.push(e.to.0);
                }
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
