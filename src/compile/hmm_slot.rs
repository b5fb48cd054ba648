//! The boundary between the plan evaluator and the knowledge module: one
//! [`SwarmKnowledge`] per knowledge node, stepped once per robot per tick.

use crate::compile::plan::Plan;
use crate::knowledge::{Hmm, KnowledgeConfig, KnowledgeOutputs, SwarmKnowledge};
use crate::rng::Rng;

pub use crate::knowledge::KnowledgeInputs;

/// What a knowledge node reports for one robot and tick (the knowledge module's outputs).
pub type KnowledgeValues = KnowledgeOutputs;

/// How the caller binds the plan's knowledge nodes: the trial's model and the emission
/// column of every blob class of the world.
///
/// NOTE: one binding serves every knowledge node of the plan (a graph has one Room
/// Confidence node in practice); each node still keeps its own per-robot state and its own
/// `learn`/`exchange` configuration.
#[derive(Clone, Debug, Default)]
pub struct KnowledgeBinding {
    /// The trial's model; `None` gives robots without knowledge.
    pub hmm: Option<Hmm>,
    /// `obs_of_blob[blob.0]`: emission column of a blob class, `None` for blobs the model
    /// does not mention.
    pub obs_of_blob: Vec<Option<u16>>,
}

impl KnowledgeBinding {
    /// No model: knowledge nodes report no estimate and no knowledge.
    pub fn none() -> KnowledgeBinding {
        KnowledgeBinding::default()
    }

    /// A model and its blob-to-observation map.
    pub fn new(hmm: Option<Hmm>, obs_of_blob: Vec<Option<u16>>) -> KnowledgeBinding {
        KnowledgeBinding { hmm, obs_of_blob }
    }
}

/// The live knowledge of every knowledge node for the swarm.
#[derive(Clone, Debug)]
pub struct KnowledgeRuntime {
    nodes: Vec<SwarmKnowledge>,
}

impl KnowledgeRuntime {
    /// One [`SwarmKnowledge`] per knowledge slot of `plan`, in slot order.
    pub fn new(plan: &Plan, binding: KnowledgeBinding, robots: usize) -> KnowledgeRuntime {
        let nodes = plan
            .knowledge()
            .map(|(_, k)| {
                SwarmKnowledge::new(
                    KnowledgeConfig {
                        learn: k.learn,
                        exchange: k.exchange,
                        gateway: k.gateway,
                    },
                    binding.hmm.clone(),
                    binding.obs_of_blob.clone(),
                    robots,
                )
            })
            .collect();
        KnowledgeRuntime { nodes }
    }

    /// Steps knowledge node `slot` for `robot`.
    #[inline]
    pub fn step(
        &mut self,
        slot: usize,
        robot: usize,
        inputs: &KnowledgeInputs<'_>,
        rng: &mut Rng,
    ) -> KnowledgeValues {
        match self.nodes.get_mut(slot) {
            Some(k) => k.step(robot, inputs, rng),
            None => KnowledgeOutputs::NONE,
        }
    }

    /// [`KnowledgeRuntime::step`], writing the outputs into `out`.
    #[inline]
    pub fn step_into(
        &mut self,
        slot: usize,
        robot: usize,
        inputs: &KnowledgeInputs<'_>,
        rng: &mut Rng,
        out: &mut KnowledgeValues,
    ) {
        match self.nodes.get_mut(slot) {
            Some(k) => k.step_into(robot, inputs, rng, out),
            None => *out = KnowledgeOutputs::NONE,
        }
    }

    /// The knowledge of slot `slot`, for inspection (beliefs, learned objects).
    pub fn node(&self, slot: usize) -> Option<&SwarmKnowledge> {
        self.nodes.get(slot)
    }

    /// The knowledge of slot `slot`, mutable (see [`SwarmKnowledge::set_belief`]).
    pub fn node_mut(&mut self, slot: usize) -> Option<&mut SwarmKnowledge> {
        self.nodes.get_mut(slot)
    }
}
