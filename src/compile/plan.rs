//! Lowering a checked [`GraphModel`] to a flat evaluation [`Plan`]: nodes in evaluation order,
//! incoming edges in CSR form, stateful slots and the compiled selection (gate) program.
//!
//! NOTE: plan nodes are numbered in evaluation order ([`NodeId`]), not in model order
//! ([`ConceptId`]), so that the evaluator walks the value buffer (node by node for
//! feedforward plans, robot by robot for iterative rules) front to back and the edge arrays
//! are read sequentially. [`Plan::node_of`] maps model ids to plan ids.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::check::model::{
    Activation, BehaviourExpr, Combine, ConceptId, ConceptKind, Condition, Exchange, GraphModel,
    InstanceId, KnowledgeOutput, LandmarkOutput, Operand, Resample, SensorDevice, Side,
    StreamDevice, UpdateRule,
};
use crate::knowledge::landmarks::LandmarkConfig;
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

/// A gate: the edges owned by `instance` into `actuator`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Gate {
    pub instance: InstanceId,
    pub actuator: ActuatorId,
}

/// One instruction of the gate program, run per robot with a program counter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GateOp {
    /// Start of an actuator's section: nothing enabled, no winner.
    Begin(ActuatorId),
    /// Continue at `target` unless `node`'s value > 0.5 (inverted when `negate`).
    JumpUnless {
        node: NodeId,
        negate: bool,
        target: u32,
    },
    Jump(u32),
    Enable(GateId),
    /// A top-level entry won the actuator (for traces).
    Winner {
        actuator: ActuatorId,
        behaviour: BehaviourId,
    },
}

/// Runs a gate program: `holds(node)` says whether a condition concept is above 0.5;
/// `gate_on[g]` becomes 1 for every enabled gate (others 0, the slice may be longer),
/// `winner[a]` the top-level entry that won actuator `a` (or `u16::MAX`).
#[inline]
pub fn run_gate_program(
    program: &[GateOp],
    mut holds: impl FnMut(NodeId) -> bool,
    gate_on: &mut [Real],
    winner: &mut [u16],
) {
    let mut pc = 0usize;
    while let Some(op) = program.get(pc) {
        match *op {
            GateOp::Begin(_) => {}
            GateOp::JumpUnless {
                node,
                negate,
                target,
            } => {
                if holds(node) == negate {
                    pc = target as usize;
                    continue;
                }
            }
            GateOp::Jump(t) => {
                pc = t as usize;
                continue;
            }
            GateOp::Enable(g) => gate_on[g.0 as usize] = 1.0,
            GateOp::Winner {
                actuator,
                behaviour,
            } => winner[actuator.0 as usize] = behaviour.0,
        }
        pc += 1;
    }
}

/// The gate program evaluated ahead of time for every combination of its conditions.
///
/// NOTE: selection depends only on which condition concepts are above 0.5, so with `c`
/// distinct conditions there are `2^c` outcomes. Tabulating them makes the per-robot gate
/// step a handful of comparisons and one row lookup, with no data-dependent branch.
#[derive(Clone, Debug, PartialEq)]
pub struct GateTable {
    /// Condition concepts; bit `i` of a row index is `conditions[i] > 0.5`.
    pub conditions: Vec<NodeId>,
    /// Row `k` is `gates[k * stride .. (k + 1) * stride]`: 1 or 0 per gate, then a final 1
    /// for ungated edges (see [`GateId::NONE`]).
    pub gates: Vec<Real>,
    pub stride: usize,
    /// Row `k` is `winners[k * actuators .. (k + 1) * actuators]`.
    pub winners: Vec<u16>,
    pub actuators: usize,
}

impl GateTable {
    /// Largest number of distinct conditions tabulated (a table of 2^10 rows).
    pub const MAX_CONDITIONS: usize = 10;

