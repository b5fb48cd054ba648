//! The knowledge tests' constructors: the study's tables, a swarm, a sighting, a message.
//! Shared by `knowledge.rs` and the allocation test `tests/alloc/knowledge.rs`.

use fcmsim::check::model::{Exchange, GatewayRule};
use fcmsim::compile::builder::four_rooms_prior;
use fcmsim::knowledge::hmm::Hmm;
use fcmsim::knowledge::table::{Emission, KnowledgeSpec, Learning};
use fcmsim::knowledge::{KnowledgeConfig, SwarmKnowledge};
use fcmsim::rng::{Rng, derive};
use fcmsim::sim::frame::{Payload, Received, RobotId, Sighting};
use fcmsim::sim::world_spec::BlobId;
use nalgebra::DMatrix;

/// The study's experiment 1 knowledge: object i only in room i (0.7 there, 0.1 elsewhere),
/// A as in section 5 (rows R1..R4: [0.70, 0.15, 0.01, 0.15], [0.15, 0.70, 0.15, 0.01],
/// [0.01, 0.15, 0.70, 0.15], [0.15, 0.01, 0.15, 0.70]), initial R1, target R3.
pub fn one_to_one() -> KnowledgeSpec {
    four_rooms_prior()
}

/// Section 6's learning model: Target (0) / NonTarget (1), starting in NonTarget.
pub fn learning_spec(objects: usize) -> KnowledgeSpec {
    KnowledgeSpec {
        name: "learned".into(),
        states: vec!["Target".into(), "NonTarget".into()],
        observations: (1..=objects).map(|i| format!("O{i}")).collect(),
        transition: DMatrix::from_row_slice(2, 2, &[0.7, 0.3, 0.3, 0.7]),
        emission: Emission::Table(DMatrix::zeros(2, 0)),
        initial: vec![0.0, 1.0],
        target: 0,
        learning: Some(Learning {
            initial: 0.1,
            learned: 0.7,
        }),
    }
}

pub fn rng() -> Rng {
    derive(42, &[0, 0, 3])
}

pub fn hmm(spec: &KnowledgeSpec) -> Hmm {
    Hmm::from_spec(spec, spec.observations.len(), &mut rng())
}

pub fn swarm(
    spec: &KnowledgeSpec,
    exchange: Exchange,
    learn: bool,
    robots: usize,
) -> SwarmKnowledge {
    swarm_with_gateway(spec, exchange, learn, None, robots)
}

/// [`swarm`] with `hmm(gateway = ...)` written (`None`: the default).
pub fn swarm_with_gateway(
    spec: &KnowledgeSpec,
    exchange: Exchange,
    learn: bool,
    gateway: Option<GatewayRule>,
    robots: usize,
) -> SwarmKnowledge {
    let h = hmm(spec);
    let blobs = (0..h.observations()).map(|o| Some(o as u16)).collect();
    let config = KnowledgeConfig {
        learn,
        exchange,
        gateway,
    };
    SwarmKnowledge::new(config, Some(h), blobs, robots)
}

pub fn sight(blob: u16) -> Sighting {
    Sighting {
        blob: BlobId(blob),
        bearing: 0.0,
        distance: 0.3,
    }
}

pub fn msg(sender: u32, payload: Payload) -> Received {
    Received {
        sender: RobotId(sender),
        range: 0.2,
        bearing: 0.0,
        payload,
    }
}
