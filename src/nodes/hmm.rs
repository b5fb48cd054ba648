//! `knowledge NAME = hmm(MODE) [<- INPUT, ...] [-> RADIO]`: the Room Confidence node. Its
//! signature row, its outputs (`NAME.in_target`, ...), what it exchanges, its concept in the
//! checked model with its binding, and its slot in the plan; its swarm runtime is
//! `crate::knowledge::swarm`.

use super::slot::{ConceptId, KnowledgeNode, NodeArgs, NodeId, SwarmSlot};
use super::{
    ArgSpec, ArgType, COUNT, Device, FLAG, Kind, OutputSpec, PortSpec, Signature, Unit, arg, output,
};

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Hmm,
    keyword: "knowledge",
    call: "hmm",
    args: &[
        ArgSpec {
            positional: true,
            ..arg(
                "mode",
                ArgType::Word(&["prior", "learn", "learning"]),
                "prior knowledge or section 6 learning (`learning` is `learn`)",
            )
        },
        arg(
            "share",
            ArgType::Word(&["none", "learned", "estimate"]),
            "what is exchanged; default: none without a radio, else learned (learn) or estimate (prior)",
        ),
        arg(
            "gateway",
            ArgType::Word(&["end", "lower", "keep"]),
            "what a gateway does to the belief; default: end (learn), lower (share = estimate), else keep",
        ),
    ],
    ports: &[
        PortSpec {
            device: Device::Camera,
            required: true,
            doc: "objects recognised",
        },
        PortSpec {
            device: Device::Messages,
            required: false,
            doc: "needed when sharing",
        },
        PortSpec {
            device: Device::OnTarget,
            required: false,
            doc: "needed when learning; unbound: the raw sensor",
        },
        PortSpec {
            device: Device::OnGateway,
            required: false,
            doc: "needed when learning or sharing estimates; unbound: the raw sensor",
        },
    ],
    outputs: &HMM_OUTPUTS,
    value: output("", FLAG, Unit::None, "confidence"),
    resample: false,
    doc: "the Room Confidence node: an HMM forward filter over the rooms",
};

/// What a knowledge concept exchanges with neighbours.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Exchange {
    /// No messages.
    #[default]
    None,
    /// Section 6: learned target-room objects are sent and relayed.
    Learned,
    /// Section 7: (estimated room, confidence) is sent; higher confidence wins; belief reset
    /// on crossing a gateway.
    Estimate,
}

impl Exchange {
    /// `hmm(share = WORD)`, in the order of the words the checker suggests.
    pub const WORDS: [(&'static str, Exchange); 3] = [
        ("none", Exchange::None),
        ("learned", Exchange::Learned),
        ("estimate", Exchange::Estimate),
    ];
}

/// What a knowledge concept does on the tick a ground sensor first reads gateway paint.
///
/// NOTE: the thesis detects gateways only in 5.1.1.1 (a learner stops labelling) and 6.1.1
/// (estimate sharing: "the confidence of being in each room is set to an equal and low
/// value"); `docs/fidelity.md` section 4 weighs the readings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GatewayRule {
    /// The belief becomes uniform and the robot holds no estimate until evidence separates
    /// the states: it knows it left the room. A learner's rule (5.1.1.1), which no other
    /// rule can be: a uniform two-state belief would keep its Target estimate for ever.
    End,
    /// The belief becomes uniform ("equal and low", 6.1.1) and the estimate follows the tie
    /// rule: the last estimate stays until an object or a more confident neighbour replaces
    /// it. Only the confidence drops.
    Lower,
    /// Gateways change nothing (chapter 4: only objects change the estimate).
    Keep,
}

