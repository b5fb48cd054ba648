//! What the checker, the compiler and the evaluator ask of a node kind (the small kinds
//! `timer`, `random`, `latch`, `counter`; the knowledge kinds `hmm`, `landmarks` implement
//! [`KnowledgeNode`] and [`SwarmSlot`] instead): the model's and the plan's ids and operands a kind's
//! concept and slot name ([`ConceptId`], [`Operand`], [`NodeId`], [`PlanOperand`]), the
//! reader of one robot's node values its step takes ([`Vals`]), [`SmallNode`], which each
//! small kind's file implements for its concept in the checked model (built from its bound
//! arguments, [`NodeArgs`]; its inputs, its description, its lowering to its slot), and
//! [`SmallSlot`], which it implements for its slot in the plan (its per-robot state, its
//! step, its value, its pass over every robot's column and its line in `fcmsim plan`).
//!
//! NOTE: these ids live here, below `check` and `compile`, so that a kind's file can hold
//! its whole node: `check::model` and `compile` re-export them where they always were, and
//! every `match` over the small kinds (the model's `SmallConcept`, the plan's `SlotKind`,
//! the evaluator's `Slots::update`, `eval_node`, `value` in `compile/eval.rs`) is generated
//! from the list of kinds ([`with_node_kinds!`](super::with_node_kinds)) as a closed
//! `match` whose arms call these trait methods, monomorphised and inlined: no vtable, no
//! allocation.

use crate::math::{Real, TICK_SECONDS};
use crate::rng::Rng;

/// Index of a concept in the checked model's concept list (`GraphModel::concepts`);
/// `ConceptId(0)` is the model's constant-1 concept (the `Default`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ConceptId(pub u32);

/// A value of the checked model that is either fixed or read from a concept (durations,
/// random bounds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    Const(Real),
    Concept(ConceptId),
}

impl Operand {
    /// Appends the operand's concept, if it is one, to `out`.
    pub fn input(self, out: &mut Vec<ConceptId>) {
        if let Operand::Concept(c) = self {
            out.push(c);
        }
    }

    /// The operand in the plan, its concept mapped to its node by `node`.
    pub fn lower(self, node: &dyn Fn(ConceptId) -> NodeId) -> PlanOperand {
        match self {
            Operand::Const(v) => PlanOperand::Const(v),
            Operand::Concept(c) => PlanOperand::Node(node(c)),
        }
    }
}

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

