//! The feedforward swarm pass in fused runs: the computed nodes between two stateful or
//! derived nodes (and the gates, at the gate program's place) evaluated together, a block of
//! [`LANES`] robots at a time, every node of the run for the block before the next block.
//!
//! NOTE: the per-node pass ([`super::eval`]'s `combine_swarm`) walks each incoming edge as a
//! pass over the whole column: each pass pays its slicing, bounds checks, loop set-up and
//! remainder, about 70 instructions per edge and tick whatever the swarm's size, and
//! stores and reloads the node's column once per edge. Here a node's edges are summed in
//! registers for a block of robots of fixed width (two SSE vectors), with no remainder loop:
//! a swarm whose size is not a multiple of [`LANES`] takes its last block at `robots -
//! LANES`, overlapping the one before, which computes the same values again (nothing in a
//! run reads what it writes for the same robot except earlier nodes' columns, already
//! final). The gates of a tabulated program are gathered per block too, into the same
//! columns the per-node pass reads.
//!
//! The operations per robot are those of the per-node pass in the same order (per edge `w *
//! v`, times the mask for a gated edge, added or compared into the accumulator; then bias,
//! activation and clamp), so the values are bit for bit the same; the unit tests of
//! [`super::eval`] compare the two passes tick after tick. An edge from the constant node
//! (1 in every robot) uses `w * 1`, computed once.

use crate::check::model::{Activation, Combine};
use crate::compile::eval::SMALL_ROWS;
use crate::compile::gate::GateTable;
use crate::compile::plan::{GateId, NodeKind, Plan};
use crate::math::Real;

/// Robots per block. Two SSE vectors of `f32`; at least this many robots take the fused
/// pass.
pub(super) const LANES: usize = 8;
type Lanes = [Real; LANES];

/// Where an edge's value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Src {
    /// This tick's column.
    Values,
    /// The previous tick's column (a delayed edge).
    Prev,
    /// The constant node: the term is the weight (times 1).
    One,
}

#[derive(Clone, Copy, Debug)]
struct Edge {
    /// The weight (for [`Src::One`], `weight * 1`).
    weight: Real,
    src: Src,
    /// The source's column start (`node * robots`).
    col: u32,
    /// The mask column's start in the gate columns, or [`NO_MASK`].
    mask: u32,
}

const NO_MASK: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
struct Node {
    /// The node's column start.
    out: u32,
    /// Its edges, `edges[start..end]`.
    edges: (u32, u32),
    combine: Combine,
    gated: bool,
    activation: Activation,
    bias: Real,
    lo: Real,
    hi: Real,
}

/// One stage of the fused pass.
#[derive(Clone, Copy, Debug)]
pub(super) enum Stage {
    /// A stateful or derived node (its index), stepped column by column.
    Slot(usize),
    /// The nodes `nodes[start..end]` of the fused program, block by block; `gates`: the
    /// gate rows and columns first.
    Run { nodes: (u32, u32), gates: bool },
}

/// A feedforward plan's steps as fused runs, for one swarm size.
#[derive(Clone, Debug)]
pub(super) struct Fused {
    pub(super) stages: Vec<Stage>,
    nodes: Vec<Node>,
    edges: Vec<Edge>,
    /// The gate table's conditions, as column starts.
    conditions: Vec<u32>,
    /// The gates whose columns are filled: (gate, column start in the gate columns).
    gathers: Vec<(u32, u32)>,
}

