//! Semantic knowledge: the HMM forward filter, learning and sharing.
//!
//! - [`table`]: knowledge tables as the checker produces them.
//! - [`hmm`]: the tables as the filter uses them, the normalised forward update, the
//!   estimate and tie rule (section 5 of the study).
//! - [`message`]: the byte formats of learned-object and room-estimate messages.
//! - [`landmarks`]: semantic landmark labelling (section 8, item 7).
//! - [`swarm`]: every robot's belief, learning (section 6) and exchange (sections 6 and 7).

pub mod hmm;
pub mod landmarks;
pub mod message;
pub mod swarm;
pub mod table;

pub use hmm::Hmm;
pub use swarm::{KnowledgeConfig, KnowledgeInputs, KnowledgeOutputs, SwarmKnowledge};
