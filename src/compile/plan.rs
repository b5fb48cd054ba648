//! Lowering a checked [`GraphModel`] to a flat evaluation [`Plan`]: nodes in evaluation order,
//! incoming edges in CSR form, stateful slots and the compiled selection (gate) program.
//!
//! NOTE: plan nodes are numbered in evaluation order ([`NodeId`]), not in model order
//! ([`ConceptId`]), so that the evaluator walks the value buffer (node by node for
//! feedforward plans, robot by robot for iterative rules) front to back and the edge arrays
//! are read sequentially. [`Plan::node_of`] maps model ids to plan ids.

use crate::check::model::{
    Activation, Combine, ConceptId, ConceptKind, GraphModel, InstanceId, SensorDevice, Side,
    StreamDevice, UpdateRule,
};
pub use crate::compile::error::CompileError;
use crate::compile::gate::GateBuilder;
pub use crate::compile::ids::{
    ActuatorId, ActuatorKind, BehaviourId, EdgeId, GateId, NodeId, SlotId,
};
use crate::compile::order::{kind_check, topo_order, validate};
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
    /// Output `output` of a stateful node's slot (the model's `ConceptKind::Output`: a
    /// phase of a timer, an output of the kind's signature).
    Output { slot: SlotId, output: u32 },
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

use crate::check::model::{KnowledgeConcept, SmallConcept};
use crate::nodes::slot::{KnowledgeNode, SmallNode, SmallSlot, SwarmSlot};
/// A fixed value or a node's value, read when needed (the catalogue's, like [`NodeId`]), and
/// the small kinds' slots, each defined in its kind's file.
pub use crate::nodes::slot::{PlanOperand, seconds_to_ticks};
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

/// Declares [`SlotKind`] and its dispatch from the list of node kinds
/// ([`crate::nodes::with_node_kinds!`]): one variant per kind, holding the slot type its file
/// defines (a small kind's `SmallNode::Slot`, a knowledge kind's `KnowledgeNode::Slot`).
macro_rules! slot_kinds {
    (
        small: [$(
            $(#[$meta:meta])*
            $kind:ident => $(#[$fmeta:meta])* $file:ident: $node:ident,
        )*],
        knowledge: [$(
            $(#[$kmeta:meta])*
            $kkind:ident => $(#[$kfmeta:meta])* $kfile:ident: $knode:ident,
        )*] $(,)?
    ) => {
        /// What a stateful node keeps and reads, by catalogue kind.
        #[derive(Clone, Debug, PartialEq)]
        pub enum SlotKind {
            $($(#[$meta])* $kind(<crate::nodes::$file::$node as SmallNode>::Slot),)*
            $($(#[$kmeta])* $kkind(<crate::nodes::$kfile::$knode as KnowledgeNode>::Slot),)*
        }

        impl SlotKind {
            /// The catalogue kind.
            pub fn kind(&self) -> Kind {
                match self {
                    $($(#[$meta])* SlotKind::$kind(_) => Kind::$kind,)*
                    $($(#[$kmeta])* SlotKind::$kkind(_) => Kind::$kkind,)*
                }
            }

            /// A small kind's slot from its concept in the model, every concept mapped to
            /// its node by `node` ([`SmallNode::lower`]).
            fn lower(c: &SmallConcept, node: &dyn Fn(ConceptId) -> NodeId) -> SlotKind {
                match c {
                    $($(#[$meta])* SmallConcept::$kind(n) => SlotKind::$kind(n.lower(node)),)*
                }
            }

            /// A knowledge kind's slot from its concept in the model
            /// ([`KnowledgeNode::lower`]).
            fn lower_knowledge(c: &KnowledgeConcept, node: &dyn Fn(ConceptId) -> NodeId) -> SlotKind {
                match c {
                    $($(#[$kmeta])* KnowledgeConcept::$kkind(n) => SlotKind::$kkind(n.lower(node)),)*
                }
            }

            /// Calls `mark` with every node its step reads ([`SmallSlot::inputs`],
            /// [`SwarmSlot::inputs`]).
            fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
                match self {
                    $($(#[$meta])* SlotKind::$kind(s) => SmallSlot::inputs(s, mark),)*
                    $($(#[$kmeta])* SlotKind::$kkind(s) => SwarmSlot::inputs(s, mark),)*
                }
            }

            /// The broadcast actuator a knowledge kind's messages leave through, if any.
            pub fn radio(&self) -> Option<NodeId> {
                match self {
                    $($(#[$meta])* SlotKind::$kind(_) => None,)*
                    $($(#[$kmeta])* SlotKind::$kkind(s) => SwarmSlot::radio(s),)*
                }
            }

            /// Its line in `fcmsim plan` ([`SmallSlot::show`], [`SwarmSlot::show`]),
            /// naming nodes by `name`.
            pub fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
                match self {
                    $($(#[$meta])* SlotKind::$kind(s) => SmallSlot::show(s, name),)*
                    $($(#[$kmeta])* SlotKind::$kkind(s) => SwarmSlot::show(s, name),)*
                }
            }
        }
    };
}

crate::nodes::with_node_kinds!(slot_kinds);

/// The knowledge kinds' slots, each defined in its kind's file.
pub use crate::nodes::{hmm::KnowledgeSlot, landmarks::LandmarkSlot};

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
            SlotKind::Hmm(k) => Some((s.node, k)),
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
            s.kind.inputs(&mut mark);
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
            ConceptKind::Output { node, kind, output } => {
                let of = model.concepts[node.0 as usize].kind.node();
                let ok = of.is_some_and(|(k, n)| k == *kind && (*output as usize) < n);
                let expected = format!("{} node with that output", kind.signature().keyword);
                kind_check(model, *node, ok, &expected)?;
            }
            ConceptKind::Knowledge(k) => {
                if let Some(r) = k.radio() {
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
            ConceptKind::Knowledge(k) => SlotKind::lower_knowledge(k, &nd),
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
                ConceptKind::Small(_) | ConceptKind::Knowledge(_) => {
                    NodeKind::Slot(slot_of[c.0 as usize])
                }
                ConceptKind::Output { node, output, .. } => NodeKind::Output {
                    slot: slot_of[node.0 as usize],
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
        slots,
        slot_counts,
    })
}
