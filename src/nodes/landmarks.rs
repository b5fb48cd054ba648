//! `knowledge NAME = landmarks(...) <- INPUT, ... [-> RADIO]`: the semantic landmark
//! labelling node. Its signature row, its outputs (`NAME.step`, ...), its configuration, its
//! concept in the checked model with its binding, and its slot in the plan; its swarm
//! runtime is `crate::knowledge::landmarks`.

use super::slot::{ConceptId, KnowledgeNode, NodeArgs, NodeId, SwarmSlot};
use super::{
    ArgSpec, ArgType, COUNT, Device, FLAG, Kind, OutputSpec, PortSpec, Signature, Unit, arg,
    output, quantity,
};
use crate::math::Real;

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Landmarks,
    keyword: "knowledge",
    call: "landmarks",
    args: &[
        quantity("threshold", Unit::Length, 2.0, "labelling distance"),
        quantity(
            "belief",
            Unit::Length,
            2.0,
            "abandon a description this far from where it was got",
        ),
        ArgSpec {
            default: Some(1.0),
            ..arg(
                "dominate",
                ArgType::Word(&["near", "far"]),
                "which description wins a conflict (1 near, 0 far)",
            )
        },
        ArgSpec {
            default: Some(1.0),
            ..arg(
                "review",
                ArgType::Word(&["each", "first"]),
                "who labels on the target (1 each robot on its own first find, 0 only a robot holding no labels)",
            )
        },
        ArgSpec {
            default: Some(1.0),
            ..arg(
                "record",
                ArgType::Flag,
                "remember landmarks; false is the random-walk baseline",
            )
        },
        ArgSpec {
            default: Some(LANDMARK_HOPS as Real),
            ..arg(
                "hops",
                ArgType::Whole { lo: 1, hi: 200 },
                "hop-count of a robot on the target",
            )
        },
        quantity(
            "near",
            Unit::Time,
            2.0,
            "step length with a near description",
        ),
        quantity("far", Unit::Time, 8.0, "step length with a far description"),
        quantity(
            "unclear",
            Unit::Time,
            4.0,
            "step length with no description",
        ),
        arg(
            "turn",
            ArgType::Concept,
            "a new heading is chosen when it rises above 0.5",
        ),
    ],
    ports: &[
        PortSpec {
            device: Device::Camera,
            required: true,
            doc: "landmarks in view",
        },
        PortSpec {
            device: Device::Odometry,
            required: true,
            doc: "where descriptions were got",
        },
        PortSpec {
            device: Device::Messages,
            required: false,
            doc: "needed with a radio",
        },
        PortSpec {
            device: Device::OnTarget,
            required: false,
            doc: "unbound: the raw sensor",
        },
    ],
    outputs: &LANDMARK_OUTPUTS,
    value: output("", COUNT, Unit::Time, "step length"),
    resample: false,
    doc: "the semantic landmark labelling node (study section 8, item 7)",
};

/// Which description wins when a near and a far one conflict (landmark method).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dominate {
    Near,
    Far,
}

/// Which robots label the landmarks they remember on reaching the target (A §4.2: "The
/// semantic description arises at the first time a robot finds the target"; methods note 41).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Review {
    /// Each robot, once, on its own first find (its own review updates received labels of the
    /// landmarks it remembers). The text's reading (docs/fidelity.md, section 6).
    Each,
    /// A robot on the target that holds no labels yet, own or received: as far as it knows,
    /// the swarm's first finder. A robot that received labels never reviews its own memory.
    First,
}

/// Outputs of a landmark node, reached as `marks.step` and so on, in the order of
/// [`LANDMARK_OUTPUTS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandmarkOutput {
    /// Step length by the robot's description, s.
    Step,
    /// Chosen heading minus odometry heading, rad, in (-pi, pi].
    Error,
    /// 1 when the robot holds labels or a description.
    Knows,
    /// 1 while the robot's description is near.
    Near,
    /// 1 while the robot's description is far.
    Far,
}

