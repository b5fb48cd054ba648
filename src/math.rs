//! Scalar and vector types shared by the simulator and the compiled plan.
//!
//! NOTE: the simulator works in `f32` because parry2d 0.31 works on glam `f32` types.
//! nalgebra is used for matrices (HMM tables); this module is the one place where
//! geometry types are named, so a switch of precision happens here.

/// The scalar type of geometry, sensor readings and concept values.
pub type Real = f32;

/// A 2D vector (metres, unless stated otherwise), parry2d's glam type.
pub use parry2d::math::Vec2;

/// Simulation ticks per second, as in the reference study (ARGoS default).
pub const TICKS_PER_SECOND: u32 = 10;

/// Duration of one tick in seconds.
pub const TICK_SECONDS: Real = 1.0 / TICKS_PER_SECOND as Real;
