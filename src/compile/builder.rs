//! Building a [`GraphModel`] by hand, and frames and a prior to run it on, for tests,
//! benchmarks and tools that bypass the parser.

use crate::check::model::{
    Activation, BehaviourExpr, Combine, Concept, ConceptId, ConceptKind, Condition, CounterNode,
    Edge, GraphModel, HmmNode, Instance, InstanceId, Kind, KnowledgeConcept, KnowledgeOutput,
    LatchNode, Operand, Origin, RandomNode, Resample, SelectEntry, SensorDevice, Side,
    SmallConcept, StreamDevice, TimerNode, UpdateRule,
};
use crate::knowledge::table::{Emission, KnowledgeSpec};
use crate::math::Real;
use crate::sim::frame::SensorFrame;
use nalgebra::DMatrix;

/// Accumulates concepts, edges, instances and drivers; defaults follow `grammar/README.md`
/// (sensors `[0, 1]`, wheels `[-0.2, 0.2]` m/s, others `[-1, 1]`, linear, sum, bias 0).
#[derive(Clone, Debug)]
pub struct ModelBuilder {
    model: GraphModel,
}

impl ModelBuilder {
    /// An empty graph with its constant-1 concept `one` (concept 0).
    pub fn new(name: &str, update: UpdateRule) -> ModelBuilder {
        let mut b = ModelBuilder {
            model: GraphModel {
                name: name.into(),
                update,
                concepts: Vec::new(),
                edges: Vec::new(),
                instances: Vec::new(),
                drivers: Vec::new(),
                one: ConceptId(0),
            },
        };
        let one = b.add("one", ConceptKind::Intermediate, (-1.0, 1.0));
        b.concept_mut(one).bias = 1.0;
        b
    }

    /// Continues building `model` (its concepts, edges, instances and drivers are kept).
    pub fn extend(model: GraphModel) -> ModelBuilder {
        ModelBuilder { model }
    }

    /// The constant-1 concept.
    pub fn one(&self) -> ConceptId {
        self.model.one
    }

    /// Adds a concept of `kind` with `range`, linear, sum, no bias, no owner.
    pub fn add(&mut self, name: &str, kind: ConceptKind, range: (Real, Real)) -> ConceptId {
        self.model.concepts.push(Concept {
            name: name.into(),
            kind,
            range,
            activation: Activation::Linear,
            combine: Combine::Sum,
            bias: 0.0,
            owner: None,
            origin: Origin::default(),
        });
        ConceptId(self.model.concepts.len() as u32 - 1)
    }

    /// The concept `id`, to adjust activation, combine, bias, range or owner.
    pub fn concept_mut(&mut self, id: ConceptId) -> &mut Concept {
        &mut self.model.concepts[id.0 as usize]
    }

    pub fn sensor(&mut self, name: &str, device: SensorDevice) -> ConceptId {
        self.add(name, ConceptKind::Sensor(device), (0.0, 1.0))
    }

    pub fn stream(&mut self, name: &str, device: StreamDevice) -> ConceptId {
        self.add(name, ConceptKind::Stream(device), (0.0, 1.0))
    }

    pub fn wheel(&mut self, name: &str, side: Side) -> ConceptId {
        self.add(name, ConceptKind::Wheel(side), (-0.2, 0.2))
    }

    pub fn broadcast(&mut self, name: &str) -> ConceptId {
        self.add(name, ConceptKind::Broadcast, (0.0, 1.0))
    }

    /// An ordinary concept in `[-1, 1]`.
    pub fn concept(&mut self, name: &str) -> ConceptId {
        self.add(name, ConceptKind::Intermediate, (-1.0, 1.0))
    }

    /// An ordinary concept with activation and combine.
    pub fn concept_with(
        &mut self,
        name: &str,
        activation: Activation,
        combine: Combine,
    ) -> ConceptId {
        let c = self.concept(name);
        let m = self.concept_mut(c);
        m.activation = activation;
        m.combine = combine;
        c
    }

    /// A timer and its phase concepts `name.phase`, in phase order.
    pub fn timer(&mut self, name: &str, phases: &[(&str, Operand)]) -> (ConceptId, Vec<ConceptId>) {
        let t = self.add(
            name,
            ConceptKind::Small(SmallConcept::Timer(TimerNode {
                phases: phases.iter().map(|(p, d)| (p.to_string(), *d)).collect(),
            })),
            (0.0, phases.len() as Real),
        );
        let outs = phases
            .iter()
            .enumerate()
            .map(|(i, (p, _))| {
                self.add(
                    &format!("{name}.{p}"),
                    ConceptKind::Output {
                        node: t,
                        kind: Kind::Timer,
                        output: i as u32,
                    },
                    (0.0, 1.0),
                )
            })
            .collect();
        (t, outs)
    }

    pub fn random(
        &mut self,
        name: &str,
        lo: Operand,
        hi: Operand,
        resample: Resample,
    ) -> ConceptId {
        let node = SmallConcept::Random(RandomNode { lo, hi, resample });
        self.add(name, ConceptKind::Small(node), (-1.0, 1.0))
    }

