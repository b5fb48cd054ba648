//! Lowering a checked [`GraphModel`] to a flat evaluation [`Plan`]: nodes in evaluation order,
//! incoming edges in CSR form, stateful slots and the compiled selection (gate) program.
//!
//! NOTE: plan nodes are numbered in evaluation order ([`NodeId`]), not in model order
//! ([`ConceptId`]), so that the evaluator walks the value buffer (node by node for
//! feedforward plans, robot by robot for iterative rules) front to back and the edge arrays
//! are read sequentially. [`Plan::node_of`] maps model ids to plan ids.

use crate::check::model::{
    Activation, Combine, ConceptId, ConceptKind, Exchange, GraphModel, InstanceId, KnowledgeOutput,
    LandmarkOutput, Operand, Resample, SensorDevice, Side, StreamDevice, UpdateRule,
};
use crate::compile::gate::GateBuilder;
use crate::compile::order::{kind_check, topo_order, validate};
use crate::knowledge::landmarks::LandmarkConfig;
// The selection program and its table, split out; re-exported where they always were.
pub use crate::compile::gate::{Gate, GateOp, GateTable, run_gate_program};
use crate::math::{Real, TICK_SECONDS};
use crate::nodes::Binding;

/// Index of a node in [`Plan::nodes`] (its position in the evaluation order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(pub u32);

/// Index of an edge in [`Plan::edges`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EdgeId(pub u32);

/// Index of a gate in [`Plan::gates`]: one (instance, actuator) pair whose edges selection
/// switches on or off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GateId(pub u16);

impl GateId {
    /// Marks an edge that always drives (no owner, or not into an actuator).
    pub const NONE: GateId = GateId(u16::MAX);
}

/// Index of a stateful slot inside the slot table of its kind (timers, randoms, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SlotId(pub u32);

/// Index of an actuator in [`Plan::actuators`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ActuatorId(pub u16);

/// Index of a top-level selection entry in [`Plan::behaviours`] (what traces record).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BehaviourId(pub u16);

/// Why a model cannot be compiled. The checker rejects most of these first; the compiler
/// still never panics on a model it is handed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CompileError {
    #[error("feedforward cycle without a delayed edge: {}", .concepts.join(" -> "))]
    FeedForwardCycle {
        /// The concepts on the cycle, in edge order, the first repeated at the end.
        /// `<select>` stands for a selection condition feeding the actuators it gates.
        concepts: Vec<String>,
    },
    #[error("{what} refers to {id}, but the model has only {len}")]
    BadId { what: String, id: u32, len: usize },
    #[error("concept `{concept}` binds {device}, which does not exist")]
    BadDevice { concept: String, device: String },
    #[error("actuators `{first}` and `{second}` both bind {device}")]
    DuplicateActuator {
        first: String,
        second: String,
        device: String,
    },
    #[error("edge `{from}` -> `{to}` writes into a concept whose value is not computed from edges")]
    EdgeIntoSource { from: String, to: String },
    #[error("timer `{timer}` has no phase")]
    EmptyTimer { timer: String },
    #[error("`{concept}` is not a {expected}")]
    WrongKind { concept: String, expected: String },
    #[error("the model is too large: {what}")]
    TooLarge { what: String },
}

/// What a node is and where its value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeKind {
    /// A numeric sensor (`proximity(i)`, `on_target`, ...), read from the frame by the
    /// device catalogue (analogue readings clamped to the range).
    Sensor(SensorDevice),
    /// A stream concept; its value is the number of items this tick (sightings, messages),
    /// 0 for odometry.
    Stream(StreamDevice),
    /// The model's constant-1 concept.
    One,
    /// Value from incoming edges (intermediate concepts and actuators).
    Computed,
    /// A timer; its value is the index of its current phase.
    Timer(SlotId),
    /// 1 while the timer is in `phase`.
    TimerPhase {
        timer: SlotId,
        phase: u32,
    },
    Random(SlotId),
    Latch(SlotId),
    Counter(SlotId),
    /// A knowledge (HMM) node; its value is its confidence.
    Knowledge(SlotId),
    KnowledgeOut {
        node: SlotId,
        output: KnowledgeOutput,
    },
    /// A landmark node (section 8, item 7); its value is its step length.
    Landmarks(SlotId),
    LandmarkOut {
        node: SlotId,
        output: LandmarkOutput,
    },
}

