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
    /// Reports an override or a `--set sim.NAME=VALUE` outside the range its use allows: a
    /// simulator parameter outside its range in `fcmsim params` (a noise or probability
    /// given as a percentage, a wheel speed beyond the e-puck's 0.2 m/s), a number that is
    /// NaN, infinite, or beyond f32 (`1e39`), which the simulator would hold as infinity.
    ///
    /// ## Why is this bad?
    /// The condition would run with a value other than the one written, or with a NaN that
    /// reaches the wheels.
    ///
    /// ## Example
    /// ```text
    /// overrides: {"sim.proximity_noise": 5}   // a half-width in reading units: 0.05
    /// ```
    pub PARAMETER_RANGE, "parameter-range", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a stop rule no trial of a condition can meet: `Aggregated(k)` waiting for
    /// more robots on the target than the condition has.
    ///
    /// ## Why is this bad?
    /// Every trial runs to the time cap, and the condition's results are all censored.
    ///
    /// ## Example
    /// ```text
    /// stop: Aggregated(5),
    /// conditions: [(name: "pair", robots: 2)]   // 5 robots never gather out of 2
    /// ```
    pub STOP_UNREACHABLE, "stop-unreachable", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a comparison of a condition with itself (the same condition as `a` and `b`,
    /// at the same ranks).
    ///
    /// ## Why is this bad?
    /// It compares a sample with itself: every test finds no difference, whatever was run.
    /// Usually `b` names the wrong condition.
    ///
    /// ## Example
    /// ```text
    /// comparisons: [(a: "prior", b: "prior")]   // b: "none"?
    /// ```
    pub SELF_COMPARISON, "self-comparison", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a count beyond fcmsim's documented limits: more than 10000 robots in a
    /// condition, more than 100000 trials, more than 10000 samples or values in a sweep,
    /// 10000 subsamples, 10000 conditions in all, a time cap over 1000000 s, or more than
    /// 1000 iterations of an update rule (`update kosko(iterations = N)`). The limits are
    /// listed in `experiments/README.md`.
    ///
    /// ## Why is this bad?
    /// Such a value is almost always a typo, and would make `check` or the run allocate
    /// gigabytes or take days before it says anything.
    ///
    /// ## Example
    /// ```text
    /// robots: 4294967295
    /// ```
    pub RESOURCE_LIMIT, "resource-limit", Error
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
