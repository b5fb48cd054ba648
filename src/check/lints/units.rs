//! Lints about units of measure.

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Reports a quantity whose unit does not fit where it is used: an edge whose source unit
    /// times weight unit is not the target's unit, a duration not in seconds, a length not
    /// in metres, a bias not in its concept's unit.
    ///
    /// ## Why is this bad?
    /// Mixing units silently scales values by the wrong factor. A weight from a dimensionless
    /// sensor into a wheel (m/s) must itself be in m/s.
    ///
    /// ## Example
    /// ```text
    /// sensor   ps0 = proximity(0)
    /// actuator right_wheel = wheel(right)
    /// ps0 -> right_wheel : -0.5        # write -0.5 m/s
    /// ```
    pub UNIT_MISMATCH, "unit-mismatch", Error
}