    pub fn latch(&mut self, name: &str, set: ConceptId, reset: Option<ConceptId>) -> ConceptId {
        let node = SmallConcept::Latch(LatchNode { set, reset });
        self.add(name, ConceptKind::Small(node), (0.0, 1.0))
    }

    pub fn counter(&mut self, name: &str, input: ConceptId, reset: Option<ConceptId>) -> ConceptId {
        let node = SmallConcept::Counter(CounterNode { input, reset });
        self.add(name, ConceptKind::Small(node), (0.0, 1.0e6))
    }

    /// A knowledge node and its four outputs (`in_target`, `confidence`, `state`, `knows`).
    pub fn knowledge(&mut self, name: &str, node: HmmNode) -> (ConceptId, [ConceptId; 4]) {
        let node = ConceptKind::Knowledge(KnowledgeConcept::Hmm(node));
        let k = self.add(name, node, (0.0, 1.0));
        let out = |b: &mut Self, o: KnowledgeOutput, s: &str| {
            let output = ConceptKind::Output {
                node: k,
                kind: Kind::Hmm,
                output: o as u32,
            };
            b.add(&format!("{name}.{s}"), output, (0.0, 1.0))
        };
        let outs = [
            out(self, KnowledgeOutput::InTarget, "in_target"),
            out(self, KnowledgeOutput::Confidence, "confidence"),
            out(self, KnowledgeOutput::State, "state"),
            out(self, KnowledgeOutput::Knows, "knows"),
        ];
        (k, outs)
    }

    /// A graph-body edge (always drives).
    pub fn edge(&mut self, from: ConceptId, to: ConceptId, weight: Real) {
        self.push_edge(from, to, weight, false, None);
    }

    /// A graph-body edge reading the previous tick.
    pub fn delayed(&mut self, from: ConceptId, to: ConceptId, weight: Real) {
        self.push_edge(from, to, weight, true, None);
    }

    /// An edge written inside instance `owner`.
    pub fn owned_edge(&mut self, owner: InstanceId, from: ConceptId, to: ConceptId, weight: Real) {
        self.push_edge(from, to, weight, false, Some(owner));
    }

    /// A gated bias `bias to : weight` inside instance `owner`.
    pub fn owned_bias(&mut self, owner: InstanceId, to: ConceptId, weight: Real) {
        let one = self.model.one;
        self.push_edge(one, to, weight, false, Some(owner));
    }

    pub fn push_edge(
        &mut self,
        from: ConceptId,
        to: ConceptId,
        weight: Real,
        delayed: bool,
        owner: Option<InstanceId>,
    ) {
        self.model.edges.push(Edge {
            from,
            to,
            weight,
            delayed,
            owner,
            origin: Origin::default(),
        });
    }

    /// A behaviour instance.
    pub fn instance(
        &mut self,
        name: &str,
        template: &str,
        parent: Option<InstanceId>,
    ) -> InstanceId {
        self.model.instances.push(Instance {
            name: name.into(),
            template: template.into(),
            parent,
            origin: Origin::default(),
        });
        InstanceId(self.model.instances.len() as u32 - 1)
    }

    /// A top-level driver (usually a `select`).
    pub fn driver(&mut self, expr: BehaviourExpr) {
        self.model.drivers.push(expr);
    }

    pub fn build(self) -> GraphModel {
        self.model
    }
}

/// A select entry `label when concept` (or `when not concept`).
pub fn when(
    label: &str,
    behaviour: BehaviourExpr,
    concept: ConceptId,
    negate: bool,
) -> SelectEntry {
    SelectEntry {
        behaviour,
        when: Condition::When { concept, negate },
        label: label.into(),
        origin: Origin::default(),
    }
}

/// A select entry `label otherwise`.
pub fn otherwise(label: &str, behaviour: BehaviourExpr) -> SelectEntry {
    SelectEntry {
        behaviour,
        when: Condition::Always,
        label: label.into(),
        origin: Origin::default(),
    }
}

/// The expression naming one instance.
pub fn inst(i: InstanceId) -> BehaviourExpr {
    BehaviourExpr::Instance(i)
}

