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

// NOTE: portable determinism. Results must be bit-identical on every platform that runs Rust,
// and the platform's C maths library (glibc, musl, macOS, MSVC) rounds `sin`, `cos`, `atan2`,
// `exp` and `tanh` differently in the last bit. Every transcendental function that reaches a
// result goes through these wrappers over the pure-Rust `libm` crate (as rapier's
// `enhanced-determinism` feature does). `sqrt` and the four operations are exact in IEEE 754
// and need no wrapper; `powi` and `mul_add` are avoided (their rounding is not specified).

/// `(sin x, cos x)`, portable.
#[inline]
pub fn sin_cos(x: Real) -> (Real, Real) {
    libm::sincosf(x)
}

/// `sin x`, portable.
#[inline]
pub fn sin(x: Real) -> Real {
    libm::sinf(x)
}

/// `cos x`, portable.
#[inline]
pub fn cos(x: Real) -> Real {
    libm::cosf(x)
}

/// `atan2(y, x)`, portable.
#[inline]
pub fn atan2(y: Real, x: Real) -> Real {
    libm::atan2f(y, x)
}

/// `e^x`, portable.
#[inline]
pub fn exp(x: Real) -> Real {
    libm::expf(x)
}

/// `tanh x`, portable.
#[inline]
pub fn tanh(x: Real) -> Real {
    libm::tanhf(x)
}
