//! fcmsim's simulator floor, a crate of its own so that its promises are the compiler's: the
//! 2D e-puck swarm simulator ([`sim`]: the world, kinematics, sensors, collisions, metrics,
//! spatial index), the scalar and vector types and portable maths ([`math`]), and the named
//! seedable random streams ([`rng`]). It has no IO and no serde and knows nothing of the
//! language: its dependencies (`Cargo.toml`) are geometry, random numbers and `libm`, and
//! nothing of `fcmsim` above it. The `fcmsim` crate re-exports the three modules as
//! `fcmsim::{sim, math, rng}`, so the rest of the code names them as before.

pub mod math;
pub mod rng;
pub mod sim;
