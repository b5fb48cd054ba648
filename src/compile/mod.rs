//! Compiling: a checked model to a flat evaluation plan, and the plan evaluator.

pub mod builder;
pub mod display;
pub mod dot;
pub mod eval;
pub mod hmm_slot;
pub mod plan;

pub use eval::{PlanController, SwarmState};
pub use plan::{CompileError, Plan, compile};
