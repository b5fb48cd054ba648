//! `random NAME = uniform(lo, hi) [per tick | per D]`: a uniform draw. Its signature row and
//! its per-robot state and step.

use rand::RngExt;

use super::{ArgSpec, Kind, ArgType, Signature, Unit, arg, output};
use crate::math::Real;
use crate::rng::Rng;

/// The signature row.
pub const SIGNATURE: Signature = Signature {
    kind: Kind::Random,
    keyword: "random",
    call: "uniform",
    args: &[
        ArgSpec {
            positional: true,
            required: true,
            ..arg(
                "lo",
                ArgType::Quantity {
                    unit: Unit::None,
                    concept: true,
                },
                "lower bound, in the node's unit",
            )
        },
        ArgSpec {
            positional: true,
            required: true,
            ..arg(
                "hi",
                ArgType::Quantity {
                    unit: Unit::None,
                    concept: true,
                },
                "upper bound, in the same unit",
            )
        },
    ],
    ports: &[],
    outputs: &[],
    value: output(
        "",
        (0.0, 1.0),
        Unit::None,
        "the last draw; range and unit from the bounds",
    ),
    resample: true,
    doc: "a uniform draw in [lo, hi), every tick or `per every T`",
};

/// Per-robot state of a random concept.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RandomState {
    pub value: Real,
    /// Ticks until the next draw; 0 draws on the next update.
    pub remaining: u32,
}

impl RandomState {
    /// One tick: draws from `rng` in `bounds()` (read only when drawing) every `period`
    /// ticks (at least 1).
    #[inline(always)]
    pub fn step(&mut self, period: u32, bounds: impl FnOnce() -> (Real, Real), rng: &mut Rng) {
        if self.remaining == 0 {
            let (lo, hi) = bounds();
            let u: Real = rng.random();
            self.value = lo + (hi - lo) * u;
            self.remaining = period;
        }
        self.remaining -= 1;
    }
}
