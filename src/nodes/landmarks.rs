//! `knowledge NAME = landmarks(...) <- INPUT, ... [-> RADIO]`: the semantic landmark
//! labelling node. Its signature row, its outputs (`NAME.step`, ...) and its configuration
//! words; its swarm runtime is `crate::knowledge::landmarks`.

use super::{ArgSpec, Kind, ArgType, COUNT, Device, FLAG, OutputSpec, PortSpec, Signature, Unit, arg, output, quantity};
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