impl LandmarkOutput {
    /// Every output, in table order.
    pub const ALL: [LandmarkOutput; 5] = [
        LandmarkOutput::Step,
        LandmarkOutput::Error,
        LandmarkOutput::Knows,
        LandmarkOutput::Near,
        LandmarkOutput::Far,
    ];
    /// The output's row of [`LANDMARK_OUTPUTS`].
    pub fn spec(self) -> &'static OutputSpec {
        &LANDMARK_OUTPUTS[self as usize]
    }
}

/// Default hop-count of a robot on the target (`landmarks(hops = N)`).
pub const LANDMARK_HOPS: u8 = 5;

/// The outputs of `landmarks`, in the order of [`LandmarkOutput`].
pub const LANDMARK_OUTPUTS: [OutputSpec; 5] = [
    output(
        "step",
        COUNT,
        Unit::Time,
        "step length by the robot's description",
    ),
    output(
        "error",
        (-std::f32::consts::PI, std::f32::consts::PI),
        Unit::None,
        "chosen heading minus odometry heading, rad, in (-pi, pi]",
    ),
    output(
        "knows",
        FLAG,
        Unit::None,
        "1 when the robot holds labels or a description",
    ),
    output(
        "near",
        FLAG,
        Unit::None,
        "1 while the robot's description is near",
    ),
    output(
        "far",
        FLAG,
        Unit::None,
        "1 while the robot's description is far",
    ),
];

/// How a landmark concept behaves, from the graph's `landmarks(...)` call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkConfig {
    /// Labelling distance, m: a remembered landmark closer than this to the target is near.
    pub threshold: Real,
    /// A description is abandoned beyond this distance from where it was got, m.
    pub belief: Real,
    pub dominate: Dominate,
    /// Which robots label the landmarks they remember on reaching the target.
    pub review: Review,
    /// Remember, label and recognise landmarks (false: the random-walk baseline, which keeps
    /// descriptions; see `crate::knowledge::landmarks`).
    pub record: bool,
    /// Hop-count of a robot on the target (the highest count, A §4.3).
    pub hops: u8,
    /// Step lengths, s.
    pub near_step: Real,
    pub far_step: Real,
    pub unclear_step: Real,
    /// Send descriptions and labels.
    pub share: bool,
}

/// The semantic landmark labelling node (study section 8, item 7) in the checked model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkNode {
    /// How it behaves (`share` is whether it has a radio).
    pub config: LandmarkConfig,
    pub sightings: ConceptId,
    pub odometry: ConceptId,
    pub on_target: Option<ConceptId>,
    pub messages: Option<ConceptId>,
    pub radio: Option<ConceptId>,
    /// Rising edge: choose a new heading.
    pub turn: Option<ConceptId>,
}

impl Default for LandmarkNode {
    /// The signature's defaults, every input the constant-1 concept.
    fn default() -> LandmarkNode {
        let sig = &SIGNATURE;
        LandmarkNode {
            config: LandmarkConfig {
                threshold: sig.default("threshold"),
                belief: sig.default("belief"),
                dominate: if sig.default("dominate") == 1.0 {
                    Dominate::Near
                } else {
                    Dominate::Far
                },
                review: if sig.default("review") == 1.0 {
                    Review::Each
                } else {
                    Review::First
                },
                record: sig.default("record") != 0.0,
                hops: LANDMARK_HOPS,
                near_step: sig.default("near"),
                far_step: sig.default("far"),
                unclear_step: sig.default("unclear"),
                share: false,
            },
            sightings: ConceptId::default(),
            odometry: ConceptId::default(),
            on_target: None,
            messages: None,
            radio: None,
            turn: None,
        }
    }
}

impl KnowledgeNode for LandmarkNode {
    type Slot = LandmarkSlot;