impl NodeKind {
    /// Whether the node's value is computed from its incoming edges.
    pub fn is_computed(self) -> bool {
        matches!(self, NodeKind::Computed)
    }
    /// Whether the node's value is read from the sensor frame.
    pub fn is_source(self) -> bool {
        matches!(self, NodeKind::Sensor(_) | NodeKind::Stream(_))
    }
    /// Whether the node holds a stateful slot updated once per tick.
    pub fn is_stateful(self) -> bool {
        matches!(
            self,
            NodeKind::Timer(_)
                | NodeKind::Random(_)
                | NodeKind::Latch(_)
                | NodeKind::Counter(_)
                | NodeKind::Knowledge(_)
                | NodeKind::Landmarks(_)
        )
    }
}

/// Hot per-node data, read every tick for every robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanNode {
    pub kind: NodeKind,
    pub activation: Activation,
    pub combine: Combine,
    pub bias: Real,
    /// Lower and upper clamp.
    pub lo: Real,
    pub hi: Real,
    /// Incoming edges: `edges[edge_start..edge_end]`.
    pub edge_start: u32,
    pub edge_end: u32,
    /// Some incoming edge is gated by selection.
    pub gated: bool,
    /// Some incoming edge is delayed.
    pub delayed: bool,
}

/// Cold per-node data for display and tracing.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeInfo {
    pub name: String,
    pub concept: ConceptId,
    pub owner: Option<InstanceId>,
    /// The model's kind, kept for display.
    pub model_kind: ConceptKind,
}

/// One incoming edge of a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanEdge {
    pub from: NodeId,
    pub weight: Real,
    /// Reads `from`'s value of the previous tick.
    pub delayed: bool,
    /// [`GateId::NONE`] when the edge always drives.
    pub gate: GateId,
}

/// A fixed value or a node's value, read when needed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanOperand {
    Const(Real),
    Node(NodeId),
}

