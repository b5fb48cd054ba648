//! Checking: name resolution, units, lints; never fails, collects every diagnostic.

pub mod knowledge;
pub mod lints;
pub mod model;
pub mod resolve;
pub mod scope;
pub mod session;
pub mod suggest;
pub mod units;
pub mod world;

pub use lints::{LintDoc, lint_docs};
