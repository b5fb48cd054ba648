//! Graph resolution: from the AST of a graph (and the templates it uses) to a [`GraphModel`].

use crate::check::model::Activation;
use crate::math::Real;

/// The value of an activation at `x` (before clamping to the range).
pub fn activate(a: Activation, x: Real) -> Real {
    match a {
        Activation::Linear => x,
        Activation::Sigmoid(l) => 1.0 / (1.0 + (-l * x).exp()),
        Activation::Tanh(l) => (l * x).tanh(),
        Activation::Bivalent => {
            if x > 0.0 {
                1.0
            } else {
                0.0
            }
        }
        Activation::Trivalent => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Activation::Threshold(t) => {
            if x >= t {
                1.0
            } else {
                0.0
            }
        }
    }
}
