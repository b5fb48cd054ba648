//! The controller's map for the replay page: every plan node with its kind and range, every
//! causal edge with its weight, and the selection links (a condition concept enabling a
//! behaviour instance's edges). The page draws it live, each node coloured by its value.
//!
//! Node `k` of the map is plan node `k`, which is concept column `k` of a page recorded with
//! [`crate::experiment::trace::TraceOptions::everything`].

use serde::Serialize;

use crate::compile::plan::{GateId, GateOp, NodeKind, Plan};

/// A plan as the page draws it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraphMap {
    pub nodes: Vec<MapNode>,
    pub edges: Vec<MapEdge>,
    /// Condition concept -> instance it enables (the top-level and nested select entries).
    pub selects: Vec<MapSelect>,
    /// What stateful nodes read besides edges (operands, device inputs, the node behind an
    /// output): `[from, to]`.
    pub inputs: Vec<[u32; 2]>,
    /// Behaviour instance names, by instance index.
    pub instances: Vec<String>,
    /// The instances each top-level behaviour (the trace's behaviour index) enables.
    pub behaviours: Vec<Vec<u32>>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapNode {
    pub name: String,
    /// `sensor`, `stream`, `one` (the constant-1 bias concept), `concept`, `state` (a
    /// stateful node), `output` (one output of a stateful node) or `actuator`.
    pub kind: &'static str,
    /// The instance the node belongs to, if any.
    pub instance: Option<u32>,
    /// Clamp range: the page draws `[0, 1]` as a bar, a range below 0 as a bar from the
    /// middle, and a wider one (an index, a count) as a number only.
    pub lo: f32,
    pub hi: f32,
    pub bias: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapEdge {
    pub from: u32,
    pub to: u32,
    pub weight: f32,
    pub delayed: bool,
    /// The instance whose selection gates this edge, if gated.
    pub gate: Option<u32>,
}

#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct MapSelect {
    pub when: u32,
    /// Selects when the condition is off (`when not C`).
    pub negate: bool,
    pub instance: u32,
}

/// A finite f32 for JSON (serde_json writes NaN and infinities as null, which the page reads
/// as "no clamp").
fn finite(v: f32, or: f32) -> f32 {
    if v.is_finite() { v } else { or }
}

impl GraphMap {
    pub fn of(plan: &Plan) -> GraphMap {
        let actuators: Vec<u32> = plan.actuators.iter().map(|a| a.node.0).collect();
        let nodes = plan
            .nodes
            .iter()
            .zip(&plan.info)
            .enumerate()
            .map(|(i, (n, info))| MapNode {
                name: info.name.clone(),
                kind: if actuators.contains(&(i as u32)) {
                    "actuator"
                } else {
                    match n.kind {
                        NodeKind::Sensor(_) => "sensor",
                        NodeKind::Stream(_) => "stream",
                        NodeKind::One => "one",
                        NodeKind::Computed => "concept",
                        NodeKind::Slot(_) => "state",
                        NodeKind::Output { .. } => "output",
                    }
                },
                instance: info.owner.map(|o| o.0),
                lo: finite(n.lo, -1e9),
                hi: finite(n.hi, 1e9),
                bias: n.bias,
            })
            .collect();
        let gate_instance = |g: GateId| {
            (g != GateId::NONE)
                .then(|| plan.gates.get(g.0 as usize).map(|x| x.instance.0))
                .flatten()
        };
        let mut edges = Vec::new();
        for (to, n) in plan.nodes.iter().enumerate() {
            for e in &plan.edges[n.edge_start as usize..n.edge_end as usize] {
                edges.push(MapEdge {
                    from: e.from.0,
                    to: to as u32,
                    weight: e.weight,
                    delayed: e.delayed,
                    gate: gate_instance(e.gate),
                });
            }
        }
        // A gate enabled inside a condition's branch is selected by that condition.
        let mut selects = Vec::new();
        let mut open: Vec<(u32, bool, u32)> = Vec::new();
        let mut behaviours = vec![Vec::new(); plan.behaviours.len()];
        let mut enabled: Vec<u32> = Vec::new();
        for (pc, op) in plan.program.iter().enumerate() {
            open.retain(|&(_, _, target)| (pc as u32) < target);
            match *op {
                GateOp::JumpUnless {
                    node,
                    negate,
                    target,
                } => open.push((node.0, negate, target)),
                GateOp::Begin(_) => enabled.clear(),
                GateOp::Winner { behaviour, .. } => {
                    if let Some(b) = behaviours.get_mut(behaviour.0 as usize) {
                        b.append(&mut enabled);
                        b.sort_unstable();
                        b.dedup();
                    }
                    enabled.clear();
                }
                GateOp::Enable(g) => {
                    if let Some(instance) = gate_instance(g) {
                        enabled.push(instance);
                        for &(when, negate, _) in &open {
                            selects.push(MapSelect {
                                when,
                                negate,
                                instance,
                            });
                        }
                    }
                }
                _ => {}
            }
        }
        selects.sort();
        selects.dedup();
        let mut inputs = Vec::new();
        let mut read = Vec::new();
        for (to, info) in plan.info.iter().enumerate() {
            read.clear();
            info.model_kind.inputs(&mut read);
            for c in &read {
                if let Some(from) = plan.node_of.get(c.0 as usize) {
                    inputs.push([from.0, to as u32]);
                }
            }
        }
        GraphMap {
            nodes,
            edges,
            selects,
            inputs,
            instances: plan.instances.clone(),
            behaviours,
        }
    }
}