    /// Every argument is checked (and reported), in the signature's order, before the ports;
    /// the node is refused after any diagnostic.
    fn bind(args: &mut dyn NodeArgs) -> Option<LandmarkNode> {
        let mut node = LandmarkNode::default();
        let mut ok = true;
        let n = &mut node.config;
        take(args.quantity("threshold"), &mut n.threshold, &mut ok);
        take(args.quantity("belief"), &mut n.belief, &mut ok);
        let dominate = args.word("dominate");
        let dominate = dominate.map(|w| w.map(|i| [Dominate::Near, Dominate::Far][i.min(1)]));
        take(dominate, &mut n.dominate, &mut ok);
        let review = args.word("review");
        let review = review.map(|w| w.map(|i| [Review::Each, Review::First][i.min(1)]));
        take(review, &mut n.review, &mut ok);
        take(args.flag("record"), &mut n.record, &mut ok);
        let hops = args.whole("hops").map(|h| h.map(|v| v as u8));
        take(hops, &mut n.hops, &mut ok);
        take(args.quantity("near"), &mut n.near_step, &mut ok);
        take(args.quantity("far"), &mut n.far_step, &mut ok);
        take(args.quantity("unclear"), &mut n.unclear_step, &mut ok);
        let turn = args.concept("turn").map(|c| c.map(Some));
        take(turn, &mut node.turn, &mut ok);
        node.radio = args.radio()?;
        node.config.share = node.radio.is_some();
        node.messages = args.port(Device::Messages)?;
        node.on_target = args.port(Device::OnTarget)?;
        let sightings = args.port(Device::Camera)?;
        let odometry = args.port(Device::Odometry)?;
        let mut need = Vec::new();
        if sightings.is_none() {
            need.push("a camera");
        }
        if odometry.is_none() {
            need.push("odometry");
        }
        if node.radio.is_some() && node.messages.is_none() {
            need.push("messages");
        }
        if !need.is_empty() {
            args.missing(
                format!(
                    "landmarks `{}` needs inputs {}",
                    args.name(),
                    need.join(", ")
                ),
                "the method reads these devices",
                Some("e.g. `<- sightings, inbox, odometry, found -> radio`"),
                false,
            );
            return None;
        }
        if !ok {
            return None;
        }
        node.sightings = sightings.unwrap_or_default();
        node.odometry = odometry.unwrap_or_default();
        Some(node)
    }

    fn inputs(&self, out: &mut Vec<ConceptId>) {
        out.push(self.sightings);
        out.push(self.odometry);
        out.extend(self.on_target);
        out.extend(self.messages);
        out.extend(self.turn);
    }

    fn radio(&self) -> Option<ConceptId> {
        self.radio
    }

    fn describe(&self) -> String {
        "landmark node: near/far landmark labels".to_string()
    }

    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> LandmarkSlot {
        LandmarkSlot {
            config: LandmarkConfig {
                share: self.radio.is_some(),
                ..self.config
            },
            sightings: node(self.sightings),
            odometry: node(self.odometry),
            on_target: self.on_target.map(node),
            messages: self.messages.map(node),
            radio: self.radio.map(node),
            turn: self.turn.map(node),
        }
    }
}

/// A bound argument into `to` (left as it is when the call leaves the argument out); `ok`
/// becomes false after a diagnostic.
fn take<T>(got: Option<Option<T>>, to: &mut T, ok: &mut bool) {
    match got {
        Some(Some(v)) => *to = v,
        Some(None) => {}
        None => *ok = false,
    }
}

/// A landmark node's slot in the plan: its configuration and inputs.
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

impl SwarmSlot for LandmarkSlot {
    /// The flags it reads from bound concepts (the streams come from the frame).
    fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
        self.on_target.into_iter().for_each(&mut *mark);
        self.turn.into_iter().for_each(mark);
    }

    fn radio(&self) -> Option<NodeId> {
        self.radio
    }

    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
        let c = &self.config;
        let or = |n: Option<NodeId>| n.map_or("-".into(), name);
        format!(
            "landmarks threshold {} m, belief {} m, dominate {}, review {}, record {}, hops {}, steps {}/{}/{} s, sightings {}, odometry {}, on_target {}, messages {}, radio {}, turn {}",
            c.threshold,
            c.belief,
            match c.dominate {
                Dominate::Near => "near",
                Dominate::Far => "far",
            },
            match c.review {
                Review::Each => "each",
                Review::First => "first",
            },
            c.record,
            c.hops,
            c.near_step,
            c.far_step,
            c.unclear_step,
            name(self.sightings),
            name(self.odometry),
            or(self.on_target),
            or(self.messages),
            or(self.radio),
            or(self.turn)
        )
    }
}
