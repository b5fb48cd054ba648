//! The plan evaluator: one value buffer for the whole swarm and a [`Controller`] that steps
//! every robot once per tick.
//!
//! NOTE: per tick and robot the evaluator walks the plan's flat arrays with `match` on small
//! `Copy` enums; it allocates nothing and calls nothing through a vtable. Randomness comes only
//! from the generator handed to [`PlanController::new`], drawn robot by robot in evaluation
//! order, so a trial is a pure function of its seed.

use crate::check::model::{Activation, Combine, KnowledgeOutput, StreamDevice, UpdateRule};
use crate::compile::hmm_slot::{
    KnowledgeBinding, KnowledgeInputs, KnowledgeRuntime, KnowledgeValues,
};
use crate::compile::plan::{
    ActuatorId, ActuatorKind, NodeId, NodeKind, Plan, PlanEdge, PlanOperand, run_gate_program,
};
use crate::math::Real;
use crate::rng::Rng;
use crate::sim::frame::{ActuatorFrame, Controller, GROUND_COUNT, PROXIMITY_COUNT, SensorFrame};
use rand::RngExt;

/// Per-robot state of a timer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TimerState {
    pub phase: u32,
    /// Ticks left in the phase including this one; 0 before the first tick.
    pub remaining: u32,
}

/// Per-robot state of a random concept.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RandomState {
    pub value: Real,
    /// Ticks until the next draw; 0 draws on the next update.
    pub remaining: u32,
}

/// Per-robot state of a counter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CounterState {
    pub count: u32,
    /// Whether the input was above 0.5 on the previous tick.
    pub high: bool,
}

/// Everything a plan remembers between ticks, for the whole swarm.
///
/// Node values are robot-major: `values[robot * n + node]`. Slot states are slot-major:
/// `timers[slot * robots + robot]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SwarmState {
    pub robots: usize,
    /// Nodes per robot.
    pub n: usize,
    /// Values of the current tick (after a step: the tick just computed).
    pub values: Vec<Real>,
    /// Values of the previous tick (read by delayed edges); 0 before the first tick.
    pub prev: Vec<Real>,
    pub timers: Vec<TimerState>,
    pub randoms: Vec<RandomState>,
    pub latches: Vec<bool>,
    pub counters: Vec<CounterState>,
    pub knowledge: Vec<KnowledgeValues>,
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
            values: vec![0.0; robots * n],
            prev: vec![0.0; robots * n],
            timers: vec![TimerState::default(); plan.timers.len() * robots],
            randoms: vec![RandomState::default(); plan.randoms.len() * robots],
            latches: vec![false; plan.latches.len() * robots],
            counters: vec![CounterState::default(); plan.counters.len() * robots],
            knowledge: vec![KnowledgeValues::default(); plan.knowledge.len() * robots],
            tick: 0,
        }
    }

    /// Value of `node` for `robot` in the last computed tick.
    pub fn value(&self, robot: usize, node: NodeId) -> Real {
        self.values[robot * self.n + node.0 as usize]
    }
}

/// A compiled controller for a swarm.
pub struct PlanController {
    plan: Plan,
    state: SwarmState,
    rng: Rng,
    knowledge: KnowledgeRuntime,
    /// Per-robot scratch: which gates are open, and which top-level entry won each actuator.
    /// `gate_on[g]` is 1 when gate `g` is open, 0 when closed; the extra last entry is
    /// always 1 and stands for ungated edges ([`crate::compile::plan::GateId::NONE`]).
    gate_on: Vec<Real>,
    /// Nodes whose value is read from the frame (sensors, streams), with their kinds.
    sources: Vec<(usize, NodeKind, Real, Real)>,
    /// Feedforward: the other nodes in evaluation order; the gate program runs before
    /// `steps[gate_step]`.
    steps: Vec<usize>,
    gate_step: usize,
    winner: Vec<u16>,
    /// Per-robot scratch for the iterative rules: the next round's values.
    next: Vec<Real>,
    /// Actuator indices of the wheels, for the trace rule.
    left_act: Option<ActuatorId>,
    right_act: Option<ActuatorId>,
    /// Broadcast actuators with no incoming edge are always open.
    radio_open_always: Vec<bool>,
}