impl Fused {
    /// The fused form of `steps` (evaluation order; the gates before `steps[gate_step]`),
    /// for `robots` robots; `None` where the per-node pass stays: fewer than [`LANES`]
    /// robots, or a gate program not tabulated. `gate_rep` as in [`super::eval`]: the gate
    /// whose column a gate reads.
    pub(super) fn new(
        plan: &Plan,
        steps: &[usize],
        gate_step: usize,
        robots: usize,
        gate_rep: &[usize],
    ) -> Option<Fused> {
        let table = plan.gate_table.as_ref()?;
        if robots < LANES {
            return None;
        }
        let col = |i: usize| u32::try_from(i * robots).ok();
        // The gate columns: `gates + 1`, the last all 1.
        col((plan.gates.len() + 1) * robots)?;
        col(plan.len() * robots)?;
        let last = plan.gates.len();
        let rep = |g: usize| gate_rep.get(g).copied().unwrap_or(g).min(last);
        let mut fused = Fused {
            stages: Vec::new(),
            nodes: Vec::new(),
            edges: Vec::new(),
            conditions: table.conditions.iter().map(|c| c.0 * robots as u32).collect(),
            gathers: (0..plan.gates.len())
                .filter(|&g| rep(g) == g)
                .map(|g| (g as u32, (g * robots) as u32))
                .collect(),
        };
        let split = gate_step.min(steps.len());
        let mut open = false;
        for k in 0..=steps.len() {
            if k == split {
                let at = fused.nodes.len() as u32;
                fused.stages.push(Stage::Run {
                    nodes: (at, at),
                    gates: true,
                });
                open = true;
            }
            let Some(&i) = steps.get(k) else { break };
            let node = &plan.nodes[i];
            if !node.kind.is_computed() {
                fused.stages.push(Stage::Slot(i));
                open = false;
                continue;
            }
            if !open {
                let at = fused.nodes.len() as u32;
                fused.stages.push(Stage::Run {
                    nodes: (at, at),
                    gates: false,
                });
                open = true;
            }
            let start = fused.edges.len() as u32;
            for e in &plan.edges[node.edge_start as usize..node.edge_end as usize] {
                let from = e.from.0 as usize;
                let one = plan.nodes[from].kind == NodeKind::One;
                let masked = node.gated && e.gate != GateId::NONE;
                fused.edges.push(Edge {
                    weight: if one { e.weight * 1.0 } else { e.weight },
                    src: match (one, e.delayed) {
                        (true, _) => Src::One,
                        (false, true) => Src::Prev,
                        (false, false) => Src::Values,
                    },
                    col: (from * robots) as u32,
                    mask: if masked {
                        (rep(e.gate.0 as usize) * robots) as u32
                    } else {
                        NO_MASK
                    },
                });
            }
            fused.nodes.push(Node {
                out: (i * robots) as u32,
                edges: (start, fused.edges.len() as u32),
                combine: node.combine,
                gated: node.gated,
                activation: node.activation,
                bias: node.bias,
                lo: node.lo,
                hi: node.hi,
            });
            if let Some(Stage::Run { nodes, .. }) = fused.stages.last_mut() {
                nodes.1 = fused.nodes.len() as u32;
            }
        }
        // A run with neither nodes nor gates does nothing.
        fused.stages.retain(|s| {
            !matches!(s, Stage::Run { nodes: (a, b), gates: false } if a == b)
        });
        Some(fused)
    }

    /// Runs the fused nodes `nodes` for every robot, block by block, with the gate rows
    /// (`rows`, one per robot) and columns (`gate_cols`) first when `gates`.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub(super) fn run(
        &self,
        (a, b): (u32, u32),
        gates: Option<(&GateTable, &[[Real; SMALL_ROWS]])>,
        values: &mut [Real],
        prev: &[Real],
        gate_cols: &mut [Real],
        rows: &mut [usize],
    ) {
        let robots = rows.len();
        let nodes = &self.nodes[a as usize..b as usize];
        let edges = &self.edges[..];
        let mut base = 0;
        while base < robots {
            // The last block overlaps the one before when `robots` is not a multiple.
            let at = base.min(robots - LANES);
            if let Some((t, small)) = gates {
                self.gate_block(t, small, at, values, gate_cols, &mut rows[at..at + LANES]);
            }
            for node in nodes {
                node_block(node, edges, at, values, prev, gate_cols);
            }
            base += LANES;
        }
    }

    /// The gate rows and the gathered gate columns of the block at `at`.
    #[inline(always)]
    fn gate_block(
        &self,
        t: &GateTable,
        small: &[[Real; SMALL_ROWS]],
        at: usize,
        values: &[Real],
        gate_cols: &mut [Real],
        rows: &mut [usize],
    ) {
        // The same row index as the per-node pass, condition by condition.
        let mut row = [0u32; LANES];
        for (bit, &c) in self.conditions.iter().enumerate() {
            let v = load(values, c as usize + at);
            for (r, &v) in row.iter_mut().zip(&v) {
                *r |= ((v > 0.5) as u32) << bit;
            }
        }
        for (o, &r) in rows.iter_mut().zip(&row) {
            *o = r as usize;
        }
        if small.is_empty() {
            let (table, stride) = (&t.gates[..], t.stride);
            for &(g, col) in &self.gathers {
                let gcol = &table[g as usize..];
                let out = &mut gate_cols[col as usize + at..][..LANES];
                for (o, &r) in out.iter_mut().zip(&row) {
                    *o = gcol.get(r as usize * stride).copied().unwrap_or(1.0);
                }
            }
        } else {
            for &(g, col) in &self.gathers {
                let Some(tg) = small.get(g as usize) else {
                    continue;
                };
                let out = &mut gate_cols[col as usize + at..][..LANES];
                for (o, &r) in out.iter_mut().zip(&row) {
                    *o = tg[r as usize % SMALL_ROWS];
                }
            }
        }
    }
}

