//! The boundary between the plan evaluator and the knowledge (HMM) module: one slot per
//! knowledge node, stepped once per robot per tick.

use crate::compile::plan::Plan;
use crate::math::Real;
use crate::rng::Rng;
use crate::sim::frame::{Payload, Received, Sighting};

/// What a knowledge node reads this tick.
#[derive(Clone, Copy, Debug)]
pub struct KnowledgeInputs<'a> {
    pub sightings: &'a [Sighting],
    pub inbox: &'a [Received],
    pub on_target: bool,
    pub on_gateway: bool,
}

/// What a knowledge node reports this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnowledgeValues {
    pub in_target: bool,
    pub confidence: Real,
    /// Index of the estimated state, `u16::MAX` when none.
    pub state: u16,
    pub knows: bool,
    pub broadcast: Option<Payload>,
}

impl Default for KnowledgeValues {
    fn default() -> KnowledgeValues {
        KnowledgeValues {
            in_target: false,
            confidence: 0.0,
            state: u16::MAX,
            knows: false,
            broadcast: None,
        }
    }
}

/// How the caller binds the plan's knowledge nodes.
#[derive(Clone, Debug, Default)]
pub struct KnowledgeBinding {}

impl KnowledgeBinding {
    /// No knowledge bound: knowledge nodes report no estimate.
    pub fn none() -> KnowledgeBinding {
        KnowledgeBinding {}
    }
}

/// The live knowledge of every knowledge node for the swarm.
#[derive(Debug)]
pub struct KnowledgeRuntime {
    nodes: usize,
}

impl KnowledgeRuntime {
    pub fn new(plan: &Plan, _binding: KnowledgeBinding, _robots: usize) -> KnowledgeRuntime {
        KnowledgeRuntime {
            nodes: plan.knowledge.len(),
        }
    }

    /// Steps knowledge node `slot` for `robot`.
    pub fn step(
        &mut self,
        slot: usize,
        _robot: usize,
        _inputs: &KnowledgeInputs<'_>,
        _rng: &mut Rng,
    ) -> KnowledgeValues {
        debug_assert!(slot < self.nodes);
        KnowledgeValues::default()
    }
}
