//! Lints about behaviour graphs: weights, reachability, cycles and selection.

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Reports a dimensionless edge weight outside [-1, 1]. Weights with a unit (m/s into a
    /// wheel) are not checked.
    ///
    /// ## Why is this bad?
    /// FCM weights are causal strengths in [-1, 1]; a larger weight usually means a value
    /// that should have been a bias, a unit, or a scaled map.
    ///
    /// ## Example
    /// ```text
    /// left_front -> cornered : 2
    /// ```
    pub WEIGHT_RANGE, "weight-range", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a concept whose value reaches no actuator: no path of edges leads to a wheel
    /// or broadcast, and it is not a `select` condition, a timer, random, latch or counter
    /// operand, or a knowledge input of something that does.
    ///
    /// ## Why is this bad?
    /// The concept is computed every tick for nothing; usually an edge is missing.
    ///
    /// ## Example
    /// ```text
    /// concept alarm = max(ps0, ps7)    # nothing reads alarm
    /// ```
    pub UNREACHABLE_CONCEPT, "unreachable-concept", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports an actuator that no edge, bias or selected behaviour drives.
    ///
    /// ## Why is this bad?
    /// The wheel stays at 0 (clamped bias) for the whole trial.
    ///
    /// ## Example
    /// ```text
    /// actuator left_wheel  = wheel(left)
    /// actuator right_wheel = wheel(right)
    /// bias left_wheel : 0.2 m/s          # right_wheel is never driven
    /// ```
    pub UNDRIVEN_ACTUATOR, "undriven-actuator", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a sensor or stream that nothing reads.
    ///
    /// ## Why is this bad?
    /// Usually an edge was forgotten; otherwise the declaration is noise.
    ///
    /// ## Example
    /// ```text
    /// sensor ps2 = proximity(2)     # no edge leaves ps2
    /// ```
    pub UNUSED_SENSOR, "unused-sensor", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a cycle of edges in a graph with `update feedforward` (the default) where no
    /// edge is `delayed`.
    ///
    /// ## Why is this bad?
    /// Feed-forward evaluation visits each concept once per tick in topological order; a
    /// cycle has no such order. Mark one edge `delayed` to read last tick's value, or use an
    /// iterative update rule (`kosko`, `modified_kosko`, `rescaled`).
    ///
    /// ## Example
    /// ```text
    /// a -> b : 0.5
    /// b -> a : 0.5            # write `b -> a : 0.5 delayed`
    /// ```
    pub FEEDFORWARD_CYCLE, "feedforward-cycle", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an actuator driven from two places at the same priority level: two
    /// top-level `select` blocks, or a direct edge or bias of the graph body plus a
    /// `select`.
    ///
    /// ## Why is this bad?
    /// Selection links exist so that one behaviour inhibits the others; two drivers at the
    /// same level add up, which is rarely meant. Put both in one `select`, or combine them
    /// explicitly with `+`.
    ///
    /// ## Example
    /// ```text
    /// bias left_wheel : 0.1 m/s
    /// select { walk otherwise }     # walk drives left_wheel too
    /// ```
    pub SAME_PRIORITY, "same-priority", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a `select` entry that can never be enabled because an earlier entry is
    /// always enabled (`otherwise`, or a condition that is a constant above 0.5) and drives
    /// every actuator this one drives.
    ///
    /// ## Why is this bad?
    /// The behaviour is dead code; usually the entries are in the wrong order.
    ///
    /// ## Example
    /// ```text
    /// select {
    ///     walk   otherwise
    ///     escape when cornered       # never reached
    /// }
    /// ```
    pub SHADOWED_BEHAVIOUR, "shadowed-behaviour", Warning
}
