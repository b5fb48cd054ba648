//! The plan evaluator: one value buffer for the whole swarm and a [`Controller`] that steps
//! every robot once per tick.
//!
//! NOTE: per tick the evaluator walks the plan's flat arrays with `match` on small `Copy`
//! enums; it allocates nothing and calls nothing through a vtable. Feedforward plans store
//! values node-major (one column of `robots` values per node) and run node by node, each node
//! for every robot before the next: robots are independent within a tick, so a computed node
//! is one pass over contiguous columns that the compiler vectorises, with no branch left
//! per robot: all of a robot's terms combined in registers for a node of up to four
//! incoming edges (`combine_k`), else a pass per edge. Gate rows and the gate columns of a
//! tabulated program are computed once per tick, before the gated nodes. Iterative rules store values robot-major and
//! run robot by robot (each robot converges on its own row). Randomness comes only from the
//! generator handed to [`PlanController::new`]: random concepts in evaluation order, each
//! drawing for the robots in robot order (iterative rules: robot by robot), so a trial is a
//! pure function of its seed.

use crate::check::model::{Activation, Combine, UpdateRule};
use crate::compile::gate::GateTable;
use crate::compile::plan::{
    ActuatorId, ActuatorKind, GateId, NodeId, NodeKind, Plan, PlanEdge, PlanNode, SlotKind,
    run_gate_program,
};
use crate::knowledge::{KnowledgeBinding, Sent, SwarmRuntime};
use crate::math::Real;
use crate::nodes::Kind;
use crate::nodes::slot::{SmallNode, SmallSlot, Strided, Vals, column};
use crate::rng::Rng;
use crate::sim::Reads;
use crate::sim::frame::{ActuatorFrame, Controller, SensorFrame};

// The small nodes' per-robot states and steps live in the catalogue.
/// An event a node recorded during a tick (read through [`PlanController::events`]).
pub use crate::knowledge::NodeEvent;
pub use crate::nodes::{counter::CounterState, random::RandomState, timer::TimerState};

