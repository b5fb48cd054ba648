//! The node catalogue: the language's vocabulary in one place. Every device a concept can
//! bind ([`device`]) and every node kind with a state or a computation of its own
//! ([`Kind`]: `timer`, `random`, `latch`, `counter`, `hmm`, `landmarks`), each with its
//! signature (call names, arguments with units, defaults and bounds, ports bound by device,
//! outputs with ranges), its configuration types and its per-robot state and step
//! ([`state`]; the knowledge nodes' swarm runtimes live in [`crate::knowledge`]).
//!
//! NOTE: the catalogue knows no model or plan ids: it sits between `check` (which resolves
//! calls against [`Signature`]s and device names against [`device::DEVICES`]) and
//! `knowledge`/`sim`, so no import runs back up. `compile` lowers the checked model's
//! concepts to the same kinds and the evaluator dispatches on them with `match` over closed
//! enums: nothing in the tick goes through a vtable.

pub mod device;
pub mod state;

pub use device::{Binding, Device, DeviceSpec, SensorDevice, Side, StreamDevice};

use crate::math::Real;

/// The unit of an argument, output or device (the simulator's device files name theirs).
pub use crate::sim::devices::Unit;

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

/// Which description wins when a near and a far one conflict (landmark method).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dominate {
    Near,
    Far,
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

/// Every node kind of the catalogue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Timer,
    Random,
    Latch,
    Counter,
    Hmm,
    Landmarks,
}

impl Kind {
    /// Every kind, in the order of [`SIGNATURES`].
    pub const ALL: [Kind; 6] = [
        Kind::Timer,
        Kind::Random,
        Kind::Latch,
        Kind::Counter,
        Kind::Hmm,
        Kind::Landmarks,
    ];
    /// The kind's signature.
    pub fn signature(self) -> &'static Signature {
        &SIGNATURES[self as usize]
    }
}

/// What an argument accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgType {
    /// A quantity in `unit`, or a concept read each tick when `concept` is set.
    Quantity { unit: Unit, concept: bool },
    /// A concept, read each tick (a flag above 0.5, or a count's rising edges).
    Concept,
    /// One of these words (or, where the kind allows, a number standing for one).
    Word(&'static [&'static str]),
    /// `true`, `false`, 1 or 0.
    Flag,
    /// A whole number in `lo..=hi`.
    Whole { lo: u32, hi: u32 },
    /// Any number of named phases, each a duration (`alternate(walk = 4 s, turn = 1 s)`).
    Phases,
}

/// The bound an argument's value must keep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    Any,
    /// Strictly above 0 (and finite).
    Positive,
}

/// One argument of a node's call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArgSpec {
    pub name: &'static str,
    pub ty: ArgType,
    /// The default when the argument is left out (`None`: required or no value).
    pub default: Option<Real>,
    pub bound: Bound,
    /// Whether it may be given by position (positional arguments come first, in order)
    /// instead of by name.
    pub positional: bool,
    /// Whether the call must give it.
    pub required: bool,
    pub doc: &'static str,
}

/// One input of a knowledge node, bound by the device of the concept written after `<-`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PortSpec {
    pub device: Device,
    /// Whether the node cannot work without it (others are needed only by some modes).
    pub required: bool,
    pub doc: &'static str,
}

/// One output of a node, reached as `node.name`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputSpec {
    pub name: &'static str,
    pub range: (Real, Real),
    pub unit: Unit,
    pub doc: &'static str,
}

/// How a node kind is written and what it offers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signature {
    pub kind: Kind,
    /// The declaration keyword (`timer x = ...`, `knowledge x = ...`).
    pub keyword: &'static str,
    /// The call name after `=`.
    pub call: &'static str,
    pub args: &'static [ArgSpec],
    /// Inputs bound by device (`<- a, b`); a node with ports may also send through a
    /// `broadcast` actuator (`-> radio`).
    pub ports: &'static [PortSpec],
    /// Outputs reached as `x.name`.
    pub outputs: &'static [OutputSpec],
    /// The node's own value: its range and unit.
    pub value: OutputSpec,
    pub doc: &'static str,
}

impl Signature {
    /// The argument named `name`.
    pub fn arg(&self, name: &str) -> Option<&'static ArgSpec> {
        self.args.iter().find(|a| a.name == name)
    }
    /// The argument names, for suggestions.
    pub fn arg_names(&self) -> impl Iterator<Item = &'static str> + Clone {
        self.args.iter().map(|a| a.name)
    }
    /// The default of argument `name` (a catalogue invariant: every defaulted argument
    /// named here exists).
    pub fn default(&self, name: &str) -> Real {
        self.arg(name).and_then(|a| a.default).unwrap_or(0.0)
    }
}

