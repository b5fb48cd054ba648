//! fcmsim: a declarative language and interpreter for Fuzzy Cognitive Map behaviour graphs,
//! with a built-in 2D e-puck swarm simulator.
//!
//! (Architecture doc: bird's-eye view, code map, invariants — written as the modules land.)

pub mod diag;
pub mod math;
pub mod rng;

pub mod check;
pub mod cli;
pub mod compile;
pub mod experiment;
pub mod knowledge;
pub mod report;
pub mod sim;
pub mod stats;
pub mod syntax;
