//! Lowering a checked [`GraphModel`] to a flat evaluation [`Plan`]: nodes in evaluation order,
//! incoming edges in CSR form, stateful slots and the compiled selection (gate) program.
//!
//! NOTE: plan nodes are numbered in evaluation order ([`NodeId`]), not in model order
//! ([`ConceptId`]), so that the evaluator walks the value buffer (node by node for
//! feedforward plans, robot by robot for iterative rules) front to back and the edge arrays
//! are read sequentially. [`Plan::node_of`] maps model ids to plan ids.

use crate::check::model::{
    Activation, Combine, ConceptId, ConceptKind, Exchange, GraphModel, InstanceId, KnowledgeOutput,
    LandmarkOutput, SensorDevice, Side, StreamDevice, UpdateRule,
};
pub use crate::compile::error::CompileError;
use crate::compile::gate::GateBuilder;
pub use crate::compile::ids::{
    ActuatorId, ActuatorKind, BehaviourId, EdgeId, GateId, NodeId, SlotId,
};
use crate::compile::order::{kind_check, topo_order, validate};
use crate::knowledge::landmarks::LandmarkConfig;
// The selection program and its table, split out; re-exported where they always were.
pub use crate::compile::gate::{Gate, GateOp, GateTable, run_gate_program};
use crate::math::Real;
use crate::nodes::Kind;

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
    /// A stateful node ([`Plan::slots`]); its value is the slot's: a timer's phase index, a
    /// random's draw, a latch's 0/1, a counter's count, a knowledge node's confidence, a
    /// landmark node's step length.
    Slot(SlotId),
    /// One output of a stateful node's slot.
    Output { slot: SlotId, output: SlotOutput },
}

/// Which output of a slot a node reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotOutput {
    /// 1 while the timer is in this phase.
    Phase(u32),
    Knowledge(KnowledgeOutput),
    Landmark(LandmarkOutput),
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
        matches!(self, NodeKind::Slot(_))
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

use crate::check::model::SmallConcept;
/// A fixed value or a node's value, read when needed (the catalogue's, like [`NodeId`]), and
/// the small kinds' slots, each defined in its kind's file.
pub use crate::nodes::slot::{PlanOperand, seconds_to_ticks};
use crate::nodes::slot::{SmallNode, SmallSlot};
pub use crate::nodes::{
    counter::CounterSlot, latch::LatchSlot, random::RandomSlot, timer::TimerSlot,
};

/// One stateful node of the plan: its node and what it keeps. [`Plan::slots`] holds one per
/// stateful node, in evaluation order (which is also the order of the random draws).
#[derive(Clone, Debug, PartialEq)]
pub struct Slot {
    pub node: NodeId,
    /// The slot's rank among the slots of its kind: its column of per-robot states in
    /// [`crate::compile::SwarmState`] and, for knowledge and landmark nodes, its runtime.
    pub index: u32,
    pub kind: SlotKind,
}

