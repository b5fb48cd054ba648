//! `knowledge NAME = hmm(MODE) [<- INPUT, ...] [-> RADIO]`: the Room Confidence node. Its
//! signature row, its outputs (`NAME.in_target`, ...) and what it exchanges; its swarm runtime
//! is `crate::knowledge::swarm`.

use super::{ArgSpec, Kind, ArgType, Device, FLAG, COUNT, OutputSpec, PortSpec, Signature, Unit, arg, output};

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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exchange {
    /// No messages.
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
