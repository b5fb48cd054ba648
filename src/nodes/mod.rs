//! The node catalogue: the language's vocabulary in one place. Every device a concept can
//! bind ([`device`]) and every node kind with a state or a computation of its own
//! ([`Kind`]: `timer`, `random`, `latch`, `counter`, `hmm`, `landmarks`), each with its
//! signature (call names, arguments with units, defaults and bounds, ports bound by device,
//! outputs with ranges), its configuration types and its per-robot state and step
//! ([`state`]; the knowledge nodes' swarm runtimes live in [`crate::knowledge`]).
//!
//! NOTE: the catalogue imports nothing of `check` or `compile`: it sits between `check`
//! (which resolves calls against [`Signature`]s and device names against
//! [`device::DEVICES`]) and `knowledge`/`sim`, so no import runs back up. The few model and
//! plan types a small kind's concept and evaluation name (the concept and node ids, the
//! operands) live here, in [`slot`], and `check::model` and `compile` re-export them: so a
//! small kind's file holds its concept in the model, its binding from its arguments, its
//! slot, its per-robot state and its step, and every closed `match` over the kinds is
//! generated from [`with_node_kinds!`]. Nothing in the tick goes through a vtable.

pub mod device;
pub mod slot;

/// The list of node kinds, one line each: the small kinds (`Variant => file: Node`, the
/// file's module and the type of its concept in the checked model, which implements
/// [`slot::SmallNode`]; its slot type, `SmallNode::Slot`, implements [`slot::SmallSlot`]),
/// then the knowledge kinds (`Variant => file: Node`, the type implementing
/// [`slot::KnowledgeNode`], whose slot implements [`slot::SwarmSlot`]; their swarm runtimes
/// live in `crate::knowledge`, one line each in its own list, `with_runtimes!`). Calls `$callback!` with the list, so that every table and
/// dispatch over the kinds is made from this one: [`Kind`], [`Kind::ALL`], [`SIGNATURES`],
/// [`SmallConcept`] and [`KnowledgeConcept`] here, the model's `ConceptKind::Small` and
/// `ConceptKind::Knowledge` (`check/model.rs`), the plan's `SlotKind` and the lowering to it
/// (`compile/plan.rs`), and the evaluator's state buffers and its `match` over the small
/// kinds (`compile/eval.rs`). Attributes before a small kind's line apply to everything made
/// of it (`#[cfg(...)]`); attributes before its file name apply to its module only
/// (`#[path = "..."]`).
macro_rules! with_node_kinds {
    ($callback:ident) => {
        $callback! {
            small: [
                Timer => timer: TimerNode,
                Random => random: RandomNode,
                Latch => latch: LatchNode,
                Counter => counter: CounterNode,
                // The proof of CONTRIBUTING.md's recipe (`tests/it/extension.rs`).
                #[cfg(feature = "extension-proof")]
                Band => #[path = "../../tests/fixtures/extension/band.rs"] band: BandNode,
            ],
            knowledge: [
                Hmm => hmm: HmmNode,
                Landmarks => landmarks: LandmarkNode,
                // The proof of CONTRIBUTING.md's recipe (`tests/it/extension.rs`).
                #[cfg(feature = "extension-proof")]
                Tally => #[path = "../../tests/fixtures/extension/tally.rs"] tally: TallyNode,
            ],
        }
    };
}
pub(crate) use with_node_kinds;