/// Declares [`SlotKind`] and [`SlotKind::kind`] from the list of node kinds
/// ([`crate::nodes::with_node_kinds!`]): one variant per small kind, holding the slot type
/// its file defines, then the knowledge kinds' variants.
macro_rules! slot_kinds {
    (
        small: [$(
            $(#[$meta:meta])*
            $kind:ident => $(#[$fmeta:meta])* $file:ident: $node:ident,
        )*],
        knowledge: [$($k:tt)*] $(,)?
    ) => {
        /// What a stateful node keeps and reads, by catalogue kind.
        #[derive(Clone, Debug, PartialEq)]
        pub enum SlotKind {
            $($(#[$meta])* $kind(<crate::nodes::$file::$node as SmallNode>::Slot),)*
            Knowledge(KnowledgeSlot),
            Landmarks(LandmarkSlot),
        }

        impl SlotKind {
            /// The catalogue kind.
            pub fn kind(&self) -> Kind {
                match self {
                    $($(#[$meta])* SlotKind::$kind(_) => Kind::$kind,)*
                    SlotKind::Knowledge(_) => Kind::Hmm,
                    SlotKind::Landmarks(_) => Kind::Landmarks,
                }
            }

            /// A small kind's slot from its concept in the model, every concept mapped to
            /// its node by `node` ([`SmallNode::lower`]).
            fn lower(c: &SmallConcept, node: &dyn Fn(ConceptId) -> NodeId) -> SlotKind {
                match c {
                    $($(#[$meta])* SmallConcept::$kind(n) => SlotKind::$kind(n.lower(node)),)*
                }
            }

            /// A small kind's slot: calls `mark` with every node its step reads (the
            /// knowledge kinds mark theirs themselves).
            fn small_inputs(&self, mark: &mut dyn FnMut(NodeId)) {
                match self {
                    $($(#[$meta])* SlotKind::$kind(s) => SmallSlot::inputs(s, mark),)*
                    SlotKind::Knowledge(_) | SlotKind::Landmarks(_) => {}
                }
            }

            /// A small kind's line in `fcmsim plan` ([`SmallSlot::show`]), naming nodes by
            /// `name`; `None` for the knowledge kinds.
            pub fn show_small(&self, name: &dyn Fn(NodeId) -> String) -> Option<String> {
                match self {
                    $($(#[$meta])* SlotKind::$kind(s) => Some(SmallSlot::show(s, name)),)*
                    SlotKind::Knowledge(_) | SlotKind::Landmarks(_) => None,
                }
            }
        }
    };
}

crate::nodes::with_node_kinds!(slot_kinds);

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnowledgeSlot {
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
    pub config: LandmarkConfig,
    pub sightings: NodeId,
    pub odometry: NodeId,
    pub on_target: Option<NodeId>,
    pub messages: Option<NodeId>,
    /// The broadcast actuator the node's messages leave through.
    pub radio: Option<NodeId>,
    pub turn: Option<NodeId>,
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
    /// The stateful nodes' slots, in evaluation order.
    pub slots: Vec<Slot>,
    /// `slot_counts[kind as usize]`: how many slots of each catalogue [`Kind`].
    pub slot_counts: [u32; Kind::ALL.len()],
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
    /// How many slots of `kind` the plan has.
    pub fn count(&self, kind: Kind) -> usize {
        self.slot_counts[kind as usize] as usize
    }
    /// The knowledge (HMM) nodes' slots, in slot order, with their nodes.
    pub fn knowledge(&self) -> impl Iterator<Item = (NodeId, &KnowledgeSlot)> {
        self.slots.iter().filter_map(|s| match &s.kind {
            SlotKind::Knowledge(k) => Some((s.node, k)),
            _ => None,
        })
    }
    /// The landmark nodes' slots, in slot order, with their nodes.
    pub fn landmarks(&self) -> impl Iterator<Item = (NodeId, &LandmarkSlot)> {
        self.slots.iter().filter_map(|s| match &s.kind {
            SlotKind::Landmarks(l) => Some((s.node, l)),
            _ => None,
        })
    }

    /// Per node, whether the plan's own tick reads its value: the actuators; every stateful
    /// node (it steps each tick, whatever reads it: its state and its random draws go on);
    /// the nodes the gates test; the nodes a stateful node's step reads (a timer's phase
    /// lengths, a random node's bounds, a latch's or counter's inputs, a knowledge or landmark
    /// node's flag bindings); and, from those, every node an edge into a read node comes
    /// from. The rest (an output of a knowledge node nobody uses, a sensor only there for
    /// the traces) change nothing the robots do.
    ///
    /// NOTE: this must name every node value that the evaluator (`compile::eval`) reads; a
    /// step that starts reading another node's value adds it here.
    pub fn read_nodes(&self) -> Vec<bool> {
        let mut read = vec![false; self.len()];
        let mut mark = |n: NodeId| {
            if let Some(r) = read.get_mut(n.0 as usize) {
                *r = true;
            }
        };
        for a in &self.actuators {
            mark(a.node);
        }
        for op in &self.program {
            if let GateOp::JumpUnless { node, .. } = op {
                mark(*node);
            }
        }
        if let Some(t) = &self.gate_table {
            t.conditions.iter().copied().for_each(&mut mark);
        }
        for s in &self.slots {
            mark(s.node);
            match &s.kind {
                SlotKind::Knowledge(k) => {
                    k.on_target.into_iter().for_each(&mut mark);
                    k.on_gateway.into_iter().for_each(&mut mark);
                }
                SlotKind::Landmarks(l) => {
                    l.on_target.into_iter().for_each(&mut mark);
                    l.turn.into_iter().for_each(&mut mark);
                }
                small => small.small_inputs(&mut mark),
            }
        }
        // Edges run from earlier nodes, except delayed ones: repeat until nothing changes.
        loop {
            let mut changed = false;
            for (i, node) in self.nodes.iter().enumerate().rev() {
                if !read[i] || !node.kind.is_computed() {
                    continue;
                }
                for e in &self.edges[node.edge_start as usize..node.edge_end as usize] {
                    let from = e.from.0 as usize;
                    if from < read.len() && !read[from] {
                        read[from] = true;
                        changed = true;
                    }
                }
            }
            if !changed {
                return read;
            }
        }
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
                    ConceptKind::Small(SmallConcept::Timer(t)) if (*phase as usize) < t.phases.len());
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
    // One slot per stateful node, numbered in evaluation order so that random draws follow
    // it; `slot_of[concept]` is its slot.
    let mut slots: Vec<Slot> = Vec::new();
    let mut slot_counts = [0u32; Kind::ALL.len()];
    let mut slot_of = vec![SlotId(u32::MAX); n];
    for (pos, &c) in concept_at.iter().enumerate() {
        let node = NodeId(pos as u32);
        let kind = match &model.concepts[c.0 as usize].kind {
            ConceptKind::Small(c) => SlotKind::lower(c, &nd),
            ConceptKind::Knowledge(h) => SlotKind::Knowledge(KnowledgeSlot {
                learn: h.learn,
                exchange: h.exchange,
                sightings: nd(h.sightings),
                on_target: h.on_target.map(nd),
                on_gateway: h.on_gateway.map(nd),
                messages: h.messages.map(nd),
                radio: h.radio.map(nd),
            }),
            ConceptKind::Landmarks(m) => SlotKind::Landmarks(LandmarkSlot {
                config: LandmarkConfig {
                    threshold: m.threshold,
                    belief: m.belief,
                    dominate: m.dominate,
                    review: m.review,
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
            }),
            _ => continue,
        };
        let count = &mut slot_counts[kind.kind() as usize];
        slot_of[c.0 as usize] = SlotId(slots.len() as u32);
        slots.push(Slot {
            node,
            index: *count,
            kind,
        });
        *count += 1;
    }
    let mut nodes = Vec::with_capacity(n);
    let mut info = Vec::with_capacity(n);
    let mut edges = Vec::with_capacity(model.edges.len());
    for &c in &concept_at {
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
                ConceptKind::Small(_) | ConceptKind::Knowledge(_) | ConceptKind::Landmarks(_) => {
                    NodeKind::Slot(slot_of[c.0 as usize])
                }
                ConceptKind::TimerPhase { timer, phase } => NodeKind::Output {
                    slot: slot_of[timer.0 as usize],
                    output: SlotOutput::Phase(*phase),
                },
                ConceptKind::KnowledgeOut { node: k, output } => NodeKind::Output {
                    slot: slot_of[k.0 as usize],
                    output: SlotOutput::Knowledge(*output),
                },
                ConceptKind::LandmarkOut { node: k, output } => NodeKind::Output {
                    slot: slot_of[k.0 as usize],
                    output: SlotOutput::Landmark(*output),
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
        slots,
        slot_counts,
    })
}
