//! The compiled selection: the gate program (one section per actuator, flattened from the
//! select trees), its interpreter, and its table over every combination of conditions.

use crate::check::model::{BehaviourExpr, Condition, GraphModel, InstanceId, SelectEntry};
use crate::compile::error::CompileError;
use crate::compile::ids::{ActuatorId, BehaviourId, GateId, NodeId};
use crate::math::Real;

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

    pub(super) fn build(program: &[GateOp], gates: usize, actuators: usize) -> Option<GateTable> {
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

/// Flattens the select trees into [`GateOp`]s, one section per actuator.
pub(super) struct GateBuilder<'a> {
    pub(super) model: &'a GraphModel,
    pub(super) gates: &'a [Gate],
    pub(super) node_of: &'a [NodeId],
    pub(super) program: Vec<GateOp>,
    pub(super) behaviours: Vec<String>,
}

impl GateBuilder<'_> {
    pub(super) fn build(&mut self, actuators: usize) -> Result<(), CompileError> {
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
        entries: &[SelectEntry],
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
