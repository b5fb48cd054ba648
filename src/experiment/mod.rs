//! Experiments: RON specs, the batch runner and trial results.

pub mod csvio;
pub mod provenance;
pub mod results;
pub mod runner;
pub mod spec;
pub mod trace;
pub mod trial;
