//! Lints about experiment files (`experiments/*.ron`) and the conditions they prepare: the
//! codes `experiment` and `fcmsim run` report, declared here with the language's lints so
//! that `fcmsim lints` lists every code a user can see.

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Reports an experiment file that is not valid RON for an experiment: a syntax error,
    /// an unknown field, a value of the wrong type.
    ///
    /// ## Why is this bad?
    /// The runner cannot read the experiment at all; nothing is run.
    ///
    /// ## Example
    /// ```text
    /// Experiment(name: "e1", trals: 200)   // `trials`
    /// ```
    pub EXPERIMENT_SYNTAX, "experiment-syntax", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an experiment that parses but does not describe a runnable study: a
    /// comparison or plot naming an unknown condition, an override that is not a finite
    /// number, a sweep with no values.
    ///
    /// ## Why is this bad?
    /// The run would fail, or compare what was not measured.
    ///
    /// ## Example
    /// ```text
    /// comparisons: [(a: "prior", b: "noknowledge")]   // no condition `noknowledge`
    /// ```
    pub EXPERIMENT_INVALID, "experiment-invalid", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a condition's override that is not a quantity (`"fast"`), or a `sim.`
    /// parameter override the simulator does not have or cannot take.
    ///
    /// ## Why is this bad?
    /// The condition would run with a value other than the one the experiment names.
    ///
    /// ## Example
    /// ```text
    /// overrides: {"pace.speed": "fast"}   // write "0.1 m/s"
    /// ```
    pub BAD_OVERRIDE, "bad-override", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a checked graph the compiler still rejects: a model it cannot lower to a
    /// plan. The checker rejects nearly all such models first; this is the backstop, so
    /// that a condition fails with a diagnostic rather than a panic.
    ///
    /// ## Why is this bad?
    /// The condition has no controller to run.
    ///
    /// ## Example
    /// ```text
    /// graph `wander` does not compile: feedforward cycle without a delayed edge: a -> b -> a
    /// ```
    pub COMPILE_ERROR, "compile-error", Error
}
