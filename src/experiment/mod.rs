//! Experiments: RON specs, the batch runner, trial results and the measure table of their
//! `trials.csv` columns (`measure`).

pub mod csvio;
pub mod map;
pub mod measure;
pub mod overrides;
pub mod provenance;
pub mod results;
pub mod runner;
pub mod schema;
pub mod trace;
pub mod trial;