/// A model shaped like the study's semantic search controller (`language-sketch.md`): four
/// front proximity sensors, max/min combine with a threshold, a walk/turn timer, random
/// turning (one random direction per 1 s turn, as `graphs/behaviours.fcm`'s `random_turn`),
/// four behaviour instances and a nested select.
///
/// With `knowledge`, `detailed_search` is selected by a Room Confidence node's `in_target`;
/// without, by a latch set on the target disk (the no-knowledge variant).
pub fn semantic_search(knowledge: bool) -> GraphModel {
    use crate::check::model::Exchange;
    let mut b = ModelBuilder::new("semantic_search", UpdateRule::FeedForward);
    let ps0 = b.sensor("ps0", SensorDevice::Proximity(0));
    let ps1 = b.sensor("ps1", SensorDevice::Proximity(1));
    let ps6 = b.sensor("ps6", SensorDevice::Proximity(6));
    let ps7 = b.sensor("ps7", SensorDevice::Proximity(7));
    let on_target = b.sensor("on_target", SensorDevice::OnTarget);
    let sightings = b.stream("sightings", StreamDevice::Camera);
    let lw = b.wheel("left_wheel", Side::Left);
    let rw = b.wheel("right_wheel", Side::Right);
    let left_front = b.concept_with("left_front", Activation::Linear, Combine::Max);
    b.edge(ps0, left_front, 1.0);
    b.edge(ps1, left_front, 1.0);
    let right_front = b.concept_with("right_front", Activation::Linear, Combine::Max);
    b.edge(ps6, right_front, 1.0);
    b.edge(ps7, right_front, 1.0);
    let cornered = b.concept_with("cornered", Activation::Threshold(0.3), Combine::Min);
    b.edge(left_front, cornered, 1.0);
    b.edge(right_front, cornered, 1.0);
    let in_target = if knowledge {
        let on_gateway = b.sensor("on_gateway", SensorDevice::OnGateway);
        let (_, outs) = b.knowledge(
            "room",
            HmmNode {
                learn: false,
                exchange: Exchange::None,
                gateway: None,
                sightings,
                on_target: Some(on_target),
                on_gateway: Some(on_gateway),
                messages: None,
                radio: None,
            },
        );
        outs[0]
    } else {
        let _ = sightings;
        b.latch("found", on_target, None)
    };
    let (_, phases) = b.timer(
        "pace",
        &[("walk", Operand::Const(4.0)), ("turn", Operand::Const(1.0))],
    );

    let avoid = b.instance("avoid", "obstacle_avoidance", None);
    b.owned_edge(avoid, left_front, rw, -0.5);
    b.owned_edge(avoid, right_front, lw, -0.5);
    let walk = b.instance("walk", "straight_walk", None);
    b.owned_bias(walk, lw, 0.2);
    b.owned_bias(walk, rw, 0.2);
    let turn = b.instance("turn", "random_turn", None);
    let spin_l = b.random(
        "turn.spin_left",
        Operand::Const(-0.2),
        Operand::Const(0.2),
        Resample::Every(1.0),
    );
    let spin_r = b.random(
        "turn.spin_right",
        Operand::Const(-0.2),
        Operand::Const(0.2),
        Resample::Every(1.0),
    );
    b.concept_mut(spin_l).owner = Some(turn);
    b.concept_mut(spin_r).owner = Some(turn);
    b.owned_edge(turn, spin_l, lw, 1.0);
    b.owned_edge(turn, spin_r, rw, 1.0);
    let escape = b.instance("escape", "collision_avoidance", None);
    b.owned_bias(escape, lw, 0.0);
    b.owned_bias(escape, rw, 0.2);

    let detailed = BehaviourExpr::Sum(vec![
        BehaviourExpr::Select(vec![
            when("turn", inst(turn), phases[1], false),
            otherwise("walk", inst(walk)),
        ]),
        inst(avoid),
    ]);
    let next_room = BehaviourExpr::Sum(vec![inst(walk), inst(avoid)]);
    b.driver(BehaviourExpr::Select(vec![
        when("escape", inst(escape), cornered, false),
        when("detailed_search", detailed, in_target, false),
        otherwise("go_to_next_room", next_room),
    ]));
    b.build()
}

/// A sensor frame for `robots` robots that sense nothing: proximity 0, white ground (1), off
/// the target and gateways, no sightings, no messages, no motion.
pub fn quiet_frame(robots: usize) -> SensorFrame {
    SensorFrame::new(robots)
}

/// [`quiet_frame`] where robots see varied obstacles (proximity up to 0.6) and every third
/// robot stands on the target.
pub fn busy_frame(robots: usize) -> SensorFrame {
    let mut frame = quiet_frame(robots);
    for (i, p) in frame.proximity.iter_mut().enumerate() {
        *p = ((i * 37) % 101) as Real / 100.0 * 0.6;
    }
    for (r, on) in frame.on_target.iter_mut().enumerate() {
        *on = r % 3 == 0;
    }
    frame
}

/// The study's four-room prior (section 5, experiment 1): transition A, object O`i` only in
/// room R`i` (emission 0.7 there, 0.1 elsewhere), initial R1, target R3.
pub fn four_rooms_prior() -> KnowledgeSpec {
    KnowledgeSpec {
        name: "prior".into(),
        states: ["R1", "R2", "R3", "R4"].map(String::from).to_vec(),
        observations: ["O1", "O2", "O3", "O4"].map(String::from).to_vec(),
        transition: DMatrix::from_row_slice(
            4,
            4,
            &[
                0.70, 0.15, 0.01, 0.15, //
                0.15, 0.70, 0.15, 0.01, //
                0.01, 0.15, 0.70, 0.15, //
                0.15, 0.01, 0.15, 0.70,
            ],
        ),
        emission: Emission::Table(DMatrix::from_fn(
            4,
            4,
            |s, o| if s == o { 0.7 } else { 0.1 },
        )),
        initial: vec![1.0, 0.0, 0.0, 0.0],
        target: 2,
        learning: None,
    }
}
