//! Compiling: a checked model to a flat evaluation plan, and the plan evaluator.