/// The lanes `at..at + LANES` of a buffer.
#[inline(always)]
fn load(buf: &[Real], at: usize) -> Lanes {
    let mut l = [0.0; LANES];
    l.copy_from_slice(&buf[at..at + LANES]);
    l
}

/// One node for the block of robots at `at`: [`super::eval`]'s `combine_swarm` for those
/// robots, operation for operation.
#[inline(always)]
fn node_block(
    node: &Node,
    edges: &[Edge],
    at: usize,
    values: &mut [Real],
    prev: &[Real],
    gate_cols: &[Real],
) {
    let es = &edges[node.edges.0 as usize..node.edges.1 as usize];
    let term = |e: &Edge, values: &[Real]| -> Lanes {
        let w = e.weight;
        match e.src {
            Src::One => [w; LANES],
            Src::Values => load(values, e.col as usize + at).map(|v| w * v),
            Src::Prev => load(prev, e.col as usize + at).map(|v| w * v),
        }
    };
    let mut acc: Lanes;
    macro_rules! extreme {
        ($init:expr, $better:expr) => {{
            acc = [$init; LANES];
            let better = $better;
            let mut driven = [false; LANES];
            let mut all_driven = false;
            for e in es {
                let t = term(e, values);
                if e.mask == NO_MASK {
                    for (a, &t) in acc.iter_mut().zip(&t) {
                        *a = if better(t, *a) { t } else { *a };
                    }
                    all_driven = true;
                } else {
                    let m = load(gate_cols, e.mask as usize + at);
                    for ((a, d), (&t, &m)) in acc.iter_mut().zip(&mut driven).zip(t.iter().zip(&m))
                    {
                        if m != 0.0 {
                            *a = if better(t, *a) { t } else { *a };
                            *d = true;
                        }
                    }
                }
            }
            if !all_driven {
                if node.gated {
                    for (a, &d) in acc.iter_mut().zip(&driven) {
                        if !d {
                            *a = 0.0;
                        }
                    }
                } else {
                    acc = [0.0; LANES];
                }
            }
        }};
    }
    match node.combine {
        Combine::Sum => {
            acc = [0.0; LANES];
            for e in es {
                let t = term(e, values);
                if e.mask == NO_MASK {
                    for (a, &t) in acc.iter_mut().zip(&t) {
                        *a += t;
                    }
                } else {
                    let m = load(gate_cols, e.mask as usize + at);
                    for (a, (&t, &m)) in acc.iter_mut().zip(t.iter().zip(&m)) {
                        *a += t * m;
                    }
                }
            }
        }
        Combine::Max => extreme!(Real::NEG_INFINITY, |t: Real, a: Real| t > a),
        Combine::Min => extreme!(Real::INFINITY, |t: Real, a: Real| t < a),
    }
    let (bias, lo, hi) = (node.bias, node.lo, node.hi);
    let out = &mut values[node.out as usize + at..][..LANES];
    macro_rules! activate {
        ($f:expr) => {
            for (o, &a) in out.iter_mut().zip(&acc) {
                *o = super::eval::clamp($f(a + bias), lo, hi);
            }
        };
    }
    match node.activation {
        Activation::Linear => activate!(|x: Real| x),
        Activation::Threshold(t) => activate!(|x: Real| (x >= t) as u8 as Real),
        a => activate!(|x: Real| a.apply(x)),
    }
}