    fn build(program: &[GateOp], gates: usize, actuators: usize) -> Option<GateTable> {
        let mut conditions: Vec<NodeId> = Vec::new();
        for op in program {
            if let GateOp::JumpUnless { node, .. } = op
                && !conditions.contains(node)
            {
                conditions.push(*node);
            }
        }
        if conditions.len() > Self::MAX_CONDITIONS {
            return None;
        }
        let rows = 1usize << conditions.len();
        let stride = gates + 1;
        let mut table = GateTable {
            gates: vec![0.0; rows * stride],
            winners: vec![u16::MAX; rows * actuators],
            conditions,
            stride,
            actuators,
        };
        for k in 0..rows {
            let row = &mut table.gates[k * stride..(k + 1) * stride];
            row[gates] = 1.0;
            let conds = &table.conditions;
            run_gate_program(
                program,
                |node| {
                    let bit = conds.iter().position(|&c| c == node).unwrap_or(0);
                    k >> bit & 1 == 1
                },
                row,
                &mut table.winners[k * actuators..(k + 1) * actuators],
            );
        }
        Some(table)
    }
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

fn check_id(what: impl Fn() -> String, id: u32, len: usize) -> Result<(), CompileError> {
    if (id as usize) < len {
        Ok(())
    } else {
        Err(CompileError::BadId {
            what: what(),
            id,
            len,
        })
    }
}

fn validate(model: &GraphModel) -> Result<(), CompileError> {
    let n = model.concepts.len();
    let ni = model.instances.len();
    check_id(|| "the constant-1 concept".into(), model.one.0, n)?;
    let mut deps = Vec::new();
    for c in &model.concepts {
        deps.clear();
        c.kind.inputs(&mut deps);
        if let ConceptKind::Knowledge(h) = &c.kind {
            deps.extend(h.radio.iter().copied());
        }
        if let ConceptKind::Landmarks(m) = &c.kind {
            deps.extend(m.radio.iter().copied());
        }
        for d in &deps {
            check_id(|| format!("concept `{}`", c.name), d.0, n)?;
        }
        if let Some(o) = c.owner {
            check_id(|| format!("owner of `{}`", c.name), o.0, ni)?;
        }
        if let Some(b) = c.kind.binding()
            && !b.is_valid()
        {
            return Err(CompileError::BadDevice {
                concept: c.name.clone(),
                device: b.name(),
            });
        }
        match c.kind {
            ConceptKind::Timer { ref phases } if phases.is_empty() => {
                return Err(CompileError::EmptyTimer {
                    timer: c.name.clone(),
                });
            }
            _ => {}
        }
    }
    for (i, e) in model.edges.iter().enumerate() {
        check_id(|| format!("edge {i} (source)"), e.from.0, n)?;
        check_id(|| format!("edge {i} (target)"), e.to.0, n)?;
        if let Some(o) = e.owner {
            check_id(|| format!("owner of edge {i}"), o.0, ni)?;
        }
    }
    for inst in &model.instances {
        if let Some(p) = inst.parent {
            check_id(|| format!("parent of instance `{}`", inst.name), p.0, ni)?;
        }
    }
    fn expr(e: &BehaviourExpr, n: usize, ni: usize) -> Result<(), CompileError> {
        match e {
            BehaviourExpr::Instance(i) => check_id(|| "a behaviour".into(), i.0, ni),
            BehaviourExpr::Sum(parts) => parts.iter().try_for_each(|p| expr(p, n, ni)),
            BehaviourExpr::Select(entries) => entries.iter().try_for_each(|s| {
                if let Condition::When { concept, .. } = s.when {
                    check_id(|| format!("condition of `{}`", s.label), concept.0, n)?;
                }
                expr(&s.behaviour, n, ni)
            }),
        }
    }
    for d in &model.drivers {
        expr(d, n, ni)?;
    }
    Ok(())
}

fn kind_check(
    model: &GraphModel,
    id: ConceptId,
    ok: bool,
    expected: &str,
) -> Result<(), CompileError> {
    if ok {
        Ok(())
    } else {
        Err(CompileError::WrongKind {
            concept: model.concepts[id.0 as usize].name.clone(),
            expected: expected.into(),
        })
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

/// Topological order of the concepts plus the gate pseudo-node `n`, preferring model order
/// among ready nodes so that the result is stable.
fn topo_order(
    model: &GraphModel,
    conditions: &[ConceptId],
    actuators: &[(ConceptId, ActuatorKind)],
) -> Result<Vec<u32>, CompileError> {
    let n = model.concepts.len();
    let total = n + 1;
    let gate = n;
    // succ[a] holds b for every same-tick dependency a -> b.
    let mut succ: Vec<Vec<usize>> = vec![Vec::new(); total];
    for e in &model.edges {
        if !e.delayed {
            succ[e.from.0 as usize].push(e.to.0 as usize);
        }
    }
    let mut deps = Vec::new();
    for (i, c) in model.concepts.iter().enumerate() {
        deps.clear();
        c.kind.inputs(&mut deps);
        for d in &deps {
            succ[d.0 as usize].push(i);
        }
    }
    for c in conditions {
        succ[c.0 as usize].push(gate);
    }
    for (a, _) in actuators {
        succ[gate].push(a.0 as usize);
    }
    for s in &mut succ {
        s.sort_unstable();
        s.dedup();
    }
    let mut indeg = vec![0u32; total];
    for s in &succ {
        for &b in s {
            indeg[b] += 1;
        }
    }
    let mut ready: BinaryHeap<Reverse<usize>> =
        (0..total).filter(|&i| indeg[i] == 0).map(Reverse).collect();
    let mut order = Vec::with_capacity(total);
    while let Some(Reverse(a)) = ready.pop() {
        order.push(a as u32);
        for &b in &succ[a] {
            indeg[b] -= 1;
            if indeg[b] == 0 {
                ready.push(Reverse(b));
            }
        }
    }
    if order.len() == total {
        return Ok(order);
    }
    // Every leftover node has a leftover predecessor: walk predecessors until one repeats.
    let mut pred: Vec<Option<usize>> = vec![None; total];
    for (a, s) in succ.iter().enumerate() {
        if indeg[a] == 0 {
            continue;
        }
        for &b in s {
            if indeg[b] > 0 && pred[b].is_none() {
                pred[b] = Some(a);
            }
        }
    }
    let start = (0..total).find(|&i| indeg[i] > 0).unwrap_or(0);
    let mut seen = vec![usize::MAX; total];
    let mut path = Vec::new();
    let mut cur = start;
    while seen[cur] == usize::MAX {
        seen[cur] = path.len();
        path.push(cur);
        match pred[cur] {
            Some(p) => cur = p,
            None => break,
        }
    }
    let from = if seen[cur] != usize::MAX {
        seen[cur]
    } else {
        0
    };
    let mut cycle: Vec<usize> = path[from..].to_vec();
    cycle.reverse(); // predecessors were walked; show edge direction
    // Rotate so that the smallest id comes first (stable messages).
    if let Some(min_pos) = cycle
        .iter()
        .enumerate()
        .min_by_key(|(_, c)| **c)
        .map(|(i, _)| i)
    {
        cycle.rotate_left(min_pos);
    }
    if let Some(&first) = cycle.first() {
        cycle.push(first);
    }
    let concepts = cycle
        .into_iter()
        .map(|i| {
            if i == gate {
                "<select>".to_string()
            } else {
                model.concepts[i].name.clone()
            }
        })
        .collect();
    Err(CompileError::FeedForwardCycle { concepts })
}

/// Flattens the select trees into [`GateOp`]s, one section per actuator.
struct GateBuilder<'a> {
    model: &'a GraphModel,
    gates: &'a [Gate],
    node_of: &'a [NodeId],
    program: Vec<GateOp>,
    behaviours: Vec<String>,
}

impl GateBuilder<'_> {
    fn build(&mut self, actuators: usize) -> Result<(), CompileError> {
        // Top-level entry labels, numbered across all drivers.
        for d in &self.model.drivers {
            if let BehaviourExpr::Select(entries) = d {
                for s in entries {
                    self.behaviours.push(s.label.clone());
                }
            }
        }
        if self.behaviours.len() >= u16::MAX as usize {
            return Err(CompileError::TooLarge {
                what: "too many selection entries".into(),
            });
        }
        for a in 0..actuators {
            let act = ActuatorId(a as u16);
            self.program.push(GateOp::Begin(act));
            let mut label = 0u16;
            for d in &self.model.drivers {
                match d {
                    BehaviourExpr::Select(entries) => {
                        let first = label;
                        label += entries.len() as u16;
                        self.select(entries, act, Some(first))?;
                    }
                    other => self.expr(other, act)?,
                }
            }
        }
        if self.program.len() >= u32::MAX as usize {
            return Err(CompileError::TooLarge {
                what: "gate program".into(),
            });
        }
        Ok(())
    }

    /// Whether `inst` itself owns a gate into `act`.
    ///
    /// NOTE: instances used inside a template are not enabled by enabling the outer
    /// instance: the checker expands a selected instance `x` to `x + select {...}` with the
    /// template's own selects, which is the only way an inner instance drives.
    fn instance_drives(&self, inst: InstanceId, act: ActuatorId) -> bool {
        self.gates
            .iter()
            .any(|g| g.actuator == act && g.instance == inst)
    }

    fn drives(&self, e: &BehaviourExpr, act: ActuatorId) -> bool {
        match e {
            BehaviourExpr::Instance(i) => self.instance_drives(*i, act),
            BehaviourExpr::Sum(parts) => parts.iter().any(|p| self.drives(p, act)),
            BehaviourExpr::Select(entries) => {
                entries.iter().any(|s| self.drives(&s.behaviour, act))
            }
        }
    }

    fn expr(&mut self, e: &BehaviourExpr, act: ActuatorId) -> Result<(), CompileError> {
        match e {
            BehaviourExpr::Instance(i) => {
                for (g, gate) in self.gates.iter().enumerate() {
                    if gate.actuator == act && gate.instance == *i {
                        self.program.push(GateOp::Enable(GateId(g as u16)));
                    }
                }
                Ok(())
            }
            BehaviourExpr::Sum(parts) => {
                for p in parts {
                    if self.drives(p, act) {
                        self.expr(p, act)?;
                    }
                }
                Ok(())
            }
            BehaviourExpr::Select(entries) => self.select(entries, act, None),
        }
    }

    /// Per actuator, the first entry whose condition holds among those that drive it.
    fn select(
        &mut self,
        entries: &[crate::check::model::SelectEntry],
        act: ActuatorId,
        labels: Option<u16>,
    ) -> Result<(), CompileError> {
        let mut exits = Vec::new();
        for (k, s) in entries.iter().enumerate() {
            if !self.drives(&s.behaviour, act) {
                continue;
            }
            let test = match s.when {
                Condition::Always => None,
                Condition::When { concept, negate } => {
                    self.program.push(GateOp::JumpUnless {
                        node: self.node_of[concept.0 as usize],
                        negate,
                        target: 0,
                    });
                    Some(self.program.len() - 1)
                }
            };
            if let Some(first) = labels {
                self.program.push(GateOp::Winner {
                    actuator: act,
                    behaviour: BehaviourId(first + k as u16),
                });
            }
            self.expr(&s.behaviour, act)?;
            match test {
                Some(t) => {
                    self.program.push(GateOp::Jump(0));
                    exits.push(self.program.len() - 1);
                    let next = self.program.len() as u32;
                    if let GateOp::JumpUnless { target, .. } = &mut self.program[t] {
                        *target = next;
                    }
                }
                // An unconditional entry always wins: later entries are unreachable.
                None => break,
            }
        }
        let end = self.program.len() as u32;
        for x in exits {
            self.program[x] = GateOp::Jump(end);
        }
        Ok(())
    }
}