/// Declares the small node kinds' state buffers and the evaluator's dispatch over them from
/// the list of kinds ([`crate::nodes::with_node_kinds!`]): [`SmallStates`] (owned, in
/// [`SwarmState`], one field per kind named after its file) and the borrowed slices that
/// `Slots` steps for one tick, both slot-major (the slot of rank `i` of its kind holds
/// `field[i * robots + robot]`), and the closed `match` over [`SlotKind`] whose arms call
/// the kind's [`SmallSlot`] methods (`SmallSlices::update`, `step_column`, `value`;
/// monomorphised and inlined, so a kind's arm is its file's code). The knowledge kinds'
/// arms are those of `runtimes!`.
macro_rules! small_states {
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
        /// The per-robot states of the small node kinds, slot-major.
        #[derive(Clone, Debug, PartialEq)]
        pub struct SmallStates {
            $($(#[$meta])* pub $file: Vec<State<crate::nodes::$file::$node>>,)*
        }

        impl SmallStates {
            fn new(plan: &Plan, robots: usize) -> SmallStates {
                SmallStates {
                    $($(#[$meta])* $file: vec![Default::default(); plan.count(Kind::$kind) * robots],)*
                }
            }
            fn borrow(&mut self) -> SmallSlices<'_> {
                SmallSlices {
                    $($(#[$meta])* $file: &mut self.$file,)*
                }
            }
        }

        /// [`SmallStates`] borrowed for one tick.
        struct SmallSlices<'a> {
            $($(#[$meta])* $file: &'a mut [State<crate::nodes::$file::$node>],)*
        }

        impl SmallSlices<'_> {
            /// Advances state `k` of a small kind's slot by one tick (one robot, reading
            /// `vals`); nothing for the knowledge kinds.
            #[inline(always)]
            fn update<V: Vals + ?Sized>(&mut self, kind: &SlotKind, k: usize, vals: &V, rng: &mut Rng) {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(spec) => spec.step(&mut self.$file[k], vals, rng),)*
                    $($(#[$kmeta])* SlotKind::$kkind(_) => {})*
                }
            }

            /// Feedforward: steps the states `cols` (every robot's) of a small kind's slot,
            /// writing its new column into `out`; nothing for the knowledge kinds.
            #[inline(always)]
            fn step_column(
                &mut self,
                kind: &SlotKind,
                cols: std::ops::Range<usize>,
                (values, robots): (&[Real], usize),
                out: &mut [Real],
                rng: &mut Rng,
            ) {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(spec) => {
                        spec.step_column(&mut self.$file[cols], values, robots, out, rng)
                    })*
                    $($(#[$kmeta])* SlotKind::$kkind(_) => {})*
                }
            }

            /// Feedforward: output `output` of the states `cols` (every robot's) of a small
            /// kind's slot into `out`; nothing for the knowledge kinds.
            #[inline(always)]
            fn output_column(&self, kind: &SlotKind, cols: std::ops::Range<usize>, output: u32, out: &mut [Real]) {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(_) => {
                        for (o, st) in out.iter_mut().zip(&self.$file[cols]) {
                            *o = <<crate::nodes::$file::$node as SmallNode>::Slot as SmallSlot>::output(st, output);
                        }
                    })*
                    $($(#[$kmeta])* SlotKind::$kkind(_) => {})*
                }
            }

            /// Output `output` of state `k` of a small kind's slot; `None` for the knowledge
            /// kinds.
            #[inline(always)]
            fn output(&self, kind: &SlotKind, k: usize, output: u32) -> Option<Real> {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(_) => {
                        Some(<<crate::nodes::$file::$node as SmallNode>::Slot as SmallSlot>::output(&self.$file[k], output))
                    })*
                    $($(#[$kmeta])* SlotKind::$kkind(_) => None,)*
                }
            }

            /// The value of state `k` of a small kind's slot; `None` for the knowledge kinds.
            #[inline(always)]
            fn value(&self, kind: &SlotKind, k: usize) -> Option<Real> {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(_) => {
                        Some(<<crate::nodes::$file::$node as SmallNode>::Slot as SmallSlot>::value(&self.$file[k]))
                    })*
                    $($(#[$kmeta])* SlotKind::$kkind(_) => None,)*
                }
            }
        }
    };
}

crate::nodes::with_node_kinds!(small_states);

/// The per-robot state of the small kind whose concept in the model is `N`.
type State<N> = <<N as SmallNode>::Slot as SmallSlot>::State;

/// Declares the knowledge kinds' buffers and the evaluator's dispatch over them from the list
/// of runtimes ([`crate::knowledge::with_runtimes!`]): [`RuntimeOutputs`] (the per-robot
/// outputs, in [`SwarmState`], one field per runtime named after its file, slot-major like
/// the small kinds' states), [`Runtimes`] (one runtime per node, in slot order, in
/// [`PlanController`]), [`RuntimesOf`] (what [`PlanController::runtimes`] reads), and the
/// closed `match`es over [`SlotKind`] and [`Kind`] whose arms call the runtime's
/// [`SwarmRuntime`] methods on its concrete type (`Runtimes::update`, `step_column`;
/// `RuntimeOutputs::value`, `output_column`, `sent`, `send_one`; monomorphised and inlined,
/// so a runtime's arm is its file's loop). A small kind falls through them (they answer
/// `false` or `None`) to [`SmallSlices`].
macro_rules! runtimes {
    ($(
        $(#[$meta:meta])*
        $kind:ident => $(#[$fmeta:meta])* $file:ident: $rt:ident,
    )*) => {
        /// The knowledge nodes' per-robot outputs, by runtime, slot-major: the node of rank
        /// `i` of its kind holds `field[i * robots + robot]`.
        #[derive(Clone, Debug, PartialEq)]
        pub struct RuntimeOutputs {
            $($(#[$meta])* pub $file: Vec<Outputs<crate::knowledge::$file::$rt>>,)*
        }

        impl RuntimeOutputs {
            fn new(plan: &Plan, robots: usize) -> RuntimeOutputs {
                RuntimeOutputs {
                    $($(#[$meta])* $file: vec![
                        <crate::knowledge::$file::$rt as SwarmRuntime>::NONE;
                        plan.count(Kind::$kind) * robots
                    ],)*
                }
            }

            /// Output `output` (its value when `None`) of entry `k` of a knowledge kind's
            /// slot; `None` for the small kinds.
            #[inline(always)]
            fn value(&self, kind: &SlotKind, k: usize, output: Option<u32>) -> Option<Real> {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(_) => {
                        type R = crate::knowledge::$file::$rt;
                        let o = &self.$file[k];
                        Some(match output {
                            None => <R as SwarmRuntime>::value(o),
                            Some(i) => <R as SwarmRuntime>::output(o, i),
                        })
                    })*
                    _ => None,
                }
            }

            /// Feedforward: output `output` of the entries `cols` (every robot's) of a
            /// knowledge kind's slot into `out`; `false` for the small kinds.
            #[inline(always)]
            fn output_column(
                &self,
                kind: &SlotKind,
                cols: std::ops::Range<usize>,
                output: u32,
                out: &mut [Real],
            ) -> bool {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(_) => {
                        type R = crate::knowledge::$file::$rt;
                        <R as SwarmRuntime>::output_column(&self.$file[cols], output, out);
                        true
                    })*
                    _ => false,
                }
            }

            /// What entry `k` of a knowledge node of `kind` adds to the actuator frame.
            #[inline(always)]
            fn sent(&self, kind: Kind, k: usize) -> Sent {
                match kind {
                    $($(#[$meta])* Kind::$kind => {
                        <crate::knowledge::$file::$rt as SwarmRuntime>::sent(&self.$file[k])
                    })*
                    #[allow(unreachable_patterns)]
                    _ => Sent::NONE,
                }
            }

            /// The actuator frame's `knows`, `estimate` and `broadcast` of a plan with one
            /// knowledge node, `s` (`open(r)`: its radio is open for robot `r`), its kind
            /// matched once.
            #[inline(always)]
            fn send_one(
                &self,
                s: &Sender,
                robots: usize,
                out: &mut ActuatorFrame,
                open: impl Fn(usize) -> bool,
            ) {
                let cols = s.index * robots..(s.index + 1) * robots;
                let open = s.radio.is_some().then_some(open);
                match s.kind {
                    $($(#[$meta])* Kind::$kind => {
                        send_column::<crate::knowledge::$file::$rt>(&self.$file[cols], out, open)
                    })*
                    #[allow(unreachable_patterns)]
                    _ => {}
                }
            }
        }

        /// The knowledge nodes' swarm runtimes, by runtime, each in slot order (a node's
        /// rank among its kind's slots, [`crate::compile::plan::Slot::index`], is its index).
        #[derive(Clone, Debug)]
        pub struct Runtimes {
            $($(#[$meta])* $file: Vec<crate::knowledge::$file::$rt>,)*
        }

        impl Runtimes {
            /// One runtime per knowledge slot of `plan`, bound to the trial by `binding`.
            fn new(plan: &Plan, binding: &KnowledgeBinding, robots: usize) -> Runtimes {
                let mut runtimes = Runtimes {
                    $($(#[$meta])* $file: Vec::new(),)*
                };
                for slot in &plan.slots {
                    match &slot.kind {
                        $($(#[$meta])* SlotKind::$kind(s) => {
                            type R = crate::knowledge::$file::$rt;
                            runtimes.$file.push(<R as SwarmRuntime>::bind(s, binding, robots));
                        })*
                        _ => {}
                    }
                }
                runtimes
            }

            /// What the plan's knowledge nodes read of the sensor frame beyond what every
            /// plan gets ([`SwarmRuntime::READS`] of each).
            pub fn reads(plan: &Plan) -> Reads {
                let mut reads = Reads {
                    odometry: false,
                    bearings: false,
                };
                for slot in &plan.slots {
                    let r = match &slot.kind {
                        $($(#[$meta])* SlotKind::$kind(_) => {
                            <crate::knowledge::$file::$rt as SwarmRuntime>::READS
                        })*
                        _ => continue,
                    };
                    reads.odometry |= r.odometry;
                    reads.bearings |= r.bearings;
                }
                reads
            }

            /// The plan's knowledge nodes as the actuator frame sees them, kind by kind in
            /// the list's order, each kind's in slot order.
            fn senders(plan: &Plan) -> Vec<Sender> {
                let always =
                    |radio: Option<NodeId>| radio.is_none_or(|r| plan.incoming(r).is_empty());
                let mut senders = Vec::new();
                $(
                    $(#[$meta])*
                    for (index, s) in
                        plan.slots.iter().filter(|s| matches!(s.kind, SlotKind::$kind(_))).enumerate()
                    {
                        let radio = s.kind.radio();
                        senders.push(Sender { kind: Kind::$kind, index, radio, always: always(radio) });
                    }
                )*
                senders
            }

            /// Advances entry `k` of a knowledge kind's slot of rank `index` by one tick (one
            /// robot, `r`, reading `vals`); `false` for the small kinds.
            #[allow(clippy::too_many_arguments)]
            #[inline(always)]
            fn update<V: Vals + ?Sized>(
                &mut self,
                outs: &mut RuntimeOutputs,
                kind: &SlotKind,
                (index, k): (usize, usize),
                frame: &SensorFrame,
                r: usize,
                vals: &V,
                rng: &mut Rng,
            ) -> bool {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(slot) => {
                        type R = crate::knowledge::$file::$rt;
                        let out = &mut outs.$file[k];
                        match self.$file.get_mut(index) {
                            Some(rt) => <R as SwarmRuntime>::step(rt, slot, frame, r, vals, rng, out),
                            None => *out = <R as SwarmRuntime>::NONE,
                        }
                        true
                    })*
                    _ => false,
                }
            }

            /// Feedforward: steps every robot of a knowledge kind's slot of rank `index`
            /// (entries `cols`), reading the node-major `values`, writing the node's column
            /// into `out`; `false` for the small kinds.
            #[inline(always)]
            fn step_column(
                &mut self,
                outs: &mut RuntimeOutputs,
                kind: &SlotKind,
                (index, cols): (usize, std::ops::Range<usize>),
                (frame, values): (&SensorFrame, &[Real]),
                out: &mut [Real],
                rng: &mut Rng,
            ) -> bool {
                match kind {
                    $($(#[$meta])* SlotKind::$kind(slot) => {
                        type R = crate::knowledge::$file::$rt;
                        let outs = &mut outs.$file[cols];
                        match self.$file.get_mut(index) {
                            Some(rt) => {
                                <R as SwarmRuntime>::step_column(rt, slot, frame, values, outs, out, rng)
                            }
                            None => {
                                outs.fill(<R as SwarmRuntime>::NONE);
                                out.fill(<R as SwarmRuntime>::value(&<R as SwarmRuntime>::NONE));
                            }
                        }
                        true
                    })*
                    _ => false,
                }
            }

            /// Whether a node of the plan records events.
            fn records_events(&self) -> bool {
                [$($(#[$meta])* {
                    type R = crate::knowledge::$file::$rt;
                    <R as SwarmRuntime>::RECORDS_EVENTS && !self.$file.is_empty()
                },)*]
                .contains(&true)
            }

            /// Calls `f` with the events of the last tick, runtime by runtime in the list's
            /// order, each runtime's nodes in slot order.
            fn events<'s>(&'s self, f: &mut impl FnMut(NodeEvent<'s>)) {
                $(
                    $(#[$meta])*
                    for rt in &self.$file {
                        SwarmRuntime::events(rt, f);
                    }
                )*
            }
        }

        $(
            $(#[$meta])*
            impl RuntimesOf<crate::knowledge::$file::$rt> for Runtimes {
                fn of(&self) -> &[crate::knowledge::$file::$rt] {
                    &self.$file
                }
                fn of_mut(&mut self) -> &mut [crate::knowledge::$file::$rt] {
                    &mut self.$file
                }
            }
        )*
    };
}

crate::knowledge::with_runtimes!(runtimes);

/// The per-robot outputs of the knowledge runtime `R`.
type Outputs<R> = <R as SwarmRuntime>::Outputs;

/// [`Runtimes`] holds the nodes whose runtime is `R` ([`PlanController::runtimes`]).
pub trait RuntimesOf<R> {
    /// The nodes' runtimes, in slot order.
    fn of(&self) -> &[R];
    /// The same, mutable.
    fn of_mut(&mut self) -> &mut [R];
}

/// [`RuntimeOutputs::send_one`] for the runtime `R`: one loop over the robots. `open` is
/// `None` for a node without a radio, whose messages are never read.
#[inline(always)]
fn send_column<R: SwarmRuntime>(
    outs: &[R::Outputs],
    out: &mut ActuatorFrame,
    open: Option<impl Fn(usize) -> bool>,
) {
    let Some(open) = open else {
        for (o, (knows, estimate)) in outs.iter().zip(out.knows.iter_mut().zip(&mut out.estimate)) {
            let sent = R::sent(o);
            *knows = sent.knows;
            *estimate = sent.estimate;
        }
        out.broadcast.fill(None);
        return;
    };
    let frame = out
        .knows
        .iter_mut()
        .zip(&mut out.estimate)
        .zip(&mut out.broadcast);
    for (r, (o, ((knows, estimate), broadcast))) in outs.iter().zip(frame).enumerate() {
        let sent = R::sent(o);
        *knows = sent.knows;
        *estimate = sent.estimate;
        *broadcast = if open(r) { sent.broadcast } else { None };
    }
}

/// Everything a plan remembers between ticks, for the whole swarm.
///
/// Node values are node-major for feedforward plans, `values[node * robots + robot]`, and
/// robot-major for iterative rules, `values[robot * n + node]` ([`SwarmState::index`]).
/// Slot states are kept by kind, slot-major: the timer of rank `i`
/// ([`crate::compile::plan::Slot::index`]) holds `small.timer[i * robots + robot]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SwarmState {
    pub robots: usize,
    /// Nodes per robot.
    pub n: usize,
    /// Whether `values` and `prev` are node-major (feedforward) or robot-major (iterative).
    pub node_major: bool,
    /// Values of the current tick (after a step: the tick just computed).
    pub values: Vec<Real>,
    /// Values of the previous tick (read by delayed edges); 0 before the first tick.
    pub prev: Vec<Real>,
    pub small: SmallStates,
    /// The knowledge nodes' outputs, by kind, slot-major.
    pub outputs: RuntimeOutputs,
    /// Ticks stepped so far.
    pub tick: u64,
}

impl SwarmState {
    /// A fresh state: every value 0, timers before their first phase.
    pub fn new(plan: &Plan, robots: usize) -> SwarmState {
        let n = plan.len();
        SwarmState {
            robots,
            n,
            node_major: matches!(plan.update, UpdateRule::FeedForward),
            values: vec![0.0; robots * n],
            prev: vec![0.0; robots * n],
            small: SmallStates::new(plan, robots),
            outputs: RuntimeOutputs::new(plan, robots),
            tick: 0,
        }
    }

    /// Where `node`'s value of `robot` sits in `values` and `prev`.
    #[inline]
    pub fn index(&self, robot: usize, node: NodeId) -> usize {
        layout_index(self.node_major, self.n, self.robots, robot, node.0 as usize)
    }

    /// Value of `node` for `robot` in the last computed tick.
    pub fn value(&self, robot: usize, node: NodeId) -> Real {
        self.values[self.index(robot, node)]
    }
}

#[inline(always)]
fn layout_index(node_major: bool, n: usize, robots: usize, robot: usize, node: usize) -> usize {
    if node_major {
        node * robots + robot
    } else {
        robot * n + node
    }
}

/// A compiled controller for a swarm.
pub struct PlanController {
    plan: Plan,
    state: SwarmState,
    rng: Rng,
    /// The knowledge nodes' swarm runtimes.
    runtimes: Runtimes,
    /// Scratch used when the gate program is not tabulated: robot `r`'s region of `gate_on`
    /// (`gates + 1` entries, 1 = open; the last entry is always 1 and stands for ungated
    /// edges, [`crate::compile::plan::GateId::NONE`]) and of `winner` (one per actuator).
    gate_on: Vec<Real>,
    winner: Vec<u16>,
    /// Per robot: the gate table row chosen this tick (`u32::MAX`: see the scratch). 32
    /// bits (a table has at most 2^10 rows), so the pass that computes them takes four
    /// robots per SSE register.
    rows: Vec<u32>,
    /// Feedforward: every gate's mask as a column per gate (`gates + 1` columns of `robots`
    /// values, the last all 1), filled from the chosen rows before the actuators run.
    gate_cols: Vec<Real>,
    /// Feedforward scratch: whether any edge drove the node being computed, per robot (max
    /// and min combines).
    driven: Vec<bool>,
    /// Scratch for the iterative rules: one robot's next round.
    next: Vec<Real>,
    /// Nodes whose value is read from the frame (sensors, streams): index, kind, range.
    sources: Vec<(usize, NodeKind, Real, Real)>,
    /// Iterative rules: the stateful and derived nodes (those [`Slots::value`] answers),
    /// index and kind, in node order (which is the slots' update order).
    held: Vec<(usize, NodeKind)>,
    /// Feedforward: the other nodes (minus the constant) in evaluation order; the gate
    /// program runs before `steps[gate_step]`.
    steps: Vec<usize>,
    gate_step: usize,
    /// Actuator indices of the wheels, for the trace rule.
    left_act: Option<ActuatorId>,
    right_act: Option<ActuatorId>,
    /// The knowledge nodes, kind by kind in the order of the runtimes' list, each kind's in
    /// slot order: what each contributes to the actuator frame (`knows`, `estimate`,
    /// `broadcast`).
    senders: Vec<Sender>,
    /// A gate table of at most [`SMALL_ROWS`] rows by gate, as bits: bit `row` of
    /// `gate_bits[g]` is gate `g` of row `row` (1 open, 0 closed; rows past the table 1);
    /// empty for larger tables, without one, and for a table that holds other values.
    gate_bits: Vec<u32>,
    /// With a gate table: per gate, the first gate whose column of the table is the same
    /// (itself if none). Only those columns of `gate_cols` are filled and read.
    gate_rep: Vec<usize>,
    /// Per gate table row: the behaviour the trace rule picks from its winners (empty
    /// without a table; the scratch rows, `usize::MAX`, are picked tick by tick).
    row_behaviour: Vec<u16>,
    /// `row_behaviour` of a gate table of at most [`SMALL_ROWS`] rows, in a fixed-size
    /// array (every row a step chooses is then a table row, so the trace rule is a lookup
    /// without a bounds check).
    behaviour_small: Option<[u16; SMALL_ROWS]>,
    /// Feedforward with one robot: [`feedforward_row`] instead of the swarm pass.
    row_pass: bool,
    /// The swarm pass combines a node of at most four edges in one pass ([`combine_k`]);
    /// off only to compare with the general path (tests).
    fuse: bool,
}

/// NOTE: the trace rule: the top-level entry that won the left wheel, else the one that won
/// the right wheel, else none (`u16::MAX`). `winners` holds one entry per actuator.
#[inline(always)]
fn pick_behaviour(winners: &[u16], left: Option<ActuatorId>, right: Option<ActuatorId>) -> u16 {
    let get = |a: Option<ActuatorId>| a.map_or(u16::MAX, |a| winners[a.0 as usize]);
    let b = get(left);
    if b != u16::MAX { b } else { get(right) }
}

/// The largest gate table laid out by gate ([`PlanController`]'s `gate_bits`): four
/// conditions.
///
/// NOTE: a small table's gate column is a word of bits, so a robot's mask is a shift of
/// that word by its row (`row % SMALL_ROWS`): no multiplication by the stride, no bounds
/// check, and, with AVX2's per-lane shifts, eight robots per instruction where a gather
/// from the table is a load per robot.
const SMALL_ROWS: usize = 16;

/// A knowledge node as the actuator frame sees it.
#[derive(Clone, Copy, Debug)]
struct Sender {
    kind: Kind,
    /// Its rank among the slots of its kind.
    index: usize,
    radio: Option<NodeId>,
    /// Its broadcast actuator has no incoming edge, so it is always open.
    always: bool,
}

impl PlanController {
    /// A controller for `robots` robots. `knowledge` binds the plan's knowledge nodes to
    /// the trial (their HMM, the world's blobs); `rng` is the trial's controller stream.
    /// Every frame later passed to [`Controller::step`] must be sized for `robots` robots (as
    /// the simulator's are).
    pub fn new(plan: Plan, knowledge: KnowledgeBinding, robots: usize, rng: Rng) -> PlanController {
        let n = plan.len();
        let mut state = SwarmState::new(&plan, robots);
        // The constant node is written once, in both buffers, and never recomputed.
        for (i, node) in plan.nodes.iter().enumerate() {
            if node.kind == NodeKind::One {
                for r in 0..robots {
                    let k = state.index(r, NodeId(i as u32));
                    state.values[k] = 1.0;
                    state.prev[k] = 1.0;
                }
            }
        }
        let act = |kind| {
            plan.actuators
                .iter()
                .position(|a| a.kind == kind)
                .map(|i| ActuatorId(i as u16))
        };
        use crate::check::model::Side;
        let left_act = act(ActuatorKind::Wheel(Side::Left));
        let right_act = act(ActuatorKind::Wheel(Side::Right));
        let senders = Runtimes::senders(&plan);
        let sources = plan
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.kind.is_source())
            .map(|(i, n)| (i, n.kind, n.lo, n.hi))
            .collect();
        let held = plan
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| matches!(n.kind, NodeKind::Slot(_) | NodeKind::Output { .. }))
            .map(|(i, n)| (i, n.kind))
            .collect();
        let steps: Vec<usize> = (0..n)
            .filter(|&i| !plan.nodes[i].kind.is_source() && plan.nodes[i].kind != NodeKind::One)
            .collect();
        let gate_step = steps.iter().filter(|&&i| i < plan.gate_at as usize).count();
        let stride = plan.gates.len() + 1;
        let mut gate_on = vec![0.0; stride * robots];
        for r in 0..robots {
            gate_on[r * stride + stride - 1] = 1.0;
        }
        let row_behaviour = plan.gate_table.as_ref().map_or(Vec::new(), |t| {
            t.winners
                .chunks_exact(t.actuators.max(1))
                .map(|w| pick_behaviour(w, left_act, right_act))
                .collect()
        });
        let behaviour_small = (plan.gate_table.is_some() && row_behaviour.len() <= SMALL_ROWS)
            .then(|| {
                let mut small = [u16::MAX; SMALL_ROWS];
                small[..row_behaviour.len()].copy_from_slice(&row_behaviour);
                small
            });
        let gate_bits = match &plan.gate_table {
            Some(t) if t.gates.len() <= SMALL_ROWS * t.stride => {
                gate_bits(&t.gates, t.stride, plan.gates.len())
            }
            _ => Vec::new(),
        };
        // NOTE: the gates of one instance on its two wheels are opened by the same
        // conditions, so their columns agree in every row: semantic search gathers 4 of its
        // 8 columns.
        let gate_rep = plan.gate_table.as_ref().map_or(Vec::new(), |t| {
            let same = |g: usize, h: usize| {
                let col = |g: usize| {
                    t.gates
                        .chunks_exact(t.stride)
                        .map(move |row| row[g].to_bits())
                };
                col(g).eq(col(h))
            };
            (0..plan.gates.len())
                .map(|g| (0..g).find(|&h| same(g, h)).unwrap_or(g))
                .collect()
        });
        let runtimes = Runtimes::new(&plan, &knowledge, robots);
        PlanController {
            gate_on,
            winner: vec![u16::MAX; plan.actuators.len() * robots],
            rows: vec![u32::MAX; robots],
            gate_cols: vec![1.0; stride * robots],
            driven: vec![false; robots],
            next: vec![0.0; n],
            sources,
            held,
            steps,
            gate_step,
            left_act,
            right_act,
            senders,
            row_behaviour,
            behaviour_small,
            gate_bits,
            gate_rep,
            row_pass: robots == 1,
            fuse: true,
            runtimes,
            plan,
            state,
            rng,
        }
    }

    /// From now on, a feedforward plan computes only the nodes its tick reads
    /// ([`Plan::read_nodes`]); the others keep the value 0 in [`SwarmState`]. For a run whose
    /// product is the robots' results, not the nodes' values (an experiment's trials, the
    /// bench), not for a trace that records concepts. Iterative rules compute every node.
    ///
    /// NOTE: what is left out is read by nothing that is computed, and computing a node has
    /// no other effect (stateful nodes, the only ones that change state or draw random
    /// numbers, are always read), so every robot's wheels, broadcasts and knowledge are the
    /// same bits. The study's graphs leave out five or six of their nodes: three unused
    /// outputs of the knowledge node, the walking phase of the pace timer and the camera and
    /// inbox counts (the knowledge node reads sightings and messages from the frame);
    /// `fcmsim plan` lists them.
    pub fn skip_unread(&mut self) {
        if !self.state.node_major {
            return;
        }
        let read = self.plan.read_nodes();
        let is_read = |i: usize| read.get(i).copied().unwrap_or(true);
        self.steps.retain(|&i| is_read(i));
        self.sources.retain(|s| is_read(s.0));
        let gate_at = self.plan.gate_at as usize;
        self.gate_step = self.steps.iter().filter(|&&i| i < gate_at).count();
    }

    /// The compiled plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The swarm's state after the last step.
    pub fn state(&self) -> &SwarmState {
        &self.state
    }

    /// Whether some node of the plan records events (today: a landmark node's meetings).
    pub fn records_events(&self) -> bool {
        self.runtimes.records_events()
    }

    /// Calls `f` with every event the nodes recorded in the last tick, kind by kind in the
    /// order of the runtimes' list, each kind's nodes in slot order: the one drain the trial
    /// loop reads, whatever kinds of node record.
    pub fn events<'s>(&'s self, mut f: impl FnMut(NodeEvent<'s>)) {
        self.runtimes.events(&mut f);
    }

    /// The live state of the knowledge nodes whose runtime is `R`, in slot order:
    /// `runtimes::<SwarmKnowledge>()` (beliefs, learned objects), `runtimes::<SwarmLandmarks>()`
    /// (labels, descriptions).
    pub fn runtimes<R>(&self) -> &[R]
    where
        Runtimes: RuntimesOf<R>,
    {
        self.runtimes.of()
    }

    /// [`PlanController::runtimes`], mutable: to put a robot's belief in a given state
    /// (experiments that start robots elsewhere, tests).
    pub fn runtimes_mut<R>(&mut self) -> &mut [R]
    where
        Runtimes: RuntimesOf<R>,
    {
        self.runtimes.of_mut()
    }
}

/// The stateful slots of the swarm, borrowed for one tick.
struct Slots<'a> {
    plan: &'a Plan,
    robots: usize,
    frame: &'a SensorFrame,
    small: SmallSlices<'a>,
    outs: &'a mut RuntimeOutputs,
    runtimes: &'a mut Runtimes,
    rng: &'a mut Rng,
}

impl Slots<'_> {
    /// Advances robot `r`'s slot of a stateful node by one tick, reading its inputs from
    /// `vals` (robot `r`'s values).
    #[inline(always)]
    fn update<V: Vals + ?Sized>(&mut self, kind: NodeKind, r: usize, vals: &V) {
        let NodeKind::Slot(s) = kind else {
            return;
        };
        let slot = &self.plan.slots[s.0 as usize];
        let k = slot.index as usize * self.robots + r;
        let (index, frame) = (slot.index as usize, self.frame);
        if !self
            .runtimes
            .update(self.outs, &slot.kind, (index, k), frame, r, vals, self.rng)
        {
            self.small.update(&slot.kind, k, vals, self.rng);
        }
    }

    /// Feedforward: steps a stateful or derived node for every robot, in robot order,
    /// reading the node-major `values` and writing the node's new column into `out`.
    #[inline(always)]
    fn eval_node(&mut self, kind: NodeKind, values: &[Real], out: &mut [Real]) {
        let robots = self.robots;
        let plan = self.plan;
        let col = |index: u32| index as usize * robots..(index as usize + 1) * robots;
        // One loop per node (the kind is matched once per node, not once per robot).
        match kind {
            NodeKind::Output { slot, output } => {
                let slot = &plan.slots[slot.0 as usize];
                let cols = col(slot.index);
                if !self
                    .outs
                    .output_column(&slot.kind, cols.clone(), output, out)
                {
                    self.small.output_column(&slot.kind, cols, output, out);
                }
            }
            NodeKind::Slot(s) => {
                let slot = &plan.slots[s.0 as usize];
                let cols = col(slot.index);
                let (index, frame) = (slot.index as usize, self.frame);
                let done = self.runtimes.step_column(
                    self.outs,
                    &slot.kind,
                    (index, cols.clone()),
                    (frame, values),
                    out,
                    self.rng,
                );
                if !done {
                    self.small
                        .step_column(&slot.kind, cols, (values, robots), out, self.rng);
                }
            }
            // Sources, the constant and computed nodes are not evaluated here.
            _ => out.fill(0.0),
        }
    }

    /// Robot `r`'s value of a stateful or derived node (after the slot's update); `None`
    /// for other nodes.
    #[inline(always)]
    fn value(&self, kind: NodeKind, r: usize) -> Option<Real> {
        let (slot, output) = match kind {
            NodeKind::Slot(s) => (s, None),
            NodeKind::Output { slot, output } => (slot, Some(output)),
            _ => return None,
        };
        let slot = &self.plan.slots[slot.0 as usize];
        let k = slot.index as usize * self.robots + r;
        if let Some(v) = self.outs.value(&slot.kind, k, output) {
            return Some(v);
        }
        match output {
            None => self.small.value(&slot.kind, k),
            Some(o) => self.small.output(&slot.kind, k, o),
        }
    }
}

/// Clamps to `[lo, hi]`: every node value and so every wheel command passes here. NaN (from
/// `0 * inf` or `inf - inf` in an overflowing weighted sum) becomes 0 clamped into the range
/// (a wheel stops instead of running full reverse); `inf` and `-inf` saturate to `hi` and `lo`.
/// Finite values are unchanged.
#[inline(always)]
fn clamp(x: Real, lo: Real, hi: Real) -> Real {
    // Written with comparisons (not `max`/`min`) so that it compiles to a select and
    // maxss/minss and still vectorises.
    let x = if x.is_nan() { 0.0 } else { x };
    let x = if x > lo { x } else { lo };
    if x < hi { x } else { hi }
}

/// `combine` over the enabled incoming edges of `edges`, each term `w * g(src)` where `g` is
/// the identity, or `2v - 1` when `RESCALE`. No enabled edge gives 0. `GATED` and `DELAYED`
/// say whether any edge of the node is gated or delayed (the common node has neither).
///
/// One robot's row; the iterative rules use it. [`combine_swarm`] is the same computation
/// for every robot at once and must stay so, operation for operation.
#[inline(always)]
fn combine_with<const RESCALE: bool, const GATED: bool, const DELAYED: bool>(
    combine: Combine,
    edges: &[PlanEdge],
    cur: &[Real],
    prev: &[Real],
    gate_on: &[Real],
) -> Real {
    // NOTE: ungated edges (gate NONE = u16::MAX) index the last mask entry, which is 1: the
    // sum needs no branch per edge, which matters because selections differ between robots.
    let last = gate_on.len().wrapping_sub(1);
    let mask = |e: &PlanEdge| {
        if GATED {
            gate_on[(e.gate.0 as usize).min(last)]
        } else {
            1.0
        }
    };
    let term = |e: &PlanEdge| {
        let v = if DELAYED && e.delayed {
            prev[e.from.0 as usize]
        } else {
            cur[e.from.0 as usize]
        };
        let v = if RESCALE { 2.0 * v - 1.0 } else { v };
        e.weight * v
    };
    match combine {
        Combine::Sum => {
            let mut acc = 0.0;
            for e in edges {
                acc += term(e) * mask(e);
            }
            acc
        }
        Combine::Max => {
            let mut acc = Real::NEG_INFINITY;
            let mut any = false;
            for e in edges {
                if !GATED || mask(e) != 0.0 {
                    // A comparison, not `max`: maxss without NaN fix-ups.
                    let t = term(e);
                    acc = if t > acc { t } else { acc };
                    any = true;
                }
            }
            if any { acc } else { 0.0 }
        }
        Combine::Min => {
            let mut acc = Real::INFINITY;
            let mut any = false;
            for e in edges {
                if !GATED || mask(e) != 0.0 {
                    let t = term(e);
                    acc = if t < acc { t } else { acc };
                    any = true;
                }
            }
            if any { acc } else { 0.0 }
        }
    }
}

/// [`combine_with`] for `node`, picking the specialisation from its flags.
#[inline(always)]
fn combine<const RESCALE: bool>(
    node: &PlanNode,
    edges: &[PlanEdge],
    cur: &[Real],
    prev: &[Real],
    gate_on: &[Real],
) -> Real {
    let c = node.combine;
    match (node.gated, node.delayed) {
        (false, false) => combine_with::<RESCALE, false, false>(c, edges, cur, prev, gate_on),
        (true, false) => combine_with::<RESCALE, true, false>(c, edges, cur, prev, gate_on),
        (false, true) => combine_with::<RESCALE, false, true>(c, edges, cur, prev, gate_on),
        (true, true) => combine_with::<RESCALE, true, true>(c, edges, cur, prev, gate_on),
    }
}

/// Feedforward: computes node `node` for every robot into `out` (its new column), from the
/// node-major `values` and `prev` and the gate columns `gate_cols` (`gates + 1` columns, the
/// last all 1, column `last`; gate `g` is read from column `gate_rep[g]`, or `g` without an
/// entry).
/// `driven` is scratch.
///
/// NOTE: the same operations as [`combine_with`] in the same order for each robot (edge by
/// edge, a term `w * v` times its mask), so both give bit-identical values; an ungated
/// edge skips the multiplication by 1, which is exact. Each edge is one pass over a
/// column, which the compiler vectorises.
///
/// NOTE: not inlined. As a function of its own its slices are arguments, which Rust tells
/// the compiler do not overlap, so each edge's loop drops the run-time test of whether `out`
/// overlaps the columns it reads (inlined, the compiler loses that). The call costs less
/// than those tests (docs/performance.md). The operations are the same, so are the bits.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn combine_swarm(
    node: &PlanNode,
    edges: &[PlanEdge],
    values: &[Real],
    prev: &[Real],
    (gate_cols, gate_rep, last): (&[Real], &[usize], usize),
    out: &mut [Real],
    driven: &mut [bool],
    fuse: bool,
) {
    let robots = out.len();
    if fuse {
        let gates = (gate_cols, gate_rep, last);
        match edges {
            [a] => return combine_k::<1>(node, [a], values, prev, gates, out),
            [a, b] => return combine_k::<2>(node, [a, b], values, prev, gates, out),
            [a, b, c] => return combine_k::<3>(node, [a, b, c], values, prev, gates, out),
            [a, b, c, d] => return combine_k::<4>(node, [a, b, c, d], values, prev, gates, out),
            _ => {}
        }
    }
    let src = |e: &PlanEdge| {
        let buf = if e.delayed { prev } else { values };
        column(buf, e.from.0 as usize, robots)
    };
    let mask = |e: &PlanEdge| {
        (node.gated && e.gate != GateId::NONE).then(|| {
            let g = e.gate.0 as usize;
            let g = gate_rep.get(g).copied().unwrap_or(g);
            column(gate_cols, g.min(last), robots)
        })
    };
    match node.combine {
        Combine::Sum => {
            out.fill(0.0);
            for e in edges {
                let w = e.weight;
                match mask(e) {
                    Some(m) => {
                        for ((a, &v), &m) in out.iter_mut().zip(src(e)).zip(m) {
                            *a += (w * v) * m;
                        }
                    }
                    None => {
                        for (a, &v) in out.iter_mut().zip(src(e)) {
                            *a += w * v;
                        }
                    }
                }
            }
        }
        Combine::Max | Combine::Min => {
            let max = node.combine == Combine::Max;
            let better = |t: Real, acc: Real| if max { t > acc } else { t < acc };
            out.fill(if max {
                Real::NEG_INFINITY
            } else {
                Real::INFINITY
            });
            // An ungated edge drives every robot; gated ones only where their gate is open.
            // `driven` is written and read only when some edge may be masked (the node's flag).
            let mut all_driven = false;
            if node.gated {
                driven.fill(false);
            }
            for e in edges {
                let w = e.weight;
                match mask(e) {
                    Some(m) => {
                        for (((a, d), &v), &m) in
                            out.iter_mut().zip(driven.iter_mut()).zip(src(e)).zip(m)
                        {
                            if m != 0.0 {
                                let t = w * v;
                                *a = if better(t, *a) { t } else { *a };
                                *d = true;
                            }
                        }
                    }
                    None => {
                        for (a, &v) in out.iter_mut().zip(src(e)) {
                            let t = w * v;
                            *a = if better(t, *a) { t } else { *a };
                        }
                        all_driven = true;
                    }
                }
            }
            if !all_driven {
                if node.gated {
                    for (a, &d) in out.iter_mut().zip(driven.iter()) {
                        if !d {
                            *a = 0.0;
                        }
                    }
                } else {
                    // No edge at all (every edge of an ungated node drives every robot).
                    out.fill(0.0);
                }
            }
        }
    }
    let (bias, lo, hi) = (node.bias, node.lo, node.hi);
    macro_rules! activate {
        ($f:expr) => {
            for a in out.iter_mut() {
                *a = clamp($f(*a + bias), lo, hi);
            }
        };
    }
    // The activation is chosen once per node, not once per robot.
    match node.activation {
        Activation::Linear => activate!(|x: Real| x),
        Activation::Threshold(t) => activate!(|x: Real| (x >= t) as u8 as Real),
        a => activate!(|x: Real| a.apply(x)),
    }
}

/// [`combine_swarm`] for a node of `K` incoming edges (1 to 4): one pass over the robots
/// that combines all `K` terms of a robot in registers, then adds the bias, activates and
/// clamps, where the general path makes a pass per edge plus two (the fill, the activation).
///
/// NOTE: per robot the same operations in the same order as the general path (edge by
/// edge, `w * v`, times the mask for a gated node, added or compared into the accumulator
/// started at 0, -inf or inf), so the bits are the same. An ungated edge of a gated node
/// reads the last gate column, all 1: `t * 1` is `t` exactly, and such an edge drives every
/// robot, as the general path's `all_driven` says. What it saves is the fixed cost of a
/// pass (slicing, set-up, remainder: about 70 instructions a tick) for all but one, and
/// the stores and reloads of the column between edges. Inlined into [`combine_swarm`], so
/// its slices keep that function's no-overlap guarantee.
#[inline(always)]
fn combine_k<const K: usize>(
    node: &PlanNode,
    edges: [&PlanEdge; K],
    values: &[Real],
    prev: &[Real],
    (gate_cols, gate_rep, last): (&[Real], &[usize], usize),
    out: &mut [Real],
) {
    let robots = out.len();
    let src: [&[Real]; K] = std::array::from_fn(|k| {
        let e = edges[k];
        let buf = if e.delayed { prev } else { values };
        &column(buf, e.from.0 as usize, robots)[..robots]
    });
    let w: [Real; K] = std::array::from_fn(|k| edges[k].weight);
    let (bias, lo, hi) = (node.bias, node.lo, node.hi);
    // NOTE: every column is cut to `robots` and the loops run over `0..robots` (not over
    // `out`'s iterator), so the compiler sees every index in bounds: with a bounds check
    // left in the loop, the vectorised loop needs a scalar remainder of 4 robots even when
    // `robots` is a multiple of 4 (about 60 instructions a node).
    macro_rules! pass {
        ($m:expr, $gated:literal) => {{
            let m: [&[Real]; K] = $m;
            macro_rules! each {
                ($x:expr) => {
                    // The activation is chosen once per node, not once per robot.
                    match node.activation {
                        Activation::Linear => {
                            for r in 0..robots {
                                out[r] = clamp($x(r) + bias, lo, hi);
                            }
                        }
                        Activation::Threshold(t) => {
                            for r in 0..robots {
                                out[r] = clamp((($x(r) + bias) >= t) as u8 as Real, lo, hi);
                            }
                        }
                        a => {
                            for r in 0..robots {
                                out[r] = clamp(a.apply($x(r) + bias), lo, hi);
                            }
                        }
                    }
                };
            }
            macro_rules! extreme {
                ($init:expr, $better:expr) => {
                    each!(|r: usize| {
                        let mut acc = $init;
                        let mut any = false;
                        for k in 0..K {
                            if !$gated || m[k][r] != 0.0 {
                                let t = w[k] * src[k][r];
                                acc = if $better(t, acc) { t } else { acc };
                                any = true;
                            }
                        }
                        if any { acc } else { 0.0 }
                    })
                };
            }
            match node.combine {
                Combine::Sum => each!(|r: usize| {
                    let mut acc: Real = 0.0;
                    for k in 0..K {
                        let t = w[k] * src[k][r];
                        acc += if $gated { t * m[k][r] } else { t };
                    }
                    acc
                }),
                Combine::Max => extreme!(Real::NEG_INFINITY, |t: Real, a: Real| t > a),
                Combine::Min => extreme!(Real::INFINITY, |t: Real, a: Real| t < a),
            }
        }};
    }
    if node.gated {
        let mask = |k: usize| {
            let e = edges[k];
            let g = if e.gate == GateId::NONE {
                last
            } else {
                let g = e.gate.0 as usize;
                gate_rep.get(g).copied().unwrap_or(g).min(last)
            };
            &column(gate_cols, g, robots)[..robots]
        };
        pass!(std::array::from_fn(mask), true)
    } else {
        pass!(src, false)
    }
}

/// One source node's reading for robot `r`.
#[inline(always)]
fn source_value(kind: NodeKind, lo: Real, hi: Real, f: &SensorFrame, r: usize) -> Real {
    match kind {
        NodeKind::Sensor(d) => d.read(f, r, lo, hi),
        NodeKind::Stream(d) => d.read(f, r),
        _ => 0.0,
    }
}

#[inline(always)]
fn read_sources(
    sources: &[(usize, NodeKind, Real, Real)],
    f: &SensorFrame,
    r: usize,
    vals: &mut [Real],
) {
    for &(i, kind, lo, hi) in sources {
        vals[i] = source_value(kind, lo, hi, f, r);
    }
}

/// Writes every robot's sensor and stream readings into the node-major `values`, source by
/// source.
///
/// NOTE: not inlined, like [`combine_swarm`]. Inlined, the set-up of its loops for every
/// kind of source (about 120 instructions) is hoisted into the plan's step and paid each
/// tick, whatever kinds of source the plan has.
#[inline(never)]
fn read_sources_swarm(
    sources: &[(usize, NodeKind, Real, Real)],
    f: &SensorFrame,
    robots: usize,
    values: &mut [Real],
) {
    for &(i, kind, lo, hi) in sources {
        let col = &mut values[i * robots..(i + 1) * robots];
        match kind {
            NodeKind::Sensor(d) => d.read_swarm(f, lo, hi, col),
            NodeKind::Stream(d) => d.read_swarm(f, col),
            _ => {
                for (r, o) in col.iter_mut().enumerate() {
                    *o = source_value(kind, lo, hi, f, r);
                }
            }
        }
    }
}

#[inline(always)]
fn select_gates<V: Vals + ?Sized>(
    plan: &Plan,
    vals: &V,
    gate_on: &mut [Real],
    winner: &mut [u16],
) -> usize {
    if let Some(t) = &plan.gate_table {
        let mut k = 0usize;
        for (bit, c) in t.conditions.iter().enumerate() {
            k |= ((vals.at(*c) > 0.5) as usize) << bit;
        }
        return k;
    }
    let last = gate_on.len() - 1;
    gate_on[..last].fill(0.0);
    winner.fill(u16::MAX);
    run_gate_program(&plan.program, |n| vals.at(n) > 0.5, gate_on, winner);
    usize::MAX
}

/// Feedforward, tabulated gates: every robot's table row from the conditions' columns in
/// the node-major `values`, then every gate's mask column gathered from the table into `gate_cols`
/// (`gate_rep`: gates whose column another gate's equals, which are read from that one;
/// `gate_bits`: each gate's column of a small table as bits).
///
/// NOTE: not inlined, like [`combine_swarm`], and in two copies (`multiversion`: the
/// baseline and AVX2, chosen once per process, both from [`gate_columns_body`]; integer
/// operations only, so the copies agree trivially, and the unit test
/// `both_copies_of_the_kernels_agree_bit_for_bit` compares them). With AVX2 a gate's mask
/// is a per-lane shift of its word of bits, eight robots per instruction.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn gate_columns(
    t: &GateTable,
    values: &[Real],
    rows: &mut [u32],
    gate_cols: &mut [Real],
    gates: (&[usize], &[u32]),
) {
    gate_columns_body(t, values, rows, gate_cols, gates)
}

/// [`gate_columns`] compiled for the baseline only, to compare with the dispatched copy.
#[cfg(test)]
#[inline(never)]
fn gate_columns_baseline(
    t: &GateTable,
    values: &[Real],
    rows: &mut [u32],
    gate_cols: &mut [Real],
    gates: (&[usize], &[u32]),
) {
    gate_columns_body(t, values, rows, gate_cols, gates)
}

/// A small gate table's columns as bits (`PlanController`'s `gate_bits`): bit `k` of word
/// `g` is gate `g` of row `k` of `table` (rows of `stride` values; rows past the table
/// count as open); empty if some value is neither 0 nor 1 (the table builder writes only
/// those) or the table has more than [`SMALL_ROWS`] rows.
fn gate_bits(table: &[Real], stride: usize, gates: usize) -> Vec<u32> {
    let rows: Vec<&[Real]> = table.chunks_exact(stride.max(1)).collect();
    let exact = |v: Real| v.to_bits() == 0.0f32.to_bits() || v.to_bits() == 1.0f32.to_bits();
    if rows.len() > SMALL_ROWS || !table.iter().all(|&v| exact(v)) {
        return Vec::new();
    }
    (0..gates)
        .map(|g| {
            (0..SMALL_ROWS).fold(0u32, |bits, k| {
                let open = rows
                    .get(k)
                    .is_none_or(|row| row.get(g).is_none_or(|&v| v == 1.0));
                bits | ((open as u32) << k)
            })
        })
        .collect()
}

/// The body of [`gate_columns`] and its copies.
#[inline(always)]
fn gate_columns_body(
    t: &GateTable,
    values: &[Real],
    rows: &mut [u32],
    gate_cols: &mut [Real],
    (gate_rep, gate_bits): (&[usize], &[u32]),
) {
    let robots = rows.len();
    let col = |n: NodeId| column(values, n.0 as usize, robots);
    // The same row index as `select_gates`, condition by condition. The first condition
    // writes the rows, the others add their bit (no `fill(0)` first: a call to `memset` for
    // a few words).
    match t.conditions.split_first() {
        Some((&c, rest)) => {
            for (row, &v) in rows.iter_mut().zip(col(c)) {
                *row = (v > 0.5) as u32;
            }
            for (bit, &c) in rest.iter().enumerate() {
                for (row, &v) in rows.iter_mut().zip(col(c)) {
                    *row |= ((v > 0.5) as u32) << (bit + 1);
                }
            }
        }
        None => rows.fill(0),
    }
    // Gate by gate, a gather from the table (no stores that alias the table, so no reloads
    // or bounds checks per value).
    let (table, stride) = (&t.gates[..], t.stride);
    let cols = gate_cols.chunks_exact_mut(robots.max(1));
    let copy = |g: usize| gate_rep.get(g).is_some_and(|&h| h != g);
    if gate_bits.is_empty() {
        for (g, col) in cols.enumerate() {
            if copy(g) {
                continue;
            }
            let Some(gcol) = table.get(g..) else { break };
            for (o, &row) in col.iter_mut().zip(rows.iter()) {
                *o = gcol.get(row as usize * stride).copied().unwrap_or(1.0);
            }
        }
    } else {
        // The same values from the gate's column of the table as bits (`gate_bits`): 1.0
        // or 0.0 exactly, as the table holds them. The last column, all 1, never changes.
        for (g, (col, &bits)) in cols.zip(gate_bits).enumerate() {
            if copy(g) {
                continue;
            }
            for (o, &row) in col.iter_mut().zip(rows.iter()) {
                *o = ((bits >> (row % SMALL_ROWS as u32)) & 1) as i32 as Real;
            }
        }
    }
}

/// The gate mask for `row` (a table row, or the scratch when `usize::MAX`).
#[inline(always)]
fn gate_mask<'a>(plan: &'a Plan, row: usize, scratch: &'a [Real]) -> &'a [Real] {
    match &plan.gate_table {
        Some(t) if row != usize::MAX => &t.gates[row * t.stride..(row + 1) * t.stride],
        _ => scratch,
    }
}

/// One robot's tick under an iterative rule; `MODE` 0 Kosko, 1 modified Kosko, 2 rescaled.
/// `vals` is the robot's row (its previous tick's values on entry), `prev` the same values
/// for the delayed edges. Returns the gate row of the last round.
#[allow(clippy::too_many_arguments)]
fn iterate<const MODE: u8>(
    plan: &Plan,
    sources: &[(usize, NodeKind, Real, Real)],
    held: &[(usize, NodeKind)],
    slots: &mut Slots<'_>,
    r: usize,
    vals: &mut [Real],
    prev: &[Real],
    gate_on: &mut [Real],
    winner: &mut [u16],
    next: &mut [Real],
    epsilon: Real,
    iterations: u32,
) -> usize {
    let n = plan.len();
    // Sensors hold this tick's readings.
    read_sources(sources, slots.frame, r, vals);
    // Stateful concepts step once, from the previous tick's values (and fresh sensors);
    // their outputs are written only after every slot has stepped.
    // NOTE: only the nodes that hold a slot or read one (`held`), not every node: the
    // same calls in the same order.
    for &(_, kind) in held {
        if kind.is_stateful() {
            slots.update(kind, r, vals);
        }
    }
    for &(i, kind) in held {
        if let Some(v) = slots.value(kind, r) {
            vals[i] = v;
        }
    }
    let mut row = usize::MAX;
    // NOTE: at least one round, even if a model says `iterations = 0`.
    for _ in 0..iterations.max(1) {
        row = select_gates(plan, vals, gate_on, winner);
        let mask = gate_mask(plan, row, gate_on);
        let mut delta: Real = 0.0;
        for i in 0..n {
            let node = &plan.nodes[i];
            let old = vals[i];
            next[i] = if node.kind.is_computed() {
                let edges = &plan.edges[node.edge_start as usize..node.edge_end as usize];
                let x = if MODE == 2 {
                    combine::<true>(node, edges, vals, prev, mask) + (2.0 * old - 1.0)
                } else {
                    let own = if MODE == 1 { old } else { 0.0 };
                    combine::<false>(node, edges, vals, prev, mask) + own
                };
                let v = clamp(node.activation.apply(x + node.bias), node.lo, node.hi);
                delta = delta.max((v - old).abs());
                v
            } else {
                old
            };
        }
        vals.copy_from_slice(next);
        if delta <= epsilon {
            break;
        }
    }
    row
}

/// A feedforward tick of a swarm of one robot: its row (node-major and robot-major agree
/// when there is one robot), node by node in evaluation order. Returns the gate row.
///
/// NOTE: the same operations in the same order as the swarm's node-by-node pass: each
/// computed node through [`combine_with`] (bit-identical to [`combine_swarm`], see there),
/// each stateful or derived node through [`Slots::update`] and [`Slots::value`] (the same
/// steps as [`Slots::eval_node`]), the gates through [`select_gates`] (the table row the
/// swarm pass computes condition by condition, or the program). With one robot the random
/// draws come in the same order too. What it saves is the swarm pass's fixed cost per node
/// (a loop set-up per column, a few per edge), which a one-robot trial pays per robot-tick
/// in full: about a third of its instructions.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn feedforward_row(
    plan: &Plan,
    sources: &[(usize, NodeKind, Real, Real)],
    steps: &[usize],
    gate_step: usize,
    slots: &mut Slots<'_>,
    vals: &mut [Real],
    prev: &[Real],
    gate_on: &mut [Real],
    winner: &mut [u16],
) -> usize {
    read_sources(sources, slots.frame, 0, vals);
    let split = gate_step.min(steps.len());
    let mut row = usize::MAX;
    for k in 0..=steps.len() {
        if k == split {
            row = select_gates(plan, &*vals, gate_on, winner);
        }
        let Some(&i) = steps.get(k) else {
            break;
        };
        let node = &plan.nodes[i];
        vals[i] = if node.kind.is_computed() {
            let edges = &plan.edges[node.edge_start as usize..node.edge_end as usize];
            let x = combine::<false>(node, edges, vals, prev, gate_mask(plan, row, gate_on));
            clamp(node.activation.apply(x + node.bias), node.lo, node.hi)
        } else {
            slots.update(node.kind, 0, &*vals);
            slots.value(node.kind, 0).unwrap_or(0.0)
        };
    }
    row
}

impl Controller for PlanController {
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame) {
        let robots = self.state.robots;
        debug_assert_eq!(sensors.on_target.len(), robots, "sensor frame size");
        debug_assert_eq!(out.left.len(), robots, "actuator frame size");
        if robots == 0 {
            self.state.tick += 1;
            return;
        }
        std::mem::swap(&mut self.state.values, &mut self.state.prev);
        let (n, node_major) = (self.state.n, self.state.node_major);
        let SwarmState {
            values,
            prev,
            small,
            outputs,
            ..
        } = &mut self.state;
        let plan = &self.plan;
        let stride = plan.gates.len() + 1;
        let na = plan.actuators.len();
        let rows = &mut self.rows;
        let mut slots = Slots {
            plan,
            robots,
            frame: sensors,
            small: small.borrow(),
            outs: outputs,
            runtimes: &mut self.runtimes,
            rng: &mut self.rng,
        };
        let (eps, iters) = match plan.update {
            UpdateRule::FeedForward => (0.0, 0),
            UpdateRule::Kosko {
                epsilon,
                iterations,
            }
            | UpdateRule::ModifiedKosko {
                epsilon,
                iterations,
            }
            | UpdateRule::Rescaled {
                epsilon,
                iterations,
            } => (epsilon, iterations),
        };
        // Iterative rules: robot-major rows, each starting from the previous tick's values.
        macro_rules! each_robot_iterate {
            ($mode:literal) => {{
                values.copy_from_slice(prev);
                let rows_iter = values.chunks_exact_mut(n).zip(prev.chunks_exact(n));
                for (r, (vals, old)) in rows_iter.enumerate() {
                    rows[r] = iterate::<$mode>(
                        plan,
                        &self.sources,
                        &self.held,
                        &mut slots,
                        r,
                        vals,
                        old,
                        &mut self.gate_on[r * stride..(r + 1) * stride],
                        &mut self.winner[r * na..(r + 1) * na],
                        &mut self.next,
                        eps,
                        iters,
                    ) as u32;
                }
            }};
        }
        match plan.update {
            UpdateRule::FeedForward if self.row_pass => {
                rows[0] = feedforward_row(
                    plan,
                    &self.sources,
                    &self.steps,
                    self.gate_step,
                    &mut slots,
                    values,
                    prev,
                    &mut self.gate_on[..stride],
                    &mut self.winner[..na],
                ) as u32;
            }
            UpdateRule::FeedForward => {
                read_sources_swarm(&self.sources, sensors, robots, values);
                let split = self.gate_step.min(self.steps.len());
                for k in 0..=self.steps.len() {
                    if k == split {
                        // Choose every robot's row, then lay the masks out by gate.
                        if let Some(t) = &plan.gate_table {
                            gate_columns(
                                t,
                                values,
                                rows,
                                &mut self.gate_cols,
                                (&self.gate_rep, &self.gate_bits),
                            );
                        } else {
                            for (r, row) in rows.iter_mut().enumerate() {
                                let gate_on = &mut self.gate_on[r * stride..(r + 1) * stride];
                                *row = select_gates(
                                    plan,
                                    &Strided { values, robots, r },
                                    gate_on,
                                    &mut self.winner[r * na..(r + 1) * na],
                                ) as u32;
                                for (g, &m) in gate_on.iter().enumerate() {
                                    self.gate_cols[g * robots + r] = m;
                                }
                            }
                        }
                    }
                    let Some(&i) = self.steps.get(k) else {
                        break;
                    };
                    let node = &plan.nodes[i];
                    // The node writes its own column in place: everything it reads this
                    // tick comes earlier in the evaluation order (the one dependency
                    // graph), so `done` holds it.
                    let (done, rest) = values.split_at_mut(i * robots);
                    let out = &mut rest[..robots];
                    if node.kind.is_computed() {
                        let edges = &plan.edges[node.edge_start as usize..node.edge_end as usize];
                        combine_swarm(
                            node,
                            edges,
                            done,
                            prev,
                            (&self.gate_cols, &self.gate_rep, stride - 1),
                            out,
                            &mut self.driven,
                            self.fuse,
                        );
                    } else {
                        slots.eval_node(node.kind, done, out);
                    }
                }
            }
            UpdateRule::Kosko { .. } => each_robot_iterate!(0),
            UpdateRule::ModifiedKosko { .. } => each_robot_iterate!(1),
            UpdateRule::Rescaled { .. } => each_robot_iterate!(2),
        }
        // Outputs, column by column.
        let at = |r: usize, node: NodeId| layout_index(node_major, n, robots, r, node.0 as usize);
        for (col, wheel) in [(&mut out.left, plan.left), (&mut out.right, plan.right)] {
            match wheel {
                Some(w) if node_major => col.copy_from_slice(column(values, w.0 as usize, robots)),
                Some(w) => {
                    for (r, o) in col.iter_mut().enumerate() {
                        *o = values[at(r, w)];
                    }
                }
                None => col.fill(0.0),
            }
        }
        // The trace rule (`pick_behaviour`): per table row, chosen when the controller was
        // built.
        let (left_act, right_act) = (self.left_act, self.right_act);
        let row_behaviour = &self.row_behaviour[..];
        if let Some(small) = &self.behaviour_small {
            // A small table: every row is one of its rows.
            for (o, &row) in out.behaviour.iter_mut().zip(rows.iter()) {
                *o = small[row as usize % SMALL_ROWS];
            }
        } else {
            for (r, (o, &row)) in out.behaviour.iter_mut().zip(rows.iter()).enumerate() {
                *o = match row_behaviour.get(row as usize) {
                    Some(&b) => b,
                    None => pick_behaviour(&self.winner[r * na..(r + 1) * na], left_act, right_act),
                };
            }
        }
        if self.senders.is_empty() {
            out.knows.fill(false);
            out.estimate.fill(u16::MAX);
            out.broadcast.fill(None);
        } else {
            let open = |radio: Option<NodeId>, always: bool, r: usize| {
                always || radio.is_some_and(|x| values[at(r, x)] > 0.5)
            };
            if let [s] = self.senders[..] {
                // One knowledge node (the study's graphs): the loop below with one sender,
                // its kind matched once.
                let open = |r: usize| s.radio.is_some() && open(s.radio, s.always, r);
                slots.outs.send_one(&s, robots, out, open);
                self.state.tick += 1;
                return;
            }
            for r in 0..robots {
                let mut knows = false;
                let mut estimate = u16::MAX;
                let mut broadcast = None;
                for s in &self.senders {
                    let sent = slots.outs.sent(s.kind, s.index * robots + r);
                    if estimate == u16::MAX {
                        estimate = sent.estimate;
                    }
                    knows |= sent.knows;
                    if broadcast.is_none() && s.radio.is_some() && open(s.radio, s.always, r) {
                        broadcast = sent.broadcast;
                    }
                }
                out.knows[r] = knows;
                out.estimate[r] = estimate;
                out.broadcast[r] = broadcast;
            }
        }
        self.state.tick += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::builder::{busy_frame, four_rooms_prior, semantic_search};
    use crate::compile::compile;
    use crate::knowledge::Hmm;
    use crate::sim::frame::Sighting;
    use crate::sim::world_spec::BlobId;

    /// The study's semantic search (with or without its knowledge node and the four-room
    /// prior) for `robots` robots.
    fn semantic_controller(knowledge: bool, robots: usize) -> PlanController {
        let plan = compile(&semantic_search(knowledge)).expect("compiles");
        let binding = if knowledge {
            let mut krng = crate::rng::derive(3, &[crate::rng::stream::KNOWLEDGE]);
            let hmm = Hmm::from_spec(&four_rooms_prior(), 4, &mut krng);
            KnowledgeBinding::new(Some(hmm), (0..4).map(Some).collect())
        } else {
            KnowledgeBinding::none()
        };
        let rng = crate::rng::derive(9, &[0, 0, crate::rng::stream::CONTROLLER]);
        PlanController::new(plan, binding, robots, rng)
    }

    /// Tick `tick` of a changing frame: obstacles, objects, the target and gateways come and
    /// go, at other ticks for each robot.
    fn changing_frame(frame: &mut SensorFrame, tick: usize) {
        let robots = frame.on_target.len();
        for (i, p) in frame.proximity.iter_mut().enumerate() {
            *p = ((tick * 7 + i * 13) % 23) as Real / 22.0;
        }
        frame.camera.items.clear();
        frame.camera.offsets.clear();
        frame.camera.offsets.push(0);
        for r in 0..robots {
            frame.on_target[r] = (tick + 11 * r) % 97 < 3;
            frame.on_gateway[r] = (tick + 7 * r) % 61 < 5;
            if (tick + r) % 9 < 4 {
                frame.camera.items.push(Sighting {
                    blob: BlobId(((tick + r) / 9 % 4) as u16),
                    bearing: 0.0,
                    distance: 0.3,
                });
            }
            frame.camera.offsets.push(frame.camera.items.len() as u32);
        }
    }

    fn bits(v: &[Real]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Two actuator frames of the same tick agree bit for bit.
    fn same_outputs(a: &ActuatorFrame, b: &ActuatorFrame, tick: usize) {
        assert_eq!(bits(&a.left), bits(&b.left), "left wheel, tick {tick}");
        assert_eq!(bits(&a.right), bits(&b.right), "right wheel, tick {tick}");
        assert_eq!(a.behaviour, b.behaviour, "behaviour, tick {tick}");
        assert_eq!(a.estimate, b.estimate, "estimate, tick {tick}");
        assert_eq!(a.knows, b.knows, "knows, tick {tick}");
        assert_eq!(a.broadcast, b.broadcast, "broadcast, tick {tick}");
    }

    /// One robot: the row pass ([`feedforward_row`]) and the swarm pass give the same bits,
    /// tick after tick: wheels, traces, broadcasts, every node value and the draws (the
    /// random turns and the knowledge node's ties read the same generator).
    #[test]
    fn one_robot_row_pass_matches_the_swarm_pass() {
        for knowledge in [false, true] {
            let make = || semantic_controller(knowledge, 1);
            let (mut row, mut swarm) = (make(), make());
            assert!(row.row_pass, "one robot takes the row pass");
            swarm.row_pass = false;
            let mut frame = busy_frame(1);
            let (mut a, mut b) = (ActuatorFrame::new(1), ActuatorFrame::new(1));
            let mut differ = 0;
            for tick in 0..5000usize {
                changing_frame(&mut frame, tick);
                row.step(&frame, &mut a);
                swarm.step(&frame, &mut b);
                same_outputs(&a, &b, tick);
                let (sa, sb) = (row.state(), swarm.state());
                assert_eq!(
                    bits(&sa.values),
                    bits(&sb.values),
                    "node values, tick {tick}"
                );
                differ += (a.left[0] != a.right[0]) as usize;
            }
            // The graph turned (the wheels differed) on some ticks: the test saw behaviour.
            assert!(differ > 100, "wheels differed on {differ} ticks");
        }
    }

    /// A feedforward graph with every combine gated and ungated, delayed edges, edges from
    /// the constant node, every kind of activation, a random node and a latch, and a select
    /// whose gates open edges into concepts as well as wheels.
    fn mixed_model() -> crate::check::model::GraphModel {
        use crate::check::model::{
            Activation, BehaviourExpr, Combine, Resample, SensorDevice, Side, UpdateRule,
        };
        use crate::compile::builder::{ModelBuilder, inst, otherwise, when};
        use crate::nodes::slot::Operand;
        let mut b = ModelBuilder::new("mixed", UpdateRule::FeedForward);
        let ps: Vec<_> = (0..8u8)
            .map(|i| b.sensor(&format!("ps{i}"), SensorDevice::Proximity(i)))
            .collect();
        let on_target = b.sensor("on_target", SensorDevice::OnTarget);
        let lw = b.wheel("left_wheel", Side::Left);
        let rw = b.wheel("right_wheel", Side::Right);
        let a = b.concept_with("a", Activation::Sigmoid(2.0), Combine::Sum);
        b.edge(ps[0], a, 0.7);
        b.edge(ps[1], a, -0.3);
        b.delayed(a, a, 0.5);
        b.concept_mut(a).bias = 0.1;
        let m = b.concept_with("m", Activation::Tanh(1.5), Combine::Max);
        b.edge(ps[2], m, 1.0);
        b.edge(ps[3], m, -1.0);
        b.delayed(ps[4], m, 0.9);
        let c = b.concept_with("c", Activation::Threshold(0.4), Combine::Min);
        b.edge(a, c, 1.0);
        b.edge(m, c, 1.0);
        let bi = b.concept_with("bi", Activation::Bivalent, Combine::Sum);
        b.edge(ps[5], bi, 1.0);
        b.edge(b.one(), bi, -0.3);
        let tri = b.concept_with("tri", Activation::Trivalent, Combine::Sum);
        b.edge(ps[6], tri, 2.0);
        b.edge(ps[7], tri, -2.0);
        let found = b.latch("found", on_target, None);
        let spin = b.random(
            "spin",
            Operand::Const(-0.2),
            Operand::Const(0.2),
            Resample::Every(0.3),
        );
        let mx = b.concept_with("mx", Activation::Linear, Combine::Max);
        let mn = b.concept_with("mn", Activation::Linear, Combine::Min);
        let i1 = b.instance("i1", "one", None);
        let i2 = b.instance("i2", "two", None);
        let i3 = b.instance("i3", "three", None);
        b.owned_edge(i1, a, mx, 1.0);
        b.owned_edge(i1, ps[4], lw, 0.5);
        b.owned_edge(i2, m, mx, 0.8);
        b.owned_edge(i2, tri, mn, 0.6);
        b.owned_edge(i2, ps[5], lw, -0.4);
        b.owned_edge(i3, spin, rw, 1.0);
        b.owned_edge(i3, bi, mn, -0.5);
        b.owned_bias(i3, lw, 0.1);
        b.edge(ps[6], mx, 0.25);
        b.edge(mx, rw, 0.3);
        b.edge(mn, rw, -0.3);
        b.edge(mx, lw, 0.2);
        b.delayed(rw, lw, 0.5);
        b.driver(BehaviourExpr::Select(vec![
            when("one", inst(i1), c, false),
            when("two", inst(i2), found, true),
            otherwise("three", inst(i3)),
        ]));
        b.build()
    }

    /// The swarm pass with a node's edges combined in one pass ([`combine_k`]) and with a
    /// pass per edge give the same bits, tick after tick, for swarms of several sizes:
    /// wheels, traces, broadcasts and every node value.
    #[test]
    fn fused_edges_match_a_pass_per_edge() {
        let plans: Vec<(&str, Plan)> = vec![
            (
                "semantic",
                compile(&semantic_search(false)).expect("compiles"),
            ),
            ("mixed", compile(&mixed_model()).expect("compiles")),
        ];
        for robots in [2, 7, 8, 11, 40] {
            for knowledge in [false, true] {
                let make = || semantic_controller(knowledge, robots);
                let (mut fused, mut node) = (make(), make());
                if knowledge {
                    fused.skip_unread();
                    node.skip_unread();
                }
                compare_passes(&mut fused, &mut node, robots, "semantic knowledge");
            }
            for (name, plan) in &plans {
                let make = || {
                    let rng = crate::rng::derive(5, &[0, 0, crate::rng::stream::CONTROLLER]);
                    PlanController::new(plan.clone(), KnowledgeBinding::none(), robots, rng)
                };
                let (mut fused, mut node) = (make(), make());
                compare_passes(&mut fused, &mut node, robots, name);
            }
        }
    }

    fn compare_passes(
        fused: &mut PlanController,
        node: &mut PlanController,
        robots: usize,
        name: &str,
    ) {
        assert!(fused.fuse && !fused.row_pass, "{name}, {robots} robots");
        node.fuse = false;
        let mut frame = busy_frame(robots);
        let (mut a, mut b) = (ActuatorFrame::new(robots), ActuatorFrame::new(robots));
        let mut differ = 0;
        for tick in 0..3000usize {
            changing_frame(&mut frame, tick);
            fused.step(&frame, &mut a);
            node.step(&frame, &mut b);
            same_outputs(&a, &b, tick);
            assert_eq!(
                bits(&fused.state().values),
                bits(&node.state().values),
                "{name}, {robots} robots: node values, tick {tick}"
            );
            differ += a.left.iter().zip(&a.right).filter(|(l, r)| l != r).count();
            differ += a.behaviour.iter().filter(|&&x| x != a.behaviour[0]).count();
        }
        assert!(
            differ > 100,
            "{name}: wheels or traces differed {differ} times"
        );
    }

    /// The dispatched copy of the gate columns' kernel (AVX2 where the machine has it) and
    /// its baseline copy give the same rows and columns, which also match a gather from the
    /// table row by row, for the mixed and the semantic plans, on conditions that vary by
    /// robot, for swarms of several sizes.
    #[test]
    fn both_copies_of_the_kernels_agree_bit_for_bit() {
        let plans = [
            compile(&semantic_search(false)).expect("compiles"),
            compile(&semantic_search(true)).expect("compiles"),
            compile(&mixed_model()).expect("compiles"),
        ];
        let mut rng = crate::rng::derive(6, &[1]);
        let mut draw = |scale: Real| {
            use rand::RngExt;
            let u: Real = rng.random();
            (u * 2.0 - 1.0) * scale
        };
        let mut checked = 0;
        for plan in &plans {
            let n = plan.len();
            let stride = plan.gates.len() + 1;
            for robots in [1, 3, 8, 13, 40] {
                for round in 0..20 {
                    let rep: Vec<usize> = (0..plan.gates.len()).collect();
                    let Some(t) = &plan.gate_table else { continue };
                    let gate_bits = gate_bits(&t.gates, t.stride, plan.gates.len());
                    assert!(!gate_bits.is_empty(), "a small table");
                    let values: Vec<Real> = (0..n * robots).map(|_| draw(1.0) + 0.5).collect();
                    let (mut ra, mut rb) = (vec![0; robots], vec![0; robots]);
                    let (mut ga, mut gb) = (vec![1.0; stride * robots], vec![1.0; stride * robots]);
                    let gates = (&rep[..], &gate_bits[..]);
                    gate_columns(t, &values, &mut ra, &mut ga, gates);
                    gate_columns_baseline(t, &values, &mut rb, &mut gb, gates);
                    assert_eq!(
                        (&ra, bits(&ga)),
                        (&rb, bits(&gb)),
                        "{robots} robots, {round}"
                    );
                    for g in 0..stride {
                        for r in 0..robots {
                            let want = t.gates[ra[r] as usize * t.stride + g];
                            assert_eq!(ga[g * robots + r].to_bits(), want.to_bits(), "gate {g}");
                        }
                    }
                    checked += robots;
                }
            }
        }
        assert!(checked > 500, "{checked}");
    }

    /// Leaving out the nodes nobody reads ([`PlanController::skip_unread`]) changes no
    /// output and no read node's value, tick after tick, for one robot (the row pass) and for
    /// a swarm, with and without the knowledge node; and it leaves out what it should.
    #[test]
    fn skipping_unread_nodes_changes_no_output() {
        for (knowledge, robots) in [(false, 1), (true, 1), (false, 5), (true, 5)] {
            let make = || semantic_controller(knowledge, robots);
            let (mut all, mut read) = (make(), make());
            read.skip_unread();
            let plan = all.plan().clone();
            let is_read = plan.read_nodes();
            let skipped: Vec<&str> = (0..plan.len())
                .filter(|&i| !is_read[i])
                .map(|i| plan.name(NodeId(i as u32)))
                .collect();
            let want: &[&str] = if knowledge {
                &[
                    "sightings",
                    "room.confidence",
                    "room.state",
                    "room.knows",
                    "pace.walk",
                ]
            } else {
                &["sightings", "pace.walk"]
            };
            assert_eq!(skipped, want, "knowledge {knowledge}");
            assert!(read.steps.len() < all.steps.len() && read.sources.len() < all.sources.len());
            let mut frame = busy_frame(robots);
            let (mut a, mut b) = (ActuatorFrame::new(robots), ActuatorFrame::new(robots));
            let mut differ = 0;
            for tick in 0..5000usize {
                changing_frame(&mut frame, tick);
                all.step(&frame, &mut a);
                read.step(&frame, &mut b);
                same_outputs(&a, &b, tick);
                for (i, _) in is_read.iter().enumerate().filter(|r| *r.1) {
                    for r in 0..robots {
                        let node = NodeId(i as u32);
                        let (x, y) = (all.state().value(r, node), read.state().value(r, node));
                        assert_eq!(x.to_bits(), y.to_bits(), "node {i} robot {r}, tick {tick}");
                    }
                }
                differ += (a.left[0] != a.right[0]) as usize;
            }
            assert!(differ > 100, "wheels differed on {differ} ticks");
        }
    }

    /// A knowledge node without a radio: the actuator frame's `knows` and `estimate` are the
    /// node's (`RuntimeOutputs::sent`, as the loop over several senders reads them) and no
    /// robot broadcasts, whatever the frame held before (`send_column` without `open`).
    #[test]
    fn a_node_without_a_radio_sends_its_knowledge_and_no_message() {
        let robots = 40;
        let mut ctl = semantic_controller(true, robots);
        let [s] = ctl.senders[..] else {
            panic!("one knowledge node");
        };
        assert!(s.radio.is_none());
        let mut frame = busy_frame(robots);
        let mut out = ActuatorFrame::new(robots);
        let mut estimates = std::collections::BTreeSet::new();
        for tick in 0..2000usize {
            changing_frame(&mut frame, tick);
            out.broadcast
                .fill(Some(crate::knowledge::message::encode_estimate(1, 0.5)));
            out.knows.fill(tick % 2 == 0);
            out.estimate.fill(7);
            ctl.step(&frame, &mut out);
            for r in 0..robots {
                let sent = ctl.state.outputs.sent(s.kind, s.index * robots + r);
                assert_eq!(out.knows[r], sent.knows, "knows, tick {tick}, robot {r}");
                assert_eq!(
                    out.estimate[r], sent.estimate,
                    "estimate, tick {tick}, robot {r}"
                );
                assert_eq!(out.broadcast[r], None, "broadcast, tick {tick}, robot {r}");
                estimates.insert(sent.estimate);
            }
        }
        // The estimates moved: the test saw the node's outputs change.
        assert!(estimates.len() > 2, "{estimates:?}");
    }
}