/// Declares the node kinds from [`with_node_kinds!`]: each file's module (its `SIGNATURE`
/// row, configuration, per-robot state and step), the [`Kind`] variant, [`Kind::ALL`],
/// [`SIGNATURES`], [`SmallConcept`] and [`KnowledgeConcept`], all in the list's order.
macro_rules! node_kinds {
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
        $($(#[$meta])* $(#[$fmeta])* pub mod $file;)*
        $($(#[$kmeta])* $(#[$kfmeta])* pub mod $kfile;)*

        /// Every node kind of the catalogue.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Kind {
            $($(#[$meta])* $kind,)*
            $($(#[$kmeta])* $kkind,)*
        }

        impl Kind {
            /// Every kind, in the order of [`SIGNATURES`].
            pub const ALL: [Kind; [$($(#[$meta])* Kind::$kind,)* $($(#[$kmeta])* Kind::$kkind,)*].len()] =
                [$($(#[$meta])* Kind::$kind,)* $($(#[$kmeta])* Kind::$kkind,)*];
        }

        /// Every signature, in the order of [`Kind`] (each kind's file holds its row).
        pub const SIGNATURES: [Signature; Kind::ALL.len()] =
            [$($(#[$meta])* $file::SIGNATURE,)* $($(#[$kmeta])* $kfile::SIGNATURE,)*];

        /// A small kind's concept in the checked model (the model's `ConceptKind::Small`):
        /// one variant per small kind, holding the type its file defines.
        #[derive(Clone, Debug, PartialEq)]
        pub enum SmallConcept {
            $($(#[$meta])* $kind($file::$node),)*
        }

        impl SmallConcept {
            /// The catalogue kind.
            pub fn kind(&self) -> Kind {
                match self {
                    $($(#[$meta])* SmallConcept::$kind(_) => Kind::$kind,)*
                }
            }

            /// The placeholder a small kind's concept is declared with before its
            /// arguments are bound ([`slot::SmallNode`]'s `Default`); `None` for a
            /// knowledge kind.
            pub fn placeholder(kind: Kind) -> Option<SmallConcept> {
                match kind {
                    $($(#[$meta])* Kind::$kind => Some(SmallConcept::$kind(Default::default())),)*
                    _ => None,
                }
            }

            /// A small kind's concept from its bound arguments ([`slot::SmallNode::bind`]);
            /// `None` after a diagnostic, and for a knowledge kind.
            pub fn bind(kind: Kind, args: &mut dyn slot::NodeArgs) -> Option<SmallConcept> {
                match kind {
                    $($(#[$meta])* Kind::$kind => {
                        <$file::$node as slot::SmallNode>::bind(args).map(SmallConcept::$kind)
                    })*
                    _ => None,
                }
            }

            /// Appends the concepts it reads besides its edges to `out`.
            pub fn inputs(&self, out: &mut Vec<slot::ConceptId>) {
                match self {
                    $($(#[$meta])* SmallConcept::$kind(n) => slot::SmallNode::inputs(n, out),)*
                }
            }

            /// How many outputs `x.NAME` it has.
            pub fn outputs(&self) -> usize {
                match self {
                    $($(#[$meta])* SmallConcept::$kind(n) => slot::SmallNode::outputs(n),)*
                }
            }

            /// Where its value comes from, in one line.
            pub fn describe(&self) -> String {
                match self {
                    $($(#[$meta])* SmallConcept::$kind(n) => slot::SmallNode::describe(n),)*
                }
            }
        }

        /// A knowledge kind's concept in the checked model (the model's
        /// `ConceptKind::Knowledge`): one variant per knowledge kind, holding the type its
        /// file defines.
        #[derive(Clone, Debug, PartialEq)]
        pub enum KnowledgeConcept {
            $($(#[$kmeta])* $kkind($kfile::$knode),)*
        }

        impl KnowledgeConcept {
            /// The catalogue kind.
            pub fn kind(&self) -> Kind {
                match self {
                    $($(#[$kmeta])* KnowledgeConcept::$kkind(_) => Kind::$kkind,)*
                }
            }

            /// The placeholder a knowledge kind's concept is declared with before its
            /// arguments are bound ([`slot::KnowledgeNode`]'s `Default`); `None` for a small
            /// kind.
            pub fn placeholder(kind: Kind) -> Option<KnowledgeConcept> {
                match kind {
                    $($(#[$kmeta])* Kind::$kkind => Some(KnowledgeConcept::$kkind(Default::default())),)*
                    _ => None,
                }
            }

            /// A knowledge kind's concept from its bound arguments and ports
            /// ([`slot::KnowledgeNode::bind`]); `None` after a diagnostic, and for a small
            /// kind.
            pub fn bind(kind: Kind, args: &mut dyn slot::NodeArgs) -> Option<KnowledgeConcept> {
                match kind {
                    $($(#[$kmeta])* Kind::$kkind => {
                        <$kfile::$knode as slot::KnowledgeNode>::bind(args).map(KnowledgeConcept::$kkind)
                    })*
                    _ => None,
                }
            }

            /// Appends the concepts it reads besides its edges to `out`.
            pub fn inputs(&self, out: &mut Vec<slot::ConceptId>) {
                match self {
                    $($(#[$kmeta])* KnowledgeConcept::$kkind(n) => slot::KnowledgeNode::inputs(n, out),)*
                }
            }

            /// The broadcast actuator it sends through, if any.
            pub fn radio(&self) -> Option<slot::ConceptId> {
                match self {
                    $($(#[$kmeta])* KnowledgeConcept::$kkind(n) => slot::KnowledgeNode::radio(n),)*
                }
            }

            /// Where its value comes from, in one line.
            pub fn describe(&self) -> String {
                match self {
                    $($(#[$kmeta])* KnowledgeConcept::$kkind(n) => slot::KnowledgeNode::describe(n),)*
                }
            }
        }
    };
}

with_node_kinds!(node_kinds);

pub use hmm::{Exchange, GatewayRule, HMM_OUTPUTS, HmmNode, KnowledgeOutput};
pub use landmarks::{
    Dominate, LANDMARK_HOPS, LANDMARK_OUTPUTS, LandmarkConfig, LandmarkNode, LandmarkOutput, Review,
};

pub use device::{Binding, Device, DeviceSpec, SensorDevice, Side, StreamDevice};

use crate::math::Real;

/// The unit of an argument, output or device (the simulator's device files name theirs).
pub use crate::sim::devices::Unit;

impl Kind {
    /// The kind's signature.
    pub fn signature(self) -> &'static Signature {
        &SIGNATURES[self as usize]
    }
}

/// The kind a node statement `KEYWORD x = CALL(...)` names: the signature with this keyword
/// and call name, else the keyword's first signature (its binder then reports the call
/// name); `None` when no signature has the keyword.
pub fn lookup(keyword: &str, call: &str) -> Option<Kind> {
    let mut with_keyword = SIGNATURES.iter().filter(|s| s.keyword == keyword);
    let first = with_keyword.clone().next()?;
    Some(with_keyword.find(|s| s.call == call).unwrap_or(first).kind)
}

/// The node keywords, each once, in signature order (what a graph statement may start with
/// besides the statements of its own: `timer`, `random`, `latch`, `counter`, `knowledge`).
pub fn keywords() -> impl Iterator<Item = &'static str> + Clone {
    SIGNATURES
        .iter()
        .enumerate()
        .filter(|(i, s)| SIGNATURES[..*i].iter().all(|t| t.keyword != s.keyword))
        .map(|(_, s)| s.keyword)
}

/// What an argument accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgType {
    /// A quantity in `unit`.
    Quantity { unit: Unit },
    /// A number or a readable concept, in the node's own unit: the node's value takes the
    /// unit its operand arguments share (`random`'s bounds), and with fixed numbers for all
    /// of them, the range they span.
    Operand,
    /// A concept, read each tick (a flag above 0.5, or a count's rising edges).
    Concept,
    /// One of these words (or, where the kind allows, a number standing for one).
    Word(&'static [&'static str]),
    /// `true`, `false`, 1 or 0.
    Flag,
    /// A whole number in `lo..=hi`.
    Whole { lo: u32, hi: u32 },
    /// Any number of named phases, each a duration (`alternate(walk = 4 s, turn = 1 s)`).
    /// The node's value is then the index of its current phase, in `0..phases`, and each
    /// phase `NAME` is an output `x.NAME`, 1 while in it.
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
    /// Whether the statement takes a draw period (`per tick`, `per 2 s`).
    pub resample: bool,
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
        ty: ArgType::Quantity { unit },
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