impl GatewayRule {
    /// `hmm(gateway = WORD)`, in the order of the signature's words.
    pub const WORDS: [(&'static str, GatewayRule); 3] = [
        ("end", GatewayRule::End),
        ("lower", GatewayRule::Lower),
        ("keep", GatewayRule::Keep),
    ];

    /// The word `hmm(gateway = ...)` writes for it.
    pub fn word(self) -> &'static str {
        match self {
            GatewayRule::End => "end",
            GatewayRule::Lower => "lower",
            GatewayRule::Keep => "keep",
        }
    }
}

/// Outputs of a knowledge (HMM) concept, reached as `room.in_target` and so on, in the order
/// of [`HMM_OUTPUTS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnowledgeOutput {
    /// 1 when the estimated state is the target state.
    InTarget,
    /// Probability of the estimated state.
    Confidence,
    /// Index of the estimated state.
    State,
    /// 1 when the robot holds knowledge (prior, learned or received).
    Knows,
}

impl KnowledgeOutput {
    /// Every output, in table order.
    pub const ALL: [KnowledgeOutput; 4] = [
        KnowledgeOutput::InTarget,
        KnowledgeOutput::Confidence,
        KnowledgeOutput::State,
        KnowledgeOutput::Knows,
    ];
    /// The output's row of [`HMM_OUTPUTS`].
    pub fn spec(self) -> &'static OutputSpec {
        &HMM_OUTPUTS[self as usize]
    }
}

/// The outputs of `hmm`, in the order of [`KnowledgeOutput`].
pub const HMM_OUTPUTS: [OutputSpec; 4] = [
    output(
        "in_target",
        FLAG,
        Unit::None,
        "1 when the estimated state is the target state",
    ),
    output(
        "confidence",
        FLAG,
        Unit::None,
        "probability of the estimated state",
    ),
    output("state", COUNT, Unit::None, "index of the estimated state"),
    output(
        "knows",
        FLAG,
        Unit::None,
        "1 when the robot holds knowledge",
    ),
];

/// The Room Confidence node in the checked model (an HMM forward filter).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HmmNode {
    /// Section 6 learning: label objects seen in the target room after finding the target.
    pub learn: bool,
    pub exchange: Exchange,
    /// `gateway = ...` as written; `None`: the model's default (see
    /// `crate::knowledge::KnowledgeConfig::gateway`).
    pub gateway: Option<GatewayRule>,
    pub sightings: ConceptId,
    pub on_target: Option<ConceptId>,
    pub on_gateway: Option<ConceptId>,
    pub messages: Option<ConceptId>,
    pub radio: Option<ConceptId>,
}

impl KnowledgeNode for HmmNode {
    type Slot = KnowledgeSlot;

    fn bind(args: &mut dyn NodeArgs) -> Option<HmmNode> {
        let mode = args.word("mode")?;
        let share = args.word("share")?;
        let gateway = args.word("gateway")?;
        // `prior`, `learn`, `learning` (an alias of `learn`).
        let learn = mode.is_some_and(|i| i > 0);
        let share: Option<Exchange> = share.map(|i| Exchange::WORDS[i].1);
        let gateway: Option<GatewayRule> = gateway.map(|i| GatewayRule::WORDS[i].1);
        if learn && let Some(rule) = gateway.filter(|&g| g != GatewayRule::End) {
            args.bad_value(
                Some("gateway"),
                format!("a learning node cannot take `gateway = {}`", rule.word()),
                "a learner's belief ends at every gateway",
                Some(
                    "remove it or write `gateway = end`: the gateway is how a learner knows it left the Target Room (thesis 5.1.1.1), and a two-state belief made uniform would keep its Target estimate for ever",
                ),
            );
            return None;
        }
        let radio = args.radio()?;
        let mut node = HmmNode {
            learn,
            exchange: share.unwrap_or(match (radio.is_some(), learn) {
                (false, _) => Exchange::None,
                (true, true) => Exchange::Learned,
                (true, false) => Exchange::Estimate,
            }),
            gateway,
            sightings: ConceptId::default(),
            on_target: args.port(Device::OnTarget)?,
            on_gateway: args.port(Device::OnGateway)?,
            messages: args.port(Device::Messages)?,
            radio,
        };
        let Some(sightings) = args.port(Device::Camera)? else {
            args.missing(
                "a knowledge concept needs a camera input".to_string(),
                "add `<- sightings` (a `camera` sensor)",
                None,
                true,
            );
            return None;
        };
        node.sightings = sightings;
        let mut need = Vec::new();
        if learn && node.on_target.is_none() {
            need.push("on_target");
        }
        let resets = learn
            || node.exchange == Exchange::Estimate
            || gateway.is_some_and(|g| g != GatewayRule::Keep);
        if resets && node.on_gateway.is_none() {
            need.push("on_gateway");
        }
        if node.exchange != Exchange::None && node.messages.is_none() {
            need.push("messages");
        }
        if !need.is_empty() {
            args.missing(
                format!(
                    "knowledge `{}` needs inputs {}",
                    args.name(),
                    need.join(", ")
                ),
                "learning and sharing read these devices",
                Some(&format!(
                    "add them after `<-`: `<- sightings, {}`",
                    need.join(", ")
                )),
                false,
            );
            return None;
        }
        if node.exchange != Exchange::None && node.radio.is_none() {
            args.missing(
                "sharing needs a radio".to_string(),
                "add `-> radio` (a `broadcast` actuator)",
                None,
                false,
            );
            return None;
        }
        Some(node)
    }

