//! Compiling: a checked model to a flat evaluation plan, and the plan evaluator.
//!
//! - [`plan`]: [`compile`] lowers a [`crate::check::model::GraphModel`] to a [`Plan`]: nodes
//!   in evaluation order (topological for feedforward; a cycle without a delayed edge is a
//!   [`CompileError::FeedForwardCycle`]), incoming edges in CSR form, one table of stateful
//!   slots in evaluation order ([`plan::Slot`], matched by [`plan::SlotKind`]), and the
//!   selection semantics flattened to a gate program (tabulated over its conditions when
//!   there are at most ten).
//! - [`eval`]: [`PlanController`], the [`crate::sim::frame::Controller`] that evaluates a plan
//!   for a whole swarm from one buffer ([`SwarmState`]).
//! - [`display`] and [`dot`]: `fcmsim plan` text and Graphviz output.
//! - [`builder`]: building models by hand (tests, benchmarks).
//!
//! Choices the language reference leaves open, made here:
//! - An entry *drives* an actuator when some instance named in its expression owns an edge
//!   into that actuator; this is static, so an entry whose nested select currently enables
//!   nothing for an actuator still takes it. Enabling an instance enables its own edges
//!   only: instances used inside a template drive through the template's selects, which the
//!   checker appends to the instance's expression (`x + select {...}`).
//! - `ActuatorFrame::behaviour` is the index (into [`Plan::behaviours`]) of the top-level
//!   select entry that won the left wheel, else the one that won the right wheel, else
//!   `u16::MAX`. With several top-level selects, entries are numbered across them in order.
//! - Values of stateful concepts are defined by their kind, not clamped or activated: timer
//!   = index of the current phase, phase = 0/1, random = the draw, latch = 0/1, counter = the
//!   count, knowledge node = its confidence. Streams read as the number of items this tick.
//! - Timers: phase durations are rounded to whole ticks, at least one tick.
//! - Counters: a reset wins over a rising edge on the same tick (the edge is consumed).
//! - Knowledge: `on_target`/`on_gateway` not bound to a concept fall back to the raw
//!   sensors; without a `messages` input the node gets an empty inbox. Its payload leaves
//!   through its `radio` broadcast actuator: always, when that actuator has no incoming edge,
//!   else on ticks its value is above 0.5. `knows` is any knowledge node's; `estimate` is the
//!   first node's state.
//! - Landmark nodes (`landmarks(...)`): a bound `on_target` reads its concept, an unbound one
//!   the raw sensor; the turn input reads its concept (never, when unbound); odometry and
//!   sightings come from the frame. The payload leaves through the node's radio under the
//!   same rule as a knowledge node's (a knowledge node's payload goes first); `knows` is
//!   any knowledge or landmark node's. Blobs are landmarks only when the
//!   controller's [`KnowledgeBinding`] holds the world's blobs
//!   ([`KnowledgeBinding::with_world`]; the experiment runner binds the world's).
//! - Iterative rules run at least one round per tick even with `iterations = 0`.

pub mod builder;
pub mod display;
pub mod dot;
pub mod error;
pub mod eval;
pub mod gate;
pub mod ids;
pub mod order;
pub mod plan;

/// How the caller binds the plan's knowledge nodes to a trial (the knowledge module's).
pub use crate::knowledge::KnowledgeBinding;
pub use eval::{PlanController, SwarmState};
pub use plan::{CompileError, Plan, compile};
