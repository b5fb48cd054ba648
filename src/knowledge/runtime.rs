//! What the plan evaluator asks of a knowledge kind's swarm runtime ([`SwarmRuntime`]), what
//! it binds every runtime to ([`KnowledgeBinding`]), and what a runtime hands back besides
//! its outputs: its part of the actuator frame ([`Sent`]) and the events it recorded
//! ([`NodeEvent`], `knowledge/events.rs`).
//!
//! NOTE: the evaluator (`compile/eval.rs`) keeps one runtime per knowledge node and one
//! [`SwarmRuntime::Outputs`] per node and robot, and dispatches over the runtimes of the list
//! ([`with_runtimes!`](super::with_runtimes)) with a closed `match` whose arms call these
//! methods on the concrete type, monomorphised and inlined: no vtable, and each runtime's
//! loop over the robots is its own code (the HMM's resolves its bindings once per node and
//! writes its outputs in place, [`SwarmRuntime::step_column`]).

use crate::knowledge::Hmm;
use crate::knowledge::events::NodeEvent;
use crate::math::Real;
use crate::nodes::slot::{Strided, SwarmSlot, Vals};
use crate::rng::Rng;
use crate::sim::Reads;
use crate::sim::frame::{Payload, SensorFrame};
use crate::sim::world_spec::BlobSpec;

/// How the caller binds the plan's knowledge nodes to a trial: the trial's model and the
/// emission column of every blob class of the world (HMM nodes), and the world's blob classes
/// (landmark nodes, and any runtime that reads the world).
///
/// NOTE: one binding serves every knowledge node of the plan (a graph has one Room
/// Confidence node in practice); each node still keeps its own per-robot state and its own
/// configuration, from its slot.
#[derive(Clone, Debug, Default)]
pub struct KnowledgeBinding {
    /// The trial's model; `None` gives robots without knowledge.
    pub hmm: Option<Hmm>,
    /// `obs_of_blob[blob.0]`: emission column of a blob class, `None` for blobs the model
    /// does not mention.
    pub obs_of_blob: Vec<Option<u16>>,
    /// The world's blob classes, in the order of their ids (empty: no world bound, so no
    /// blob is a landmark).
    pub blobs: Vec<BlobSpec>,
}

impl KnowledgeBinding {
    /// No model and no world: knowledge nodes report no estimate and no knowledge, and no
    /// blob is a landmark.
    pub fn none() -> KnowledgeBinding {
        KnowledgeBinding::default()
    }

    /// A model and its blob-to-observation map.
    pub fn new(hmm: Option<Hmm>, obs_of_blob: Vec<Option<u16>>) -> KnowledgeBinding {
        KnowledgeBinding {
            hmm,
            obs_of_blob,
            blobs: Vec::new(),
        }
    }

    /// The same binding with the world's blob classes (`WorldSpec::blobs`).
    pub fn with_world(mut self, blobs: &[BlobSpec]) -> KnowledgeBinding {
        self.blobs = blobs.to_vec();
        self
    }
}

/// What one knowledge node adds to the actuator frame for one robot and tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sent {
    /// The robot holds knowledge (`ActuatorFrame::knows`: any node's).
    pub knows: bool,
    /// Its estimated state (`ActuatorFrame::estimate`: the first node's that has one),
    /// `u16::MAX` for none.
    pub estimate: u16,
    /// The message it would send; it leaves through the node's radio when that is open.
    pub broadcast: Option<Payload>,
}

impl Sent {
    /// Nothing: no knowledge, no estimate, no message.
    pub const NONE: Sent = Sent {
        knows: false,
        estimate: u16::MAX,
        broadcast: None,
    };
}

/// A knowledge kind's swarm runtime: the live state of one knowledge node for every robot of
/// a trial, stepped once per robot per tick in robot order. The evaluator keeps one runtime
/// per node of the kind (in slot order) and one [`Outputs`](SwarmRuntime::Outputs) per node
/// and robot, which the graph reads as the node's value and its outputs (`x.NAME`).
/// Random draws come from `rng` only, in robot order, so that a trial is a pure function of
/// its seed; nothing may allocate per tick.
pub trait SwarmRuntime: Clone + std::fmt::Debug {
    /// The kind's slot in the plan (its nodes file's `KnowledgeNode::Slot`).
    type Slot: SwarmSlot;

    /// One robot's outputs for one tick, kept between ticks.
    type Outputs: Clone + std::fmt::Debug + PartialEq;

    /// The outputs before the first tick.
    const NONE: Self::Outputs;

    /// Whether the kind records events ([`SwarmRuntime::events`]): the trial loop reads
    /// them only from a plan with such a node.
    const RECORDS_EVENTS: bool = false;

    /// What its step reads of the sensor frame beyond the readings every controller gets
    /// (odometry, bearings): a trial run for its results computes only the parts some node
    /// of its plan reads, the others stay at their start values.
    const READS: Reads = Reads {
        odometry: false,
        bearings: false,
    };

    /// The runtime of a node of the kind (`slot`) for `robots` robots, bound to the trial.
    fn bind(slot: &Self::Slot, binding: &KnowledgeBinding, robots: usize) -> Self;

    /// One tick of robot `r`: its inputs from `frame` and, for inputs bound to concepts,
    /// from `vals` (the robot's node values); writes its outputs into `out`, what the last
    /// step of this robot wrote there ([`NONE`](SwarmRuntime::NONE) before its first).
    fn step<V: Vals + ?Sized>(
        &mut self,
        slot: &Self::Slot,
        frame: &SensorFrame,
        r: usize,
        vals: &V,
        rng: &mut Rng,
        out: &mut Self::Outputs,
    );

    /// Feedforward: one tick of every robot in robot order, reading the node-major `values`
    /// (`robots` values per node), writing each robot's outputs into `outs` and the node's
    /// value into `col`. Override it to resolve the slot's bindings once for the column;
    /// the operations per robot must stay those of [`step`](SwarmRuntime::step).
    #[inline(always)]
    fn step_column(
        &mut self,
        slot: &Self::Slot,
        frame: &SensorFrame,
        values: &[Real],
        outs: &mut [Self::Outputs],
        col: &mut [Real],
        rng: &mut Rng,
    ) {
        let robots = col.len();
        for (r, (o, v)) in col.iter_mut().zip(outs).enumerate() {
            self.step(slot, frame, r, &Strided { values, robots, r }, rng, v);
            *o = Self::value(v);
        }
    }

    /// The node's own value.
    fn value(out: &Self::Outputs) -> Real;

    /// The value of output `output` (its row of the signature's `outputs`).
    fn output(out: &Self::Outputs, output: u32) -> Real;

    /// Output `output` of every robot into `col`. Override it to match the output once per
    /// column; the values must stay those of [`output`](SwarmRuntime::output).
    #[inline(always)]
    fn output_column(outs: &[Self::Outputs], output: u32, col: &mut [Real]) {
        for (o, v) in col.iter_mut().zip(outs) {
            *o = Self::output(v, output);
        }
    }

    /// What the node adds to the actuator frame ([`Sent::NONE`]: nothing).
    fn sent(out: &Self::Outputs) -> Sent;

    /// Calls `f` with every event the node recorded during the last tick, in the order
    /// they happened (none unless [`RECORDS_EVENTS`](SwarmRuntime::RECORDS_EVENTS)).
    #[inline]
    fn events<'s>(&'s self, f: &mut impl FnMut(NodeEvent<'s>)) {
        let _ = f;
    }
}