impl PlanController {
    /// A controller for `robots` robots. `knowledge` binds the plan's knowledge nodes to
    /// their HMM; `rng` is the trial's controller stream.
    pub fn new(plan: Plan, knowledge: KnowledgeBinding, robots: usize, rng: Rng) -> PlanController {
        let state = SwarmState::new(&plan, robots);
        let act = |kind| {
            plan.actuators
                .iter()
                .position(|a| a.kind == kind)
                .map(|i| ActuatorId(i as u16))
        };
        use crate::check::model::Side;
        let left_act = act(ActuatorKind::Wheel(Side::Left));
        let right_act = act(ActuatorKind::Wheel(Side::Right));
        let radio_open_always = plan
            .knowledge
            .iter()
            .map(|k| k.radio.is_none_or(|r| plan.incoming(r).is_empty()))
            .collect();
        let knowledge = KnowledgeRuntime::new(&plan, knowledge, robots);
        let sources = plan
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.kind.is_source())
            .map(|(i, n)| (i, n.kind, n.lo, n.hi))
            .collect();
        let steps: Vec<usize> = (0..plan.len())
            .filter(|&i| !plan.nodes[i].kind.is_source() && plan.nodes[i].kind != NodeKind::One)
            .collect();
        let gate_step = steps.iter().filter(|&&i| i < plan.gate_at as usize).count();
        let mut state = state;
        // The constant node is written once, in both buffers, and never recomputed.
        for (i, node) in plan.nodes.iter().enumerate() {
            if node.kind == NodeKind::One {
                for r in 0..robots {
                    state.values[r * plan.len() + i] = 1.0;
                    state.prev[r * plan.len() + i] = 1.0;
                }
            }
        }
        PlanController {
            gate_on: {
                let mut g = vec![0.0; plan.gates.len() + 1];
                g[plan.gates.len()] = 1.0;
                g
            },
            sources,
            steps,
            gate_step,
            winner: vec![u16::MAX; plan.actuators.len()],
            next: vec![0.0; plan.len()],
            plan,
            state,
            rng,
            knowledge,
            left_act,
            right_act,
            radio_open_always,
        }
    }

    /// The compiled plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The swarm's state after the last step.
    pub fn state(&self) -> &SwarmState {
        &self.state
    }
}

impl Controller for PlanController {
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame) {
        let robots = self.state.robots;
        let n = self.state.n;
        std::mem::swap(&mut self.state.values, &mut self.state.prev);
        let iterative = !matches!(self.plan.update, UpdateRule::FeedForward);
        if iterative {
            // Iterative rules start every tick from the previous tick's values.
            self.state.values.copy_from_slice(&self.state.prev);
        }
        let SwarmState {
            values,
            prev,
            timers,
            randoms,
            latches,
            counters,
            knowledge,
            ..
        } = &mut self.state;
        for r in 0..robots {
            let mut robot = Robot {
                plan: &self.plan,
                r,
                robots,
                frame: sensors,
                vals: &mut values[r * n..(r + 1) * n],
                prev: &prev[r * n..(r + 1) * n],
                timers,
                randoms,
                latches,
                counters,
                kvals: knowledge,
                knowledge: &mut self.knowledge,
                rng: &mut self.rng,
                gate_on: &mut self.gate_on,
                sources: &self.sources,
                steps: &self.steps,
                gate_step: self.gate_step,
                winner: &mut self.winner,
            };
            match self.plan.update {
                UpdateRule::FeedForward => robot.feedforward(),
                UpdateRule::Kosko {
                    epsilon,
                    iterations,
                } => robot.iterate::<0>(epsilon, iterations, &mut self.next),
                UpdateRule::ModifiedKosko {
                    epsilon,
                    iterations,
                } => robot.iterate::<1>(epsilon, iterations, &mut self.next),
                UpdateRule::Rescaled {
                    epsilon,
                    iterations,
                } => robot.iterate::<2>(epsilon, iterations, &mut self.next),
            }
            let vals = &values[r * n..(r + 1) * n];
            out.left[r] = self.plan.left.map_or(0.0, |w| vals[w.0 as usize]);
            out.right[r] = self.plan.right.map_or(0.0, |w| vals[w.0 as usize]);
            // NOTE: the trace rule: the top-level entry that won the left wheel, else the one
            // that won the right wheel, else none.
            let pick = |a: Option<ActuatorId>| a.map_or(u16::MAX, |a| self.winner[a.0 as usize]);
            let b = pick(self.left_act);
            out.behaviour[r] = if b != u16::MAX {
                b
            } else {
                pick(self.right_act)
            };
            let mut knows = false;
            let mut estimate = u16::MAX;
            let mut broadcast = None;
            for (k, slot) in self.plan.knowledge.iter().enumerate() {
                let kv = &knowledge[k * robots + r];
                knows |= kv.knows;
                if estimate == u16::MAX {
                    estimate = kv.state;
                }
                if broadcast.is_none() && slot.radio.is_some() {
                    let open = self.radio_open_always[k]
                        || slot.radio.is_some_and(|x| vals[x.0 as usize] > 0.5);
                    if open {
                        broadcast = kv.broadcast;
                    }
                }
            }
            out.knows[r] = knows;
            out.estimate[r] = estimate;
            out.broadcast[r] = broadcast;
        }
        self.state.tick += 1;
    }
}

