//! What the evaluator asks of a small node kind (`timer`, `random`, `latch`, `counter`): the
//! plan's node ids and operands a kind's slot names ([`NodeId`], [`PlanOperand`]), the reader
//! of one robot's node values its step takes ([`Vals`]), and [`SmallSlot`], which each small
//! kind's file implements for its slot (its per-robot state, its step, its value and its
//! pass over every robot's column).
//!
//! NOTE: these ids live here, below `compile`, so that a kind's file can hold its whole
//! evaluation: `compile` re-exports them where they always were, and the evaluator's dispatch
//! over the kinds (`Slots::update`, `eval_node`, `value` in `compile/eval.rs`) is generated
//! from the list of kinds ([`with_node_kinds!`](super::with_node_kinds)) as a closed
//! `match` whose arms call these trait methods, monomorphised and inlined: no vtable, no
//! allocation.

use crate::math::{Real, TICK_SECONDS};
use crate::rng::Rng;

/// Index of a node of the plan (its position in the evaluation order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(pub u32);

/// A fixed value or a node's value, read when needed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanOperand {
    Const(Real),
    Node(NodeId),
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

/// One robot's node values, read by node: a robot's row (iterative rules) or its entries
/// of the node-major buffer (feedforward, [`Strided`]).
pub trait Vals {
    fn at(&self, node: NodeId) -> Real;
}

impl Vals for [Real] {
    #[inline(always)]
    fn at(&self, node: NodeId) -> Real {
        self[node.0 as usize]
    }
}

/// Robot `r`'s values inside a node-major buffer (`values[node * robots + r]`).
#[derive(Clone, Copy)]
pub struct Strided<'a> {
    pub values: &'a [Real],
    pub robots: usize,
    pub r: usize,
}

impl Vals for Strided<'_> {
    #[inline(always)]
    fn at(&self, node: NodeId) -> Real {
        self.values[node.0 as usize * self.robots + self.r]
    }
}

/// Node `node`'s column (one value per robot) of a node-major buffer.
#[inline(always)]
pub fn column(values: &[Real], node: usize, robots: usize) -> &[Real] {
    &values[node * robots..(node + 1) * robots]
}

/// Calls `mark` with the operand's node, if it is one.
pub fn operand_input(o: PlanOperand, mark: &mut dyn FnMut(NodeId)) {
    if let PlanOperand::Node(n) = o {
        mark(n);
    }
}

/// An operand's value for the robot `vals` reads.
#[inline(always)]
pub fn operand<V: Vals + ?Sized>(o: PlanOperand, vals: &V) -> Real {
    match o {
        PlanOperand::Const(v) => v,
        PlanOperand::Node(n) => vals.at(n),
    }
}

/// A small node kind's slot in the plan: what the evaluator does with it each tick. The
/// evaluator keeps one [`State`](SmallSlot::State) per robot and slot, slot-major, and
/// calls [`step`](SmallSlot::step) once per robot and tick (iterative rules), or
/// [`step_column`](SmallSlot::step_column) once per tick for every robot (feedforward).
/// Random draws come from `rng` only, in robot order, so that a trial is a pure function of
/// its seed.
pub trait SmallSlot {
    /// The per-robot state (its `Default` is the state before the first tick).
    type State: Clone + Default + std::fmt::Debug + PartialEq;

    /// One tick of one robot, reading its inputs from `vals`.
    fn step<V: Vals + ?Sized>(&self, state: &mut Self::State, vals: &V, rng: &mut Rng);

    /// The node's value in `state`.
    fn value(state: &Self::State) -> Real;

    /// Calls `mark` with every node the step reads (what a plan that computes only the
    /// nodes its tick reads must keep).
    fn inputs(&self, mark: &mut dyn FnMut(NodeId));

    /// Feedforward: one tick for every robot in robot order, reading the node-major
    /// `values` (`robots` values per node) and writing each robot's value into `out`.
    /// Override it to read whole columns ([`column`]) where that is faster; the operations
    /// per robot must stay those of [`step`](SmallSlot::step).
    #[inline(always)]
    fn step_column(
        &self,
        states: &mut [Self::State],
        values: &[Real],
        robots: usize,
        out: &mut [Real],
        rng: &mut Rng,
    ) {
        for (r, (o, st)) in out.iter_mut().zip(states).enumerate() {
            self.step(st, &Strided { values, robots, r }, rng);
            *o = Self::value(st);
        }
    }
}
