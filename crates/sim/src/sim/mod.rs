//! The built-in 2D e-puck swarm simulator: world, robots, sensors, collisions. No IO.
//!
//! Entry points: [`World::build`] turns a [`world_spec::WorldSpec`] and the trial's world stream
//! into a placed world; [`Sim::new`] starts a trial; [`Sim::step`] / [`Sim::run`] drive any
//! [`frame::Controller`]; [`RobotMetrics`] and [`TrialOutcome`] hold the measures.

pub mod bench;
pub mod built_in;
pub mod controllers;
pub mod devices;
pub mod engine;
pub mod frame;
pub mod grid;
pub mod metrics;
pub mod motion;
pub mod params;
pub mod readings;
pub mod testing;
pub mod walker;
pub mod world;
pub mod world_spec;

pub use engine::{Reads, Sim, StopRule, TraceRow, TrialOutcome};
pub use metrics::RobotMetrics;
pub use params::SimParams;
pub use world::{PlacementError, Pose, World};
