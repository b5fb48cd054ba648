//! The built-in 2D e-puck swarm simulator: world, robots, sensors, collisions. No IO.

pub mod frame;
pub mod spec;