    fn inputs(&self, out: &mut Vec<ConceptId>) {
        out.push(self.sightings);
        out.extend(self.on_target);
        out.extend(self.on_gateway);
        out.extend(self.messages);
    }

    fn radio(&self) -> Option<ConceptId> {
        self.radio
    }

    fn describe(&self) -> String {
        "knowledge node: the HMM room confidence, from its camera sightings".to_string()
    }

    fn lower(&self, node: &dyn Fn(ConceptId) -> NodeId) -> KnowledgeSlot {
        KnowledgeSlot {
            learn: self.learn,
            exchange: self.exchange,
            gateway: self.gateway,
            sightings: node(self.sightings),
            on_target: self.on_target.map(node),
            on_gateway: self.on_gateway.map(node),
            messages: self.messages.map(node),
            radio: self.radio.map(node),
        }
    }
}

/// A Room Confidence node's slot in the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnowledgeSlot {
    pub learn: bool,
    pub exchange: Exchange,
    /// `gateway = ...` as written; `None`: the model's default.
    pub gateway: Option<GatewayRule>,
    pub sightings: NodeId,
    pub on_target: Option<NodeId>,
    pub on_gateway: Option<NodeId>,
    pub messages: Option<NodeId>,
    /// The broadcast actuator the node's messages leave through.
    pub radio: Option<NodeId>,
}

impl SwarmSlot for KnowledgeSlot {
    /// The flags it reads from bound concepts (sightings and messages come from the frame).
    fn inputs(&self, mark: &mut dyn FnMut(NodeId)) {
        self.on_target.into_iter().for_each(&mut *mark);
        self.on_gateway.into_iter().for_each(mark);
    }

    fn radio(&self) -> Option<NodeId> {
        self.radio
    }

    fn show(&self, name: &dyn Fn(NodeId) -> String) -> String {
        let ex = match self.exchange {
            Exchange::None => "none",
            Exchange::Learned => "learned",
            Exchange::Estimate => "estimate",
        };
        // Only a written rule is shown (plans without one print as before).
        let gateway = self
            .gateway
            .map_or(String::new(), |g| format!(", gateway {}", g.word()));
        let or = |n: Option<NodeId>| n.map_or("-".into(), name);
        format!(
            "learn {}, exchange {ex}{gateway}, sightings {}, on_target {}, on_gateway {}, messages {}, radio {}",
            self.learn,
            name(self.sightings),
            or(self.on_target),
            or(self.on_gateway),
            or(self.messages),
            or(self.radio)
        )
    }
}