/// The operand as `fcmsim plan` writes it: the number, or the node's name (`name`).
pub fn show_operand(o: PlanOperand, name: &dyn Fn(NodeId) -> String) -> String {
    match o {
        PlanOperand::Const(v) => format!("{v}"),
        PlanOperand::Node(n) => name(n),
    }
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

    /// The value of its output `output` (`x.NAME`) in `state`: for a kind with an
    /// [`ArgType::Phases`](super::ArgType::Phases) argument, 1 while in phase `output`; the
    /// checker declares no output for the others, which keep this default.
    #[inline(always)]
    fn output(_state: &Self::State, _output: u32) -> Real {
        0.0
    }

    /// Calls `mark` with every node the step reads (what a plan that computes only the
    /// nodes its tick reads must keep).
    fn inputs(&self, mark: &mut dyn FnMut(NodeId));

    /// Its line in `fcmsim plan` after `KEYWORD NAME: ` (`set found, reset -`), naming
    /// nodes by `name`.
    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String;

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

/// A small node kind's concept in the checked model: what the statement `KEYWORD NAME =
/// CALL(...)` declares, built from its call's arguments, and what the compiler makes of it.
/// Its `Default` is the placeholder the checker declares the concept with before it binds
/// the arguments (every concept it names is the constant-1 concept).
pub trait SmallNode: Clone + Default + std::fmt::Debug + PartialEq {
    /// Its slot in the plan.
    type Slot: SmallSlot;

    /// The node from its call's arguments, bound to its signature and checked by the
    /// checker's one binder ([`NodeArgs`]); `None` after a diagnostic.
    fn bind(args: &mut dyn NodeArgs) -> Option<Self>;

    /// Appends the concepts it reads besides its edges to `out`, in a fixed order (the
    /// evaluation order follows it).
    fn inputs(&self, out: &mut Vec<ConceptId>);

    /// How many outputs `x.NAME` it has: its phases for a kind with an
    /// [`ArgType::Phases`](super::ArgType::Phases) argument (the checker declares no output
    /// for the others, which keep this default).
    fn outputs(&self) -> usize {
        0
    }

    /// Where its value comes from, in one line (`fcmsim check`'s table of concepts, the
    /// editor's hover): `latch: 1 from its set input until its reset`.
    fn describe(&self) -> String;

    /// Its slot in the plan, every concept mapped to its node by `node`.
    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> Self::Slot;
}

/// A node call's arguments, bound to its kind's signature by the checker. Each getter checks
/// the argument `name` of the signature against its [`ArgType`](super::ArgType) (its unit
/// and bound, its words, a readable concept), reports what is wrong, and gives `None` after
/// such a diagnostic, else `Some` of the value, `Some(None)` when the call leaves the
/// argument out (a required argument is always there: the binder reports it missing).
pub trait NodeArgs {
    /// An [`ArgType::Concept`](super::ArgType::Concept): a readable concept's name.
    fn concept(&mut self, name: &str) -> Option<Option<ConceptId>>;
    /// An [`ArgType::Quantity`](super::ArgType::Quantity): a number in the argument's unit
    /// (SI), inside its bound.
    fn quantity(&mut self, name: &str) -> Option<Option<Real>>;
    /// An [`ArgType::Operand`](super::ArgType::Operand): a number or a readable concept, in
    /// the node's unit, which the operands must share (the checker gives the node that
    /// unit, and with fixed numbers for every operand, the range they span).
    fn operand(&mut self, name: &str) -> Option<Option<Operand>>;
    /// An [`ArgType::Word`](super::ArgType::Word): the word's index in its list.
    fn word(&mut self, name: &str) -> Option<Option<usize>>;
    /// An [`ArgType::Flag`](super::ArgType::Flag).
    fn flag(&mut self, name: &str) -> Option<Option<bool>>;
    /// An [`ArgType::Whole`](super::ArgType::Whole).
    fn whole(&mut self, name: &str) -> Option<Option<u32>>;
    /// The [`ArgType::Phases`](super::ArgType::Phases) of the call: each phase's name and
    /// duration in seconds (the phases that are wrong reported and left out).
    fn phases(&mut self) -> Option<Vec<(String, Operand)>>;
    /// The statement's draw period, for a signature with `resample`: `per 2 s` in seconds,
    /// `None` for `per tick` or none written.
    fn period(&mut self) -> Option<Option<Real>>;
    /// A knowledge kind's port for `device` (its [`PortSpec`](super::PortSpec)): the concept
    /// written after `<-` that binds that device, if any. The first call of `port` or
    /// `radio` binds every input against the signature's ports (each one of them, each port
    /// once) and checks the radio; `None` after a diagnostic there.
    fn port(&mut self, device: super::Device) -> Option<Option<ConceptId>>;
    /// The broadcast actuator written after `->`, if any (checked to be one).
    fn radio(&mut self) -> Option<Option<ConceptId>>;
    /// The node's name as written (`room`).
    fn name(&self) -> &str;
    /// Reports that the node lacks something it needs (an input, a radio): `message` at the
    /// node's name (at its call when `at_call`), with `label` and an optional `help`.
    fn missing(&mut self, message: String, label: &str, help: Option<&str>, at_call: bool);
    /// Reports a wrong value, for a check the argument types do not say: `message` at the
    /// argument `arg` (at the call when `None` or not given), with `label` and an optional
    /// `help`.
    fn bad_value(&mut self, arg: Option<&str>, message: String, label: &str, help: Option<&str>);
}

/// A knowledge node kind's concept in the checked model (`hmm`, `landmarks`): what the
/// statement `knowledge NAME = CALL(...) <- INPUTS [-> RADIO]` declares, built from its
/// call's arguments and its ports (its inputs bound by device, [`NodeArgs::port`]), and what
/// the compiler makes of it. Its `Default` is the placeholder the checker declares the
/// concept with before it binds the arguments (every input the constant-1 concept, every
/// setting the signature's default). Its outputs (`NAME.FIELD`) are its signature's.
pub trait KnowledgeNode: Clone + Default + std::fmt::Debug + PartialEq {
    /// Its slot in the plan.
    type Slot: SwarmSlot;

    /// The node from its call's arguments and its ports, bound to its signature and checked
    /// by the checker's one binder ([`NodeArgs`]); `None` after a diagnostic.
    fn bind(args: &mut dyn NodeArgs) -> Option<Self>;

    /// Appends the concepts it reads besides its edges to `out`, in a fixed order (the
    /// evaluation order follows it).
    fn inputs(&self, out: &mut Vec<ConceptId>);

    /// The broadcast actuator it sends through, if any.
    fn radio(&self) -> Option<ConceptId>;

    /// Where its value comes from, in one line (`fcmsim check`'s table, the editor's hover).
    fn describe(&self) -> String;

    /// Its slot in the plan, every concept mapped to its node by `node`.
    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> Self::Slot;
}

/// A knowledge node kind's slot in the plan: its configuration and bindings, to which the
/// evaluator binds the kind's swarm runtime (`crate::knowledge::SwarmRuntime`, whose `Slot`
/// it is).
pub trait SwarmSlot: Clone + std::fmt::Debug + PartialEq {
    /// Calls `mark` with every node the runtime's step reads of the plan's values (what a
    /// plan that computes only the nodes its tick reads must keep).
    fn inputs(&self, mark: &mut dyn FnMut(NodeId));

    /// The broadcast actuator its messages leave through, if any.
    fn radio(&self) -> Option<NodeId>;

    /// Its line in `fcmsim plan` after `KEYWORD NAME: `, naming nodes by `name`.
    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String;
}