/// Default hop-count of a robot on the target (`landmarks(hops = N)`).
pub const LANDMARK_HOPS: u8 = 5;

const fn arg(name: &'static str, ty: ArgType, doc: &'static str) -> ArgSpec {
    ArgSpec {
        name,
        ty,
        default: None,
        bound: Bound::Any,
        positional: false,
        required: false,
        doc,
    }
}

const fn quantity(name: &'static str, unit: Unit, default: Real, doc: &'static str) -> ArgSpec {
    ArgSpec {
        name,
        ty: ArgType::Quantity {
            unit,
            concept: false,
        },
        default: Some(default),
        bound: Bound::Positive,
        positional: false,
        required: false,
        doc,
    }
}

const fn output(
    name: &'static str,
    range: (Real, Real),
    unit: Unit,
    doc: &'static str,
) -> OutputSpec {
    OutputSpec {
        name,
        range,
        unit,
        doc,
    }
}

const FLAG: (Real, Real) = (0.0, 1.0);
const COUNT: (Real, Real) = (0.0, Real::INFINITY);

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

/// Every signature, in the order of [`Kind`].
pub const SIGNATURES: [Signature; 6] = [
    Signature {
        kind: Kind::Timer,
        keyword: "timer",
        call: "alternate",
        args: &[ArgSpec {
            required: true,
            ..arg(
                "<phase>",
                ArgType::Phases,
                "named phases, each a positive duration in s (or a concept read in s)",
            )
        }],
        ports: &[],
        outputs: &[],
        value: output(
            "",
            COUNT,
            Unit::None,
            "index of the current phase; `x.phase` is 1 while in it",
        ),
        doc: "cycles through its phases",
    },
    Signature {
        kind: Kind::Random,
        keyword: "random",
        call: "uniform",
        args: &[
            ArgSpec {
                positional: true,
                required: true,
                ..arg(
                    "lo",
                    ArgType::Quantity {
                        unit: Unit::None,
                        concept: true,
                    },
                    "lower bound, in the node's unit",
                )
            },
            ArgSpec {
                positional: true,
                required: true,
                ..arg(
                    "hi",
                    ArgType::Quantity {
                        unit: Unit::None,
                        concept: true,
                    },
                    "upper bound, in the same unit",
                )
            },
        ],
        ports: &[],
        outputs: &[],
        value: output(
            "",
            (0.0, 1.0),
            Unit::None,
            "the last draw; range and unit from the bounds",
        ),
        doc: "a uniform draw in [lo, hi), every tick or `per every T`",
    },
    Signature {
        kind: Kind::Latch,
        keyword: "latch",
        call: "latch",
        args: &[
            ArgSpec {
                positional: true,
                required: true,
                ..arg("set", ArgType::Concept, "sets the latch while above 0.5")
            },
            arg(
                "reset",
                ArgType::Concept,
                "clears it while above 0.5 (set wins)",
            ),
        ],
        ports: &[],
        outputs: &[],
        value: output("", FLAG, Unit::None, "1 once set, until reset"),
        doc: "remembers that a condition held",
    },
    Signature {
        kind: Kind::Counter,
        keyword: "counter",
        call: "count",
        args: &[
            ArgSpec {
                positional: true,
                required: true,
                ..arg(
                    "input",
                    ArgType::Concept,
                    "counts its rising edges through 0.5",
                )
            },
            arg(
                "reset",
                ArgType::Concept,
                "sets the count to 0 while above 0.5 (wins over an edge)",
            ),
        ],
        ports: &[],
        outputs: &[],
        value: output("", COUNT, Unit::None, "the count"),
        doc: "counts rising edges",
    },
    Signature {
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
        doc: "the Room Confidence node: an HMM forward filter over the rooms",
    },
    Signature {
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
        doc: "the semantic landmark labelling node (study section 8, item 7)",
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signatures_are_in_kind_order_with_unique_names() {
        for (i, s) in SIGNATURES.iter().enumerate() {
            assert_eq!(s.kind as usize, i);
            assert_eq!(Kind::ALL[i].signature().call, s.call);
            // Arguments and outputs are separate namespaces (`near = 2 s` and `x.near`).
            for mut names in [
                s.arg_names().collect::<Vec<_>>(),
                s.outputs.iter().map(|o| o.name).collect(),
            ] {
                let n = names.len();
                names.sort_unstable();
                names.dedup();
                assert_eq!(names.len(), n, "`{}` repeats a name", s.call);
            }
        }
        for (i, o) in KnowledgeOutput::ALL.iter().enumerate() {
            assert_eq!(*o as usize, i);
        }
        for (i, o) in LandmarkOutput::ALL.iter().enumerate() {
            assert_eq!(*o as usize, i);
        }
        assert_eq!(Kind::Landmarks.signature().default("far"), 8.0);
    }
}
