//! Why a model cannot be compiled: below the plan, the gate program and the evaluation
//! order, which all report it.

/// Why a model cannot be compiled. Every variant a source file can reach is caught by a lint
/// first (the cycle lint reads the compiler's own dependency graph,
/// [`GraphModel::dependencies`](crate::check::model::GraphModel::dependencies)); `BadId` and `TooLarge` only hand-built models reach
/// (`tests/it/plan_compile_errors.rs` shows both halves). The compiler still never panics on
/// a model it is handed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CompileError {
    #[error("feedforward cycle without a delayed edge: {}", .concepts.join(" -> "))]
    FeedForwardCycle {
        /// The concepts on the cycle, in edge order, the first repeated at the end.
        /// `<select>` stands for a selection condition feeding the actuators it gates.
        concepts: Vec<String>,
    },
    #[error("{what} refers to {id}, but the model has only {len}")]
    BadId { what: String, id: u32, len: usize },
    #[error("concept `{concept}` binds {device}, which does not exist")]
    BadDevice { concept: String, device: String },
    #[error("actuators `{first}` and `{second}` both bind {device}")]
    DuplicateActuator {
        first: String,
        second: String,
        device: String,
    },
    #[error("edge `{from}` -> `{to}` writes into a concept whose value is not computed from edges")]
    EdgeIntoSource { from: String, to: String },
    #[error("timer `{timer}` has no phase")]
    EmptyTimer { timer: String },
    #[error("`{concept}` is not a {expected}")]
    WrongKind { concept: String, expected: String },
    #[error("the model is too large: {what}")]
    TooLarge { what: String },
}