#[derive(Clone, Debug, PartialEq)]
pub struct TimerSlot {
    pub node: NodeId,
    /// Phase names and durations in seconds.
    pub phases: Vec<(String, PlanOperand)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomSlot {
    pub node: NodeId,
    pub lo: PlanOperand,
    pub hi: PlanOperand,
    /// Ticks between draws, at least 1.
    pub period: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatchSlot {
    pub node: NodeId,
    pub set: NodeId,
    pub reset: Option<NodeId>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CounterSlot {
    pub node: NodeId,
    pub input: NodeId,
    pub reset: Option<NodeId>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnowledgeSlot {
    pub node: NodeId,
    pub learn: bool,
    pub exchange: Exchange,
    pub sightings: NodeId,
    pub on_target: Option<NodeId>,
    pub on_gateway: Option<NodeId>,
    pub messages: Option<NodeId>,
    /// The broadcast actuator the node's messages leave through.
    pub radio: Option<NodeId>,
}

/// A landmark node's configuration and inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkSlot {
    pub node: NodeId,
    pub config: LandmarkConfig,
    pub sightings: NodeId,
    pub odometry: NodeId,
    pub on_target: Option<NodeId>,
    pub messages: Option<NodeId>,
    /// The broadcast actuator the node's messages leave through.
    pub radio: Option<NodeId>,
    pub turn: Option<NodeId>,
}

/// What an actuator drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorKind {
    Wheel(Side),
    Broadcast,
}

impl ActuatorKind {
    /// The device binding, for names.
    pub fn binding(self) -> Binding {
        match self {
            ActuatorKind::Wheel(s) => Binding::Wheel(s),
            ActuatorKind::Broadcast => Binding::Broadcast,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Actuator {
    pub node: NodeId,
    pub kind: ActuatorKind,
}

/// A compiled controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub name: String,
    pub update: UpdateRule,
    /// Nodes in evaluation order.
    pub nodes: Vec<PlanNode>,
    pub info: Vec<NodeInfo>,
    /// `node_of[concept]`: the plan node of a model concept.
    pub node_of: Vec<NodeId>,
    pub edges: Vec<PlanEdge>,
    /// Feedforward: the gate program runs before node `gate_at` (all selection conditions
    /// come earlier, all actuators later). Iterative rules run it before every round.
    pub gate_at: u32,
    pub actuators: Vec<Actuator>,
    pub gates: Vec<Gate>,
    pub program: Vec<GateOp>,
    /// The gate program tabulated over its conditions, when there are few enough.
    pub gate_table: Option<GateTable>,
    /// Labels of the top-level selection entries, in order.
    pub behaviours: Vec<String>,
    /// Instance names, by [`InstanceId`].
    pub instances: Vec<String>,
    pub timers: Vec<TimerSlot>,
    pub randoms: Vec<RandomSlot>,
    pub latches: Vec<LatchSlot>,
    pub counters: Vec<CounterSlot>,
    pub knowledge: Vec<KnowledgeSlot>,
    pub landmarks: Vec<LandmarkSlot>,
    /// The left and right wheels, if bound.
    pub left: Option<NodeId>,
    pub right: Option<NodeId>,
}

impl Plan {
    /// Number of nodes (values per robot).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    /// Whether the plan has no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
    /// The plan node of a model concept.
    pub fn node(&self, concept: ConceptId) -> NodeId {
        self.node_of[concept.0 as usize]
    }
    /// The node named `name`, if any.
    pub fn find(&self, name: &str) -> Option<NodeId> {
        self.info
            .iter()
            .position(|i| i.name == name)
            .map(|i| NodeId(i as u32))
    }
    /// Incoming edges of `node`.
    pub fn incoming(&self, node: NodeId) -> &[PlanEdge] {
        let n = &self.nodes[node.0 as usize];
        &self.edges[n.edge_start as usize..n.edge_end as usize]
    }
    /// Name of `node`.
    pub fn name(&self, node: NodeId) -> &str {
        &self.info[node.0 as usize].name
    }
}

/// Ticks in `seconds`, rounded, at least one.
pub fn seconds_to_ticks(seconds: Real) -> u32 {
    let t = (seconds / TICK_SECONDS).round();
    if t.is_nan() || t < 1.0 {
        1
    } else if t > u32::MAX as Real {
        u32::MAX
    } else {
        t as u32
    }
}

/// Compiles a checked model into a plan.
pub fn compile(model: &GraphModel) -> Result<Plan, CompileError> {
    validate(model)?;
    let n = model.concepts.len();
    if n >= u32::MAX as usize / 2 || model.edges.len() >= u32::MAX as usize / 2 {
        return Err(CompileError::TooLarge {
            what: "too many concepts or edges".into(),
        });
    }
    let names = |c: ConceptId| model.concepts[c.0 as usize].name.clone();

    // Stateful references must point at the right kinds.
    for c in &model.concepts {
        match &c.kind {
            ConceptKind::TimerPhase { timer, phase } => {
                let ok = matches!(&model.concepts[timer.0 as usize].kind,
                    ConceptKind::Timer { phases } if (*phase as usize) < phases.len());
                kind_check(model, *timer, ok, "timer with that phase")?;
            }
            ConceptKind::KnowledgeOut { node, .. } => {
                let ok = matches!(
                    model.concepts[node.0 as usize].kind,
                    ConceptKind::Knowledge(_)
                );
                kind_check(model, *node, ok, "knowledge concept")?;
            }
            ConceptKind::Knowledge(h) => {
                if let Some(r) = h.radio {
                    let ok = matches!(model.concepts[r.0 as usize].kind, ConceptKind::Broadcast);
                    kind_check(model, r, ok, "broadcast actuator")?;
                }
            }
            ConceptKind::LandmarkOut { node, .. } => {
                let ok = matches!(
                    model.concepts[node.0 as usize].kind,
                    ConceptKind::Landmarks(_)
                );
                kind_check(model, *node, ok, "landmark concept")?;
            }
            ConceptKind::Landmarks(m) => {
                if let Some(r) = m.radio {
                    let ok = matches!(model.concepts[r.0 as usize].kind, ConceptKind::Broadcast);
                    kind_check(model, r, ok, "broadcast actuator")?;
                }
            }
            _ => {}
        }
    }

    // Edges may only write into concepts computed from edges.
    for e in &model.edges {
        let to = &model.concepts[e.to.0 as usize];
        let computed = e.to != model.one
            && matches!(
                to.kind,
                ConceptKind::Intermediate | ConceptKind::Wheel(_) | ConceptKind::Broadcast
            );
        if !computed {
            return Err(CompileError::EdgeIntoSource {
                from: names(e.from),
                to: names(e.to),
            });
        }
    }

    // Actuators (model order) and duplicate bindings.
    let mut act_concepts: Vec<(ConceptId, ActuatorKind)> = Vec::new();
    for (i, c) in model.concepts.iter().enumerate() {
        let kind = match c.kind {
            ConceptKind::Wheel(s) => ActuatorKind::Wheel(s),
            ConceptKind::Broadcast => ActuatorKind::Broadcast,
            _ => continue,
        };
        if let Some((prev, _)) = act_concepts.iter().find(|(_, k)| *k == kind) {
            return Err(CompileError::DuplicateActuator {
                first: names(*prev),
                second: c.name.clone(),
                device: kind.binding().name(),
            });
        }
        act_concepts.push((ConceptId(i as u32), kind));
    }
    if act_concepts.len() >= u16::MAX as usize {
        return Err(CompileError::TooLarge {
            what: "too many actuators".into(),
        });
    }

    // Selection conditions (gate dependencies).
    let mut conditions = Vec::new();
    for d in &model.drivers {
        d.conditions(&mut conditions);
    }

    let order = match model.update {
        UpdateRule::FeedForward => topo_order(model, &conditions, &act_concepts)?,
        // Iterative rules update synchronously: any order works, cycles are the point.
        _ => (0..=n as u32).collect(),
    };
    // `order` holds concept ids and the pseudo-node `n` (the gate program).
    let gate_pos = order.iter().position(|&c| c as usize == n).unwrap_or(0);
    let mut node_of = vec![NodeId(0); n];
    let mut concept_at = Vec::with_capacity(n);
    for &c in &order {
        if (c as usize) < n {
            node_of[c as usize] = NodeId(concept_at.len() as u32);
            concept_at.push(ConceptId(c));
        }
    }
    let gate_at = order[..gate_pos]
        .iter()
        .filter(|&&c| (c as usize) < n)
        .count() as u32;
    let nd = |c: ConceptId| node_of[c.0 as usize];
    let op = |o: &Operand| match *o {
        Operand::Const(v) => PlanOperand::Const(v),
        Operand::Concept(c) => PlanOperand::Node(nd(c)),
    };

    let actuators: Vec<Actuator> = act_concepts
        .iter()
        .map(|&(c, kind)| Actuator { node: nd(c), kind })
        .collect();
    let actuator_of = |c: ConceptId| {
        act_concepts
            .iter()
            .position(|&(a, _)| a == c)
            .map(|i| ActuatorId(i as u16))
    };

    // Gates: one per (owner instance, actuator) with at least one edge.
    let mut gates: Vec<Gate> = Vec::new();
    let mut edge_gate = vec![GateId::NONE; model.edges.len()];
    for (i, e) in model.edges.iter().enumerate() {
        let (Some(owner), Some(act)) = (e.owner, actuator_of(e.to)) else {
            continue;
        };
        let g = Gate {
            instance: owner,
            actuator: act,
        };
        let id = match gates.iter().position(|x| *x == g) {
            Some(p) => p,
            None => {
                gates.push(g);
                gates.len() - 1
            }
        };
        if id >= GateId::NONE.0 as usize {
            return Err(CompileError::TooLarge {
                what: "too many gated (instance, actuator) pairs".into(),
            });
        }
        edge_gate[i] = GateId(id as u16);
    }

    // Nodes and CSR edges in evaluation order.
    let mut by_target: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, e) in model.edges.iter().enumerate() {
        by_target[e.to.0 as usize].push(i);
    }
    let mut timers = Vec::new();
    let mut randoms = Vec::new();
    let mut latches = Vec::new();
    let mut counters = Vec::new();
    let mut knowledge = Vec::new();
    let mut timer_slot = vec![SlotId(u32::MAX); n];
    let mut knowledge_slot = vec![SlotId(u32::MAX); n];
    let mut landmarks = Vec::new();
    let mut landmark_slot = vec![SlotId(u32::MAX); n];
    // Slots are numbered in evaluation order so that random draws follow it.
    for (pos, &c) in concept_at.iter().enumerate() {
        let node = NodeId(pos as u32);
        match &model.concepts[c.0 as usize].kind {
            ConceptKind::Timer { phases } => {
                timer_slot[c.0 as usize] = SlotId(timers.len() as u32);
                timers.push(TimerSlot {
                    node,
                    phases: phases.iter().map(|(p, d)| (p.clone(), op(d))).collect(),
                });
            }
            ConceptKind::Knowledge(h) => {
                knowledge_slot[c.0 as usize] = SlotId(knowledge.len() as u32);
                knowledge.push(KnowledgeSlot {
                    node,
                    learn: h.learn,
                    exchange: h.exchange,
                    sightings: nd(h.sightings),
                    on_target: h.on_target.map(nd),
                    on_gateway: h.on_gateway.map(nd),
                    messages: h.messages.map(nd),
                    radio: h.radio.map(nd),
                });
            }
            ConceptKind::Landmarks(m) => {
                landmark_slot[c.0 as usize] = SlotId(landmarks.len() as u32);
                landmarks.push(LandmarkSlot {
                    node,
                    config: LandmarkConfig {
                        threshold: m.threshold,
                        belief: m.belief,
                        dominate: m.dominate,
                        record: m.record,
                        hops: m.hops,
                        near_step: m.near_step,
                        far_step: m.far_step,
                        unclear_step: m.unclear_step,
                        share: m.radio.is_some(),
                    },
                    sightings: nd(m.sightings),
                    odometry: nd(m.odometry),
                    on_target: m.on_target.map(nd),
                    messages: m.messages.map(nd),
                    radio: m.radio.map(nd),
                    turn: m.turn.map(nd),
                });
            }
            _ => {}
        }
    }
    let mut nodes = Vec::with_capacity(n);
    let mut info = Vec::with_capacity(n);
    let mut edges = Vec::with_capacity(model.edges.len());
    for (pos, &c) in concept_at.iter().enumerate() {
        let node = NodeId(pos as u32);
        let concept = &model.concepts[c.0 as usize];
        let kind = if c == model.one {
            NodeKind::One
        } else {
            match &concept.kind {
                ConceptKind::Sensor(d) => NodeKind::Sensor(*d),
                ConceptKind::Stream(s) => NodeKind::Stream(*s),
                ConceptKind::Wheel(_) | ConceptKind::Broadcast | ConceptKind::Intermediate => {
                    NodeKind::Computed
                }
                ConceptKind::Timer { .. } => NodeKind::Timer(timer_slot[c.0 as usize]),
                ConceptKind::TimerPhase { timer, phase } => NodeKind::TimerPhase {
                    timer: timer_slot[timer.0 as usize],
                    phase: *phase,
                },
                ConceptKind::Random { lo, hi, resample } => {
                    randoms.push(RandomSlot {
                        node,
                        lo: op(lo),
                        hi: op(hi),
                        period: match *resample {
                            Resample::EveryTick => 1,
                            Resample::Every(s) => seconds_to_ticks(s),
                        },
                    });
                    NodeKind::Random(SlotId(randoms.len() as u32 - 1))
                }
                ConceptKind::Latch { set, reset } => {
                    latches.push(LatchSlot {
                        node,
                        set: nd(*set),
                        reset: reset.map(nd),
                    });
                    NodeKind::Latch(SlotId(latches.len() as u32 - 1))
                }
                ConceptKind::Counter { input, reset } => {
                    counters.push(CounterSlot {
                        node,
                        input: nd(*input),
                        reset: reset.map(nd),
                    });
                    NodeKind::Counter(SlotId(counters.len() as u32 - 1))
                }
                ConceptKind::Knowledge(_) => NodeKind::Knowledge(knowledge_slot[c.0 as usize]),
                ConceptKind::KnowledgeOut { node: k, output } => NodeKind::KnowledgeOut {
                    node: knowledge_slot[k.0 as usize],
                    output: *output,
                },
                ConceptKind::Landmarks(_) => NodeKind::Landmarks(landmark_slot[c.0 as usize]),
                ConceptKind::LandmarkOut { node: k, output } => NodeKind::LandmarkOut {
                    node: landmark_slot[k.0 as usize],
                    output: *output,
                },
            }
        };
        let edge_start = edges.len() as u32;
        for &ei in &by_target[c.0 as usize] {
            let e = &model.edges[ei];
            edges.push(PlanEdge {
                from: nd(e.from),
                weight: e.weight,
                delayed: e.delayed,
                gate: edge_gate[ei],
            });
        }
        let (lo, hi) = if concept.range.0 <= concept.range.1 {
            concept.range
        } else {
            (concept.range.1, concept.range.0)
        };
        nodes.push(PlanNode {
            kind,
            activation: concept.activation,
            combine: concept.combine,
            bias: concept.bias,
            lo,
            hi,
            edge_start,
            edge_end: edges.len() as u32,
            gated: edges[edge_start as usize..]
                .iter()
                .any(|e: &PlanEdge| e.gate != GateId::NONE),
            delayed: edges[edge_start as usize..]
                .iter()
                .any(|e: &PlanEdge| e.delayed),
        });
        info.push(NodeInfo {
            name: concept.name.clone(),
            concept: c,
            owner: concept.owner,
            model_kind: concept.kind.clone(),
        });
    }

    // Gate program.
    let mut builder = GateBuilder {
        model,
        gates: &gates,
        node_of: &node_of,
        program: Vec::new(),
        behaviours: Vec::new(),
    };
    builder.build(actuators.len())?;
    let GateBuilder {
        program,
        behaviours,
        ..
    } = builder;
    let gate_table = GateTable::build(&program, gates.len(), actuators.len());

    let wheel = |side| {
        actuators
            .iter()
            .find(|a| a.kind == ActuatorKind::Wheel(side))
            .map(|a| a.node)
    };
    Ok(Plan {
        name: model.name.clone(),
        update: model.update,
        left: wheel(Side::Left),
        right: wheel(Side::Right),
        nodes,
        info,
        node_of,
        edges,
        gate_at,
        actuators,
        gates,
        program,
        gate_table,
        behaviours,
        instances: model.instances.iter().map(|i| i.name.clone()).collect(),
        timers,
        randoms,
        latches,
        counters,
        knowledge,
        landmarks,
    })
}