/// One robot's view of the swarm state during a step.
struct Robot<'a> {
    plan: &'a Plan,
    r: usize,
    robots: usize,
    frame: &'a SensorFrame,
    vals: &'a mut [Real],
    prev: &'a [Real],
    timers: &'a mut [TimerState],
    randoms: &'a mut [RandomState],
    latches: &'a mut [bool],
    counters: &'a mut [CounterState],
    kvals: &'a mut [KnowledgeValues],
    knowledge: &'a mut KnowledgeRuntime,
    rng: &'a mut Rng,
    gate_on: &'a mut [Real],
    sources: &'a [(usize, NodeKind, Real, Real)],
    steps: &'a [usize],
    gate_step: usize,
    winner: &'a mut [u16],
}

#[inline(always)]
fn activate(a: Activation, x: Real) -> Real {
    match a {
        Activation::Linear => x,
        Activation::Sigmoid(l) => 1.0 / (1.0 + (-l * x).exp()),
        Activation::Tanh(l) => (l * x).tanh(),
        Activation::Bivalent => (x > 0.0) as u8 as Real,
        Activation::Trivalent => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Activation::Threshold(t) => (x >= t) as u8 as Real,
    }
}

/// Clamps to `[lo, hi]`; NaN becomes `lo`.
#[inline]
fn clamp(x: Real, lo: Real, hi: Real) -> Real {
    // Written with comparisons (not `max`/`min`) so that it compiles to maxss/minss; a NaN
    // fails the first comparison and becomes `lo`.
    let x = if x > lo { x } else { lo };
    if x < hi { x } else { hi }
}

/// `combine` over the enabled incoming edges of `edges`, each term `w * g(src)` where `g` is
/// the identity, or `2v - 1` when `RESCALE`. No enabled edge gives 0.
#[inline(always)]
fn combine<const RESCALE: bool>(
    combine: Combine,
    edges: &[PlanEdge],
    cur: &[Real],
    prev: &[Real],
    gate_on: &[Real],
) -> Real {
    // NOTE: ungated edges (gate NONE = u16::MAX) index the last mask entry, which is 1: the
    // sum needs no branch per edge, which matters because selections differ between robots.
    let last = gate_on.len() - 1;
    let mask = |e: &PlanEdge| gate_on[(e.gate.0 as usize).min(last)];
    let term = |e: &PlanEdge| {
        let v = if e.delayed {
            prev[e.from.0 as usize]
        } else {
            cur[e.from.0 as usize]
        };
        let v = if RESCALE { 2.0 * v - 1.0 } else { v };
        e.weight * v
    };
    match combine {
        Combine::Sum => edges.iter().map(|e| term(e) * mask(e)).sum(),
        Combine::Max => edges
            .iter()
            .filter(|e| mask(e) != 0.0)
            .map(term)
            .reduce(Real::max)
            .unwrap_or(0.0),
        Combine::Min => edges
            .iter()
            .filter(|e| mask(e) != 0.0)
            .map(term)
            .reduce(Real::min)
            .unwrap_or(0.0),
    }
}

fn operand(o: PlanOperand, vals: &[Real]) -> Real {
    match o {
        PlanOperand::Const(v) => v,
        PlanOperand::Node(n) => vals[n.0 as usize],
    }
}

