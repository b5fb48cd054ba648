//! The boundary between the plan evaluator and the landmark method: one [`SwarmLandmarks`]
//! per `landmarks(...)` node, stepped once per robot per tick.

use crate::compile::plan::Plan;
use crate::knowledge::landmarks::{LandmarkInputs, LandmarkOutputs, Meeting, SwarmLandmarks};
use crate::rng::Rng;
use crate::sim::world_spec::BlobSpec;

/// Landmark index of every blob class: the world's `landmark` blobs numbered in order
/// (`L1` is 0), `None` for objects.
pub fn landmark_of_blob(blobs: &[BlobSpec]) -> Vec<Option<u16>> {
    let mut next = 0u16;
    blobs
        .iter()
        .map(|b| {
            b.landmark.then(|| {
                next = next.saturating_add(1);
                next - 1
            })
        })
        .collect()
}

/// The live state of every landmark node for the swarm.
#[derive(Clone, Debug)]
pub struct LandmarkRuntime {
    nodes: Vec<SwarmLandmarks>,
}

impl LandmarkRuntime {
    /// One [`SwarmLandmarks`] per landmark slot of `plan`, in slot order, all reading blob
    /// classes through `landmark_of_blob` (see [`landmark_of_blob`]).
    pub fn new(plan: &Plan, landmark_of_blob: &[Option<u16>], robots: usize) -> LandmarkRuntime {
        let nodes = plan
            .landmarks()
            .map(|(_, m)| SwarmLandmarks::new(m.config, landmark_of_blob.to_vec(), robots))
            .collect();
        LandmarkRuntime { nodes }
    }

    /// Steps landmark node `slot` for `robot`.
    #[inline]
    pub fn step(
        &mut self,
        slot: usize,
        robot: usize,
        inputs: &LandmarkInputs<'_>,
        rng: &mut Rng,
    ) -> LandmarkOutputs {
        match self.nodes.get_mut(slot) {
            Some(k) => k.step(robot, inputs, rng),
            None => LandmarkOutputs::NONE,
        }
    }

    /// The NEAR/FAR meetings of the last tick, every landmark node's in slot order.
    pub fn meetings(&self) -> impl Iterator<Item = &Meeting> {
        self.nodes.iter().flat_map(|n| n.meetings())
    }

    /// The state of slot `slot`, for inspection (labels, descriptions).
    pub fn node(&self, slot: usize) -> Option<&SwarmLandmarks> {
        self.nodes.get(slot)
    }
}
