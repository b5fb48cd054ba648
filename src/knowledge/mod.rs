//! Semantic knowledge: the swarm runtimes of the knowledge node kinds (the HMM forward
//! filter, learning and sharing; the landmark labelling) and what the evaluator asks of one.
//!
//! - [`table`]: knowledge tables as the checker produces them.
//! - [`hmm`]: the tables as the filter uses them, the normalised forward update, the
//!   estimate and tie rule (section 5 of the study).
//! - [`message`]: the byte formats of learned-object and room-estimate messages.
//! - [`runtime`]: [`SwarmRuntime`], what the plan evaluator asks of a knowledge kind's
//!   runtime, and [`KnowledgeBinding`], what it binds every runtime to.
//! - [`events`]: what the nodes record during a tick ([`NodeEvent`]) and its types.
//! - [`swarm`]: the `hmm` kind's runtime: every robot's belief, learning (section 6) and
//!   exchange (sections 6 and 7).
//! - [`landmarks`]: the `landmarks` kind's runtime: semantic landmark labelling (section 8,
//!   item 7).

pub mod events;
pub mod hmm;
pub mod message;
pub mod runtime;
pub mod table;

/// The list of knowledge runtimes, one line each: `Variant => file: Runtime`, the knowledge
/// kind of `crate::nodes::with_node_kinds!` it runs (its `SlotKind` variant), the file of
/// this folder that holds it (declared here as a module) and the type implementing
/// [`SwarmRuntime`] for the kind's slot. Calls `$callback!` with the list, so that every
/// buffer and dispatch over the runtimes is made from this one: the modules here, and in
/// `compile/eval.rs` the per-robot outputs (`RuntimeOutputs`, in `SwarmState`), the runtimes
/// (`Runtimes`, in `PlanController`, read through `PlanController::runtimes`), and the
/// evaluator's arms (a node's step and value, its outputs, its part of the actuator frame,
/// its events). Attributes before a line apply to everything made of it (`#[cfg(...)]`);
/// attributes before its file name apply to its module only (`#[path = "..."]`).
macro_rules! with_runtimes {
    ($callback:ident) => {
        $callback! {
            Hmm => swarm: SwarmKnowledge,
            Landmarks => landmarks: SwarmLandmarks,
            // The proof of CONTRIBUTING.md's recipe (`tests/it/extension.rs`).
            #[cfg(feature = "extension-proof")]
            Tally => #[path = "../../tests/fixtures/extension/tally_runtime.rs"] tally: SwarmTally,
        }
    };
}
pub(crate) use with_runtimes;

/// Declares the runtimes' modules from [`with_runtimes!`].
macro_rules! runtime_modules {
    ($(
        $(#[$meta:meta])*
        $kind:ident => $(#[$fmeta:meta])* $file:ident: $rt:ident,
    )*) => {
        $($(#[$meta])* $(#[$fmeta])* pub mod $file;)*
    };
}

with_runtimes!(runtime_modules);

pub use events::NodeEvent;
pub use hmm::Hmm;
pub use runtime::{KnowledgeBinding, Sent, SwarmRuntime};
pub use swarm::{KnowledgeConfig, KnowledgeInputs, KnowledgeOutputs, SwarmKnowledge};