impl Robot<'_> {
    /// Advances a stateful node's slot by one tick, reading its inputs from `vals`.
    #[inline(never)]
    fn update_slot(&mut self, kind: NodeKind) {
        let (r, robots) = (self.r, self.robots);
        match kind {
            NodeKind::Timer(s) => {
                let spec = &self.plan.timers[s.0 as usize];
                let st = &mut self.timers[s.0 as usize * robots + r];
                let duration = |phase: u32, vals: &[Real]| {
                    crate::compile::plan::seconds_to_ticks(operand(
                        spec.phases[phase as usize].1,
                        vals,
                    ))
                };
                if st.remaining == 0 {
                    // First tick: the first phase starts.
                    st.phase = 0;
                    st.remaining = duration(0, self.vals);
                } else {
                    st.remaining -= 1;
                    if st.remaining == 0 {
                        st.phase = (st.phase + 1) % spec.phases.len() as u32;
                        st.remaining = duration(st.phase, self.vals);
                    }
                }
            }
            NodeKind::Random(s) => {
                let spec = self.plan.randoms[s.0 as usize];
                let st = &mut self.randoms[s.0 as usize * robots + r];
                if st.remaining == 0 {
                    let lo = operand(spec.lo, self.vals);
                    let hi = operand(spec.hi, self.vals);
                    let u: Real = self.rng.random();
                    st.value = lo + (hi - lo) * u;
                    st.remaining = spec.period;
                }
                st.remaining -= 1;
            }
            NodeKind::Latch(s) => {
                let spec = self.plan.latches[s.0 as usize];
                let st = &mut self.latches[s.0 as usize * robots + r];
                if self.vals[spec.set.0 as usize] > 0.5 {
                    *st = true;
                } else if spec.reset.is_some_and(|x| self.vals[x.0 as usize] > 0.5) {
                    *st = false;
                }
            }
            NodeKind::Counter(s) => {
                let spec = self.plan.counters[s.0 as usize];
                let st = &mut self.counters[s.0 as usize * robots + r];
                let high = self.vals[spec.input.0 as usize] > 0.5;
                // NOTE: a reset wins over a rising edge on the same tick (the edge is consumed).
                if spec.reset.is_some_and(|x| self.vals[x.0 as usize] > 0.5) {
                    st.count = 0;
                } else if high && !st.high {
                    st.count = st.count.saturating_add(1);
                }
                st.high = high;
            }
            NodeKind::Knowledge(s) => {
                let spec = &self.plan.knowledge[s.0 as usize];
                let flag = |n: Option<NodeId>, raw: &[bool]| match n {
                    Some(n) => self.vals[n.0 as usize] > 0.5,
                    None => raw[r],
                };
                let inputs = KnowledgeInputs {
                    sightings: self.frame.sightings(r),
                    inbox: if spec.messages.is_some() {
                        self.frame.inbox(r)
                    } else {
                        &[]
                    },
                    on_target: flag(spec.on_target, &self.frame.on_target),
                    on_gateway: flag(spec.on_gateway, &self.frame.on_gateway),
                };
                self.kvals[s.0 as usize * robots + r] =
                    self.knowledge.step(s.0 as usize, r, &inputs, self.rng);
            }
            _ => {}
        }
    }

    /// Value of a stateful or derived node from its slot (after the slot's update).
    #[inline(always)]
    fn slot_value(&self, kind: NodeKind) -> Option<Real> {
        let (r, robots) = (self.r, self.robots);
        let v = match kind {
            NodeKind::Timer(s) => self.timers[s.0 as usize * robots + r].phase as Real,
            NodeKind::TimerPhase { timer, phase } => {
                (self.timers[timer.0 as usize * robots + r].phase == phase) as u8 as Real
            }
            NodeKind::Random(s) => self.randoms[s.0 as usize * robots + r].value,
            NodeKind::Latch(s) => self.latches[s.0 as usize * robots + r] as u8 as Real,
            NodeKind::Counter(s) => self.counters[s.0 as usize * robots + r].count as Real,
            NodeKind::Knowledge(s) => self.kvals[s.0 as usize * robots + r].confidence,
            NodeKind::KnowledgeOut { node, output } => {
                let k = &self.kvals[node.0 as usize * robots + r];
                match output {
                    KnowledgeOutput::InTarget => k.in_target as u8 as Real,
                    KnowledgeOutput::Confidence => k.confidence,
                    KnowledgeOutput::State => {
                        if k.state == u16::MAX {
                            0.0
                        } else {
                            k.state as Real
                        }
                    }
                    KnowledgeOutput::Knows => k.knows as u8 as Real,
                }
            }
            _ => return None,
        };
        Some(v)
    }

    /// Runs the gate program on `vals`: a table lookup when tabulated.
    #[inline(always)]
    fn gates(&mut self, vals: &[Real]) {
        if let Some(t) = &self.plan.gate_table {
            let mut k = 0usize;
            for (bit, c) in t.conditions.iter().enumerate() {
                k |= ((vals[c.0 as usize] > 0.5) as usize) << bit;
            }
            self.gate_on
                .copy_from_slice(&t.gates[k * t.stride..(k + 1) * t.stride]);
            self.winner
                .copy_from_slice(&t.winners[k * t.actuators..(k + 1) * t.actuators]);
            return;
        }
        let last = self.gate_on.len() - 1;
        self.gate_on[..last].fill(0.0);
        self.winner.fill(u16::MAX);
        run_gate_program(
            &self.plan.program,
            |n| vals[n.0 as usize] > 0.5,
            self.gate_on,
            self.winner,
        );
    }

    /// Evaluates node `i` once in feedforward order.
    #[inline(always)]
    fn ff_node(&mut self, i: usize) {
        let node = self.plan.nodes[i];
        let v = match node.kind {
            NodeKind::Computed => {
                let edges = &self.plan.edges[node.edge_start as usize..node.edge_end as usize];
                let x = combine::<false>(node.combine, edges, self.vals, self.prev, self.gate_on);
                clamp(activate(node.activation, x + node.bias), node.lo, node.hi)
            }
            kind => {
                if kind.is_stateful() {
                    self.update_slot(kind);
                }
                self.slot_value(kind).unwrap_or(0.0)
            }
        };
        self.vals[i] = v;
    }

    /// Reads this tick's sensors and streams.
    #[inline(always)]
    fn read_sources(&mut self) {
        for &(i, kind, lo, hi) in self.sources {
            let f = self.frame;
            let r = self.r;
            self.vals[i] = match kind {
                NodeKind::Proximity(k) => {
                    clamp(f.proximity[r * PROXIMITY_COUNT + k as usize], lo, hi)
                }
                NodeKind::Ground(k) => clamp(f.ground[r * GROUND_COUNT + k as usize], lo, hi),
                NodeKind::OnTarget => f.on_target[r] as u8 as Real,
                NodeKind::OnGateway => f.on_gateway[r] as u8 as Real,
                NodeKind::Stream(StreamDevice::Camera) => {
                    (f.sighting_offsets[r + 1] - f.sighting_offsets[r]) as Real
                }
                NodeKind::Stream(StreamDevice::Messages) => {
                    (f.inbox_offsets[r + 1] - f.inbox_offsets[r]) as Real
                }
                _ => 0.0,
            };
        }
    }

    /// Feedforward: every node once in topological order, gates once all conditions are known.
    fn feedforward(&mut self) {
        // Sources depend on nothing: they come first whatever the order says.
        self.read_sources();
        let steps = self.steps;
        let split = self.gate_step.min(steps.len());
        for &i in &steps[..split] {
            self.ff_node(i);
        }
        self.run_gates_on_vals();
        for &i in &steps[split..] {
            self.ff_node(i);
        }
    }

    /// Runs the gate program on the robot's current values.
    fn run_gates_on_vals(&mut self) {
        // The program only reads values; moving the slice out sidesteps the double borrow.
        let vals = std::mem::take(&mut self.vals);
        self.gates(vals);
        self.vals = vals;
    }

    /// Iterative rules: `MODE` 0 Kosko, 1 modified Kosko, 2 rescaled.
    fn iterate<const MODE: u8>(&mut self, epsilon: Real, iterations: u32, next: &mut [Real]) {
        let n = self.plan.len();
        // Sensors hold this tick's readings.
        self.read_sources();
        // Stateful concepts step once, from the previous tick's values (and fresh sensors).
        for i in 0..n {
            let kind = self.plan.nodes[i].kind;
            if kind.is_stateful() {
                self.update_slot(kind);
            }
        }
        for i in 0..n {
            if let Some(v) = self.slot_value(self.plan.nodes[i].kind) {
                self.vals[i] = v;
            }
        }
        // NOTE: at least one round, even if a model says `iterations = 0`.
        for _ in 0..iterations.max(1) {
            self.run_gates_on_vals();
            let mut delta: Real = 0.0;
            for i in 0..n {
                let node = self.plan.nodes[i];
                let old = self.vals[i];
                next[i] = if node.kind.is_computed() {
                    let edges = &self.plan.edges[node.edge_start as usize..node.edge_end as usize];
                    let x = if MODE == 2 {
                        combine::<true>(node.combine, edges, self.vals, self.prev, self.gate_on)
                            + (2.0 * old - 1.0)
                    } else {
                        let own = if MODE == 1 { old } else { 0.0 };
                        combine::<false>(node.combine, edges, self.vals, self.prev, self.gate_on)
                            + own
                    };
                    let v = clamp(activate(node.activation, x + node.bias), node.lo, node.hi);
                    delta = delta.max((v - old).abs());
                    v
                } else {
                    old
                };
            }
            self.vals.copy_from_slice(next);
            if delta <= epsilon {
                break;
            }
        }
    }
}
