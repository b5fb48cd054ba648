//! The reference of the experiment file format and of the simulator parameters, as markdown
//! ([`reference_markdown`]). `experiments/README.md` embeds it between two markers and
//! `tests/it/experiments.rs` fails when the two differ; the unit tests below fail when a key of
//! the schema ([`super::ExperimentFile`] and the types it holds, read through serde) or a row
//! of [`crate::sim::params::PARAMS`] has no entry here, or an entry names a key that is gone.

use super::{MAX_CONDITIONS, MAX_ROBOTS, MAX_SAMPLES, MAX_SUBSAMPLES, MAX_TIME, MAX_TRIALS};

/// One key of a RON struct (or of a struct variant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyDoc {
    pub key: &'static str,
    pub ty: &'static str,
    /// `-` when dimensionless.
    pub unit: &'static str,
    /// `required`, or the value taken when the key is left out.
    pub default: &'static str,
    pub doc: &'static str,
}

/// One variant of a RON enum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VariantDoc {
    /// As written, with its argument if it has one (`Aggregated(k)`).
    pub form: &'static str,
    pub doc: &'static str,
}

/// A struct, a struct variant (its keys) or an enum (its variants) of the format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Keys(&'static [KeyDoc]),
    Variants(&'static [VariantDoc]),
}

/// A section of the reference: a RON type by the name it is written with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SectionDoc {
    /// The type's name as the reference calls it (`Experiment`, `Condition`, `Lhs`, ...).
    pub name: &'static str,
    pub intro: &'static str,
    pub part: Part,
}

const fn k(
    key: &'static str,
    ty: &'static str,
    unit: &'static str,
    default: &'static str,
    doc: &'static str,
) -> KeyDoc {
    KeyDoc {
        key,
        ty,
        unit,
        default,
        doc,
    }
}

const fn v(form: &'static str, doc: &'static str) -> VariantDoc {
    VariantDoc { form, doc }
}

const MEASURE: &str = "`SearchTime`";
const RANK_FIRST: &str = "`First`";

/// Every section of the format, in the order the reference prints them.
pub const SECTIONS: &[SectionDoc] = &[
    SectionDoc {
        name: "Experiment",
        intro: "The file: `Experiment( ... )`. Keys may come in any order; an unknown key is an \
                `experiment-syntax` error that lists the known ones.",
        part: Part::Keys(&[
            k(
                "name",
                "string",
                "-",
                "required",
                "the experiment's name, used by its run folder and report; shipped experiments are named after their file",
            ),
            k(
                "description",
                "string",
                "-",
                "`\"\"`",
                "one line for the report",
            ),
            k(
                "seed",
                "whole number (u64)",
                "-",
                "required",
                "root seed: every trial's random streams derive from (seed, condition name, trial index)",
            ),
            k(
                "trials",
                "whole number",
                "-",
                "required",
                "trials per condition, from 1 to the limit below (`fcmsim run --trials` overrides it)",
            ),
            k(
                "max_time",
                "number",
                "s",
                "required",
                "time cap of a trial, above 0 and at most the limit below; a trial that reaches it is censored",
            ),
            k(
                "stop",
                "Stop",
                "-",
                "required",
                "when a trial ends before the cap",
            ),
            k(
                "sources",
                "list of strings",
                "-",
                "required",
                "the `.fcm` and `.world` files the conditions name, relative to the experiment file; at least one",
            ),
            k(
                "defaults",
                "Condition",
                "-",
                "`()`",
                "values every condition takes unless it sets its own; its `overrides` merge with each condition's (the condition's win)",
            ),
            k(
                "conditions",
                "list of Condition",
                "-",
                "required",
                "the conditions, at least one; each needs a unique `name`",
            ),
            k(
                "comparisons",
                "list of Comparison",
                "-",
                "`[]`",
                "two-sample tests between conditions",
            ),
            k(
                "correlations",
                "list of Correlation",
                "-",
                "`[]`",
                "correlations of two measures within a condition",
            ),
            k("plots", "list of Plot", "-", "`[]`", "plots of the report"),
            k(
                "sweeps",
                "list of Sweep",
                "-",
                "`[]`",
                "generated conditions around a base condition, with their analysis",
            ),
            k(
                "published",
                "list of Claim",
                "-",
                "`[]`",
                "the study's published findings this experiment reproduces, graded by `fcmsim report` and `fcmsim grade`",
            ),
        ]),
    },
    SectionDoc {
        name: "Condition",
        intro: "One experimental condition, `( ... )`, in `conditions` or as `defaults`. \
                `graph`, `world`, `knowledge` and `robots` must be set in the condition or in \
                `defaults`.",
        part: Part::Keys(&[
            k(
                "name",
                "string",
                "-",
                "required (in `conditions`)",
                "the condition's name in `trials.csv`, comparisons and plots",
            ),
            k(
                "graph",
                "string",
                "-",
                "from `defaults`",
                "the controller: a `graph` of the sources",
            ),
            k(
                "world",
                "string",
                "-",
                "from `defaults`",
                "the arena: a `world` of the sources",
            ),
            k(
                "layout",
                "string",
                "-",
                "from `defaults`, else none",
                "the objects: a `layout NAME for WORLD` of the sources",
            ),
            k(
                "knowledge",
                "Knowledge",
                "-",
                "from `defaults`",
                "the knowledge table the controller's knowledge node runs with",
            ),
            k(
                "robots",
                "whole number",
                "-",
                "from `defaults`",
                "swarm size, from 1 to the limit below",
            ),
            k(
                "start",
                "string",
                "-",
                "the world's start region",
                "a room of the world to start every robot in",
            ),
            k(
                "stop",
                "Stop",
                "-",
                "the experiment's `stop`",
                "when this condition's trials end",
            ),
            k(
                "max_time",
                "number",
                "s",
                "the experiment's `max_time`",
                "this condition's time cap",
            ),
            k(
                "overrides",
                "map of path to number or string",
                "SI, or the string's unit",
                "`{}`",
                "values set for this condition: see Overrides",
            ),
        ]),
    },
    SectionDoc {
        name: "Stop",
        intro: "When a trial ends (besides the time cap).",
        part: Part::Variants(&[
            v("FirstFound", "the first robot finds the target"),
            v("AllFound", "every robot has found the target"),
            v(
                "Aggregated(k)",
                "at least k robots are on the target at once; k from 1 to the condition's swarm size (`stop-unreachable` otherwise)",
            ),
            v(
                "Gathered(k)",
                "at least k robots are on the target or within range-and-bearing range (`sim.rab_range`, centre to centre) of a robot on it, at once: appendix A's \"aggregation with direct connection to the target\"; k from 1 to the condition's swarm size (`stop-unreachable` otherwise)",
            ),
        ]),
    },
    SectionDoc {
        name: "Knowledge",
        intro: "The knowledge a condition runs with; a table is a `knowledge NAME for WORLD` item of the sources.",
        part: Part::Variants(&[
            v("None", "no knowledge"),
            v("Prior(\"table\")", "a prior table, given in advance"),
            v(
                "Randomised(\"table\")",
                "a table with `emission uniform(lo, hi)`, drawn afresh for every trial",
            ),
            v(
                "Learned(\"model\")",
                "a learning model (with `learning`), learned during the trial",
            ),
        ]),
    },
    SectionDoc {
        name: "Comparison",
        intro: "A comparison of a measure between conditions `a` and `b`, per rank, `( ... )`.",
        part: Part::Keys(&[
            k("a", "string", "-", "required", "a condition"),
            k(
                "b",
                "string",
                "-",
                "required",
                "another condition (`self-comparison` when it is `a` without `b_rank`)",
            ),
            k("measure", "Measure", "-", MEASURE, "what is compared"),
            k(
                "ranks",
                "list of Rank",
                "-",
                "`[First, Middle, Last]`",
                "the ranks compared; a rank beyond the smaller swarm is dropped from `Every`",
            ),
            k(
                "b_rank",
                "Rank",
                "-",
                "the same rank as `a`",
                "compare every rank of `a` against this one rank of `b` (e.g. a swarm's last robot against a single robot)",
            ),
            k(
                "alternative",
                "Alternative",
                "-",
                "`TwoSided`",
                "the alternative hypothesis",
            ),
            k(
                "tests",
                "list of Test",
                "-",
                "`[MannWhitney, ATest, TTest]`",
                "the tests run, at least one",
            ),
        ]),
    },
    SectionDoc {
        name: "Correlation",
        intro: "A correlation of two measures over the trials of one condition, per rank: the k-th robot by `x` paired with the k-th by `y` of each trial, as the study pairs them (thesis 5.3: \"the robot with the same rank in the searching time and in the learning time, is not necessarily the same one\").",
        part: Part::Keys(&[
            k("condition", "string", "-", "required", "the condition"),
            k("x", "Measure", "-", "`LearningTime`", "first measure"),
            k("y", "Measure", "-", MEASURE, "second measure"),
            k("ranks", "list of Rank", "-", "`[Every]`", "the ranks"),
            k(
                "method",
                "Method",
                "-",
                "`Pearson`",
                "`Pearson` or `Spearman`",
            ),
        ]),
    },
    SectionDoc {
        name: "Measure",
        intro: "A measure of `trials.csv`: per robot, or the trial's time.",
        part: Part::Variants(&[
            v(
                "SearchTime",
                "time until the robot's ground sensor first reads the target, s (`search_time`)",
            ),
            v(
                "LearningTime",
                "time until the controller first reports that the robot knows, s (`learning_time`)",
            ),
            v(
                "TrialTime",
                "time until the stop rule held, s (`trial_time`; the same for every robot of a trial, so every rank gives it; censored when the trial hit its cap): appendix A's searching time",
            ),
        ]),
    },
    SectionDoc {
        name: "Rank",
        intro: "Which robots of a trial: robots are ranked by search time, 1 for the first to find the target.",
        part: Part::Variants(&[
            v("First", "rank 1"),
            v("Middle", "rank ceil(n / 2) of a swarm of n"),
            v("Last", "rank n"),
            v(
                "Every",
                "every rank from 1 to n (as one rank, `First`, where a single rank is asked for)",
            ),
            v("Rank(k)", "rank k, 1 to n"),
        ]),
    },
    SectionDoc {
        name: "Alternative",
        intro: "The alternative hypothesis of a comparison.",
        part: Part::Variants(&[
            v("Less", "`a`'s values tend to be smaller than `b`'s"),
            v("Greater", "`a`'s values tend to be larger than `b`'s"),
            v("TwoSided", "they differ"),
        ]),
    },
    SectionDoc {
        name: "Test",
        intro: "A two-sample test.",
        part: Part::Variants(&[
            v("MannWhitney", "Mann-Whitney U"),
            v("ATest", "Vargha-Delaney A"),
            v("TTest", "Welch's t-test"),
        ]),
    },
    SectionDoc {
        name: "Method",
        intro: "A correlation coefficient.",
        part: Part::Variants(&[v("Pearson", "Pearson's r"), v("Spearman", "Spearman's rho")]),
    },
    SectionDoc {
        name: "Plot",
        intro: "A plot of the report: one of the four variants below, written `BoxPlot( ... )` and so on.",
        part: Part::Variants(&[
            v(
                "BoxPlot(...)",
                "one measure at one rank, one box per condition",
            ),
            v(
                "RankBoxPlot(...)",
                "one measure at every rank, per condition",
            ),
            v(
                "Scatter(...)",
                "one measure against another, every robot of the conditions",
            ),
            v(
                "RankLines(...)",
                "per rank: the Pearson r of correlations, or the difference of means of comparisons",
            ),
        ]),
    },
    SectionDoc {
        name: "BoxPlot",
        intro: "",
        part: Part::Keys(&[
            k(
                "title",
                "string",
                "-",
                "from the measure and rank",
                "the plot's title",
            ),
            k(
                "conditions",
                "list of strings",
                "-",
                "required",
                "the conditions, one box each",
            ),
            k("measure", "Measure", "-", MEASURE, "the measure"),
            k("rank", "Rank", "-", RANK_FIRST, "the rank"),
            k("log", "bool", "-", "`true`", "logarithmic value axis"),
        ]),
    },
    SectionDoc {
        name: "RankBoxPlot",
        intro: "",
        part: Part::Keys(&[
            k(
                "title",
                "string",
                "-",
                "from the measure",
                "the plot's title",
            ),
            k(
                "conditions",
                "list of strings",
                "-",
                "required",
                "the conditions",
            ),
            k("measure", "Measure", "-", MEASURE, "the measure"),
            k("log", "bool", "-", "`true`", "logarithmic value axis"),
        ]),
    },
    SectionDoc {
        name: "Scatter",
        intro: "",
        part: Part::Keys(&[
            k(
                "title",
                "string",
                "-",
                "from the measures",
                "the plot's title",
            ),
            k(
                "conditions",
                "list of strings",
                "-",
                "required",
                "the conditions",
            ),
            k("x", "Measure", "-", "`LearningTime`", "horizontal axis"),
            k("y", "Measure", "-", MEASURE, "vertical axis"),
        ]),
    },
    SectionDoc {
        name: "RankLines",
        intro: "",
        part: Part::Keys(&[
            k("title", "string", "-", "`\"by rank\"`", "the plot's title"),
            k(
                "comparisons",
                "list of whole numbers",
                "-",
                "`[]`",
                "comparisons by index, from 0 in the order written",
            ),
            k(
                "correlations",
                "list of whole numbers",
                "-",
                "`[]`",
                "correlations by index, from 0 in the order written",
            ),
        ]),
    },
    SectionDoc {
        name: "Sweep",
        intro: "Conditions generated from a base condition, with their analysis: one of the variants below.",
        part: Part::Variants(&[
            v(
                "Lhs(...)",
                "a Latin-hypercube sample of parameters; partial rank correlation of the median response with each",
            ),
            v(
                "Robustness(...)",
                "one parameter at a time: each value against the base condition (A-test)",
            ),
            v(
                "Aleatory(...)",
                "how many trials make the median stable (A-test between subsample medians); generates no conditions",
            ),
        ]),
    },
    SectionDoc {
        name: "Lhs",
        intro: "Generates conditions `NAME/0`, `NAME/1`, ...",
        part: Part::Keys(&[
            k("name", "string", "-", "required", "the sweep's name"),
            k(
                "base",
                "string",
                "-",
                "required",
                "the condition the samples vary",
            ),
            k(
                "samples",
                "whole number",
                "-",
                "required",
                "how many conditions to generate, from 1 to the limit below",
            ),
            k(
                "parameters",
                "map of path to (low, high)",
                "the path's unit (`units`)",
                "required",
                "override paths (or `robots`) and their ranges; each sampled value is checked as an override would be",
            ),
            k(
                "units",
                "map of path to string",
                "-",
                "`{}` (dimensionless)",
                "the unit of a parameter's values (`\"m\"`, `\"m/s\"`)",
            ),
            k(
                "whole",
                "list of strings",
                "-",
                "`[]`",
                "parameters sampled as whole numbers (`robots` always is)",
            ),
            k("measure", "Measure", "-", MEASURE, "the response"),
            k(
                "rank",
                "Rank",
                "-",
                RANK_FIRST,
                "the rank whose median is the response",
            ),
        ]),
    },
    SectionDoc {
        name: "Robustness",
        intro: "Generates conditions `NAME/PATH=VALUE`.",
        part: Part::Keys(&[
            k("name", "string", "-", "required", "the sweep's name"),
            k(
                "base",
                "string",
                "-",
                "required",
                "the condition the values vary",
            ),
            k(
                "parameter",
                "string",
                "-",
                "required",
                "an override path, or `robots`",
            ),
            k(
                "values",
                "list of numbers",
                "`unit`",
                "required",
                "the values, from 1 to the limit below, each checked as an override would be",
            ),
            k(
                "unit",
                "string",
                "-",
                "none (dimensionless)",
                "the unit of the values",
            ),
            k("measure", "Measure", "-", MEASURE, "the response"),
            k("rank", "Rank", "-", RANK_FIRST, "the rank"),
        ]),
    },
    SectionDoc {
        name: "Aleatory",
        intro: "",
        part: Part::Keys(&[
            k("name", "string", "-", "required", "the analysis' name"),
            k(
                "condition",
                "string",
                "-",
                "required",
                "the condition whose trials are subsampled",
            ),
            k(
                "sizes",
                "list of whole numbers",
                "-",
                "required",
                "subsample sizes, each from 1 to the trials limit",
            ),
            k(
                "subsamples",
                "whole number",
                "-",
                "`20`",
                "subsamples per size, from 2 to the limit below",
            ),
            k("measure", "Measure", "-", MEASURE, "the measure"),
            k("rank", "Rank", "-", RANK_FIRST, "the rank"),
        ]),
    },
    SectionDoc {
        name: "Claim",
        intro: "A published finding of the study, one of the variants below, written `Compare( ... )` and so on. \
                `fcmsim report` grades each on the run's trials (a section of `report.md` and `published` in \
                `summary.json`); `fcmsim grade DIR...` grades several run folders at once and marks a claim whose \
                verdict differs between runs of one experiment (other `--seed`) as unstable. A comparison is \
                reproduced when fcmsim's result has the study's direction, its significance verdict at 0.05 and an \
                A class within one class of the study's (Vargha-Delaney 2000 thresholds), each part graded only \
                where the study printed it: the direction where it printed an A or a significant result, the \
                class where it printed an A or a class. fcmsim runs the claim's own test (`alternative`) on the \
                claim's samples, whatever the file's `comparisons` say.",
        part: Part::Variants(&[
            v("Compare(...)", "one two-sample comparison at one rank"),
            v(
                "PerRank(...)",
                "a table of ranks, reproduced when at least `share` of its ranks are",
            ),
            v(
                "CorrelationShape(...)",
                "Pearson r of two measures by rank (the k-th robot by `x` with the k-th by `y` of each trial), over swarms from the smallest to the largest",
            ),
            v(
                "AdvantageShape(...)",
                "per pair (a, b): the mean over ranks of b's mean minus a's, 0 at a rank where the one-sided U test (a less) or the one-sided t-test has p > 0.05 or A is negligible (thesis 6.2.4); reproduced when the first pair's is positive and each next pair's is smaller",
            ),
            v(
                "MeetingDistance(...)",
                "the FAR robot's distance to the target at NEAR/FAR robot meetings (`meetings.csv`, kind `robot`), pooled over `conditions`: reproduced when at least `share` of them lie in `range`",
            ),
        ]),
    },
    SectionDoc {
        name: "Compare",
        intro: "",
        part: Part::Keys(&[
            k(
                "claim",
                "string",
                "-",
                "required",
                "the finding in words, as the report prints it",
            ),
            k(
                "source",
                "string",
                "-",
                "required",
                "where the study prints it (`ch4.1`, `table 6.2`)",
            ),
            k("a", "string", "-", "required", "a condition"),
            k("b", "string", "-", "required", "another condition"),
            k(
                "b_from",
                "string",
                "-",
                "none (this experiment)",
                "the experiment whose run holds `b` (graded when `fcmsim grade` is given both run folders)",
            ),
            k("measure", "Measure", "-", MEASURE, "what is compared"),
            k("rank", "Rank", "-", RANK_FIRST, "the rank (not `Every`)"),
            k(
                "b_rank",
                "Rank",
                "-",
                "`rank`",
                "`b`'s rank, when it differs",
            ),
            k(
                "alternative",
                "Alternative",
                "-",
                "required",
                "the study's test: one-sided in chapters 4-6, two-sided in appendix A",
            ),
            k("p", "PValue", "-", "required", "the study's p"),
            k("a12", "number", "-", "none", "the study's A as printed"),
            k(
                "class",
                "Class",
                "-",
                "none",
                "the study's A class, where it prints a class and no value",
            ),
            k(
                "a12_of",
                "Orientation",
                "-",
                "`AOverB`",
                "which probability the printed A is",
            ),
            k(
                "lower",
                "string",
                "-",
                "none",
                "`a` or `b`: the condition the study found lower (faster), needed for a significant result without a printed A; must agree with the printed A",
            ),
        ]),
    },
    SectionDoc {
        name: "PerRank",
        intro: "",
        part: Part::Keys(&[
            k("claim", "string", "-", "required", "the finding in words"),
            k(
                "source",
                "string",
                "-",
                "required",
                "where the study prints it",
            ),
            k("a", "string", "-", "required", "a condition"),
            k("b", "string", "-", "required", "another condition"),
            k("measure", "Measure", "-", MEASURE, "what is compared"),
            k(
                "alternative",
                "Alternative",
                "-",
                "required",
                "the study's test",
            ),
            k(
                "a12_of",
                "Orientation",
                "-",
                "`AOverB`",
                "which probability the printed A values are",
            ),
            k(
                "lower",
                "string",
                "-",
                "none",
                "`a` or `b`: the condition the study found lower",
            ),
            k(
                "share",
                "number",
                "-",
                "`0.8`",
                "the least share of the listed ranks that must be reproduced",
            ),
            k(
                "rows",
                "list of RankRow",
                "-",
                "required",
                "the printed figures, rank by rank; ranks not listed are not graded",
            ),
        ]),
    },
    SectionDoc {
        name: "RankRow",
        intro: "One row of a `PerRank` table: a run of ranks with the same printed figures, `( ... )`.",
        part: Part::Keys(&[
            k(
                "ranks",
                "(whole number, whole number)",
                "-",
                "required",
                "first and last rank, 1-based, inclusive",
            ),
            k(
                "p",
                "PValue",
                "-",
                "required",
                "the study's p at these ranks",
            ),
            k("a12", "number", "-", "none", "the study's A as printed"),
            k(
                "class",
                "Class",
                "-",
                "none",
                "the study's class, where it prints no value",
            ),
        ]),
    },
    SectionDoc {
        name: "CorrelationShape",
        intro: "",
        part: Part::Keys(&[
            k("claim", "string", "-", "required", "the finding in words"),
            k(
                "source",
                "string",
                "-",
                "required",
                "where the study prints it",
            ),
            k(
                "conditions",
                "list of strings",
                "-",
                "required",
                "the swarms, smallest first",
            ),
            k("x", "Measure", "-", "`LearningTime`", "first measure"),
            k("y", "Measure", "-", MEASURE, "second measure"),
            k(
                "early",
                "number",
                "-",
                "required",
                "the least peak r within the first quarter of the ranks",
            ),
            k(
                "drop",
                "number",
                "-",
                "required",
                "how far at least the last rank's r lies below that peak",
            ),
            k(
                "significant",
                "bool",
                "-",
                "`false`",
                "every rank's r significant at 0.05; besides, the last rank's r and the mean r of the second half of the ranks must fall from swarm to swarm",
            ),
        ]),
    },
    SectionDoc {
        name: "AdvantageShape",
        intro: "",
        part: Part::Keys(&[
            k("claim", "string", "-", "required", "the finding in words"),
            k(
                "source",
                "string",
                "-",
                "required",
                "where the study prints it",
            ),
            k(
                "pairs",
                "list of (string, string)",
                "-",
                "required",
                "(a, b) condition pairs, at least two, in the order the advantage should shrink",
            ),
            k("measure", "Measure", "-", MEASURE, "what is compared"),
        ]),
    },
    SectionDoc {
        name: "MeetingDistance",
        intro: "",
        part: Part::Keys(&[
            k("claim", "string", "-", "required", "the finding in words"),
            k(
                "source",
                "string",
                "-",
                "required",
                "where the study prints it",
            ),
            k(
                "conditions",
                "list of strings",
                "-",
                "required",
                "the conditions whose meetings are pooled",
            ),
            k(
                "range",
                "(number, number)",
                "m",
                "required",
                "the distances, inclusive",
            ),
            k(
                "share",
                "number",
                "-",
                "required",
                "the least share of meetings within `range`",
            ),
        ]),
    },
    SectionDoc {
        name: "PValue",
        intro: "A p-value as the study printed it.",
        part: Part::Variants(&[
            v("Below(x)", "p < x"),
            v("Is(x)", "p = x"),
            v("Above(x)", "p > x"),
        ]),
    },
    SectionDoc {
        name: "Orientation",
        intro: "Which probability a printed A is (the thesis prints either).",
        part: Part::Variants(&[
            v("AOverB", "P(a > b) + ties / 2, the A12 of fcmsim's reports"),
            v("BOverA", "P(b > a) + ties / 2"),
        ]),
    },
    SectionDoc {
        name: "Class",
        intro: "An A class as printed.",
        part: Part::Variants(&[
            v("Negligible", "A within (0.44, 0.56)"),
            v("Small", "from 0.56 (or 0.44) to 0.64 (or 0.36)"),
            v("Medium", "from 0.64 to 0.71 (0.36 to 0.29)"),
            v("Large", "from 0.71 (below 0.29)"),
        ]),
    },
];

/// The example of the reference: every section of the format once. A test parses it.
pub const EXAMPLE: &str = r#"Experiment(
    name: "example",
    description: "Prior knowledge against none, with a sweep of the avoidance weight.",
    seed: 1,
    trials: 200,
    max_time: 3000,
    stop: AllFound,
    sources: ["../graphs/semantic_search.fcm", "../worlds/four_rooms.world"],
    defaults: (
        world: "four_rooms", layout: "one_to_one", robots: 1,
        overrides: {"sim.proximity_noise": 0.05},
    ),
    conditions: [
        (name: "prior", graph: "semantic_search", knowledge: Prior("one_to_one")),
        (name: "none", graph: "no_knowledge", knowledge: None,
         overrides: {"avoid.w": "-0.4 m/s", "sim.rab_drop": 0.1}),
    ],
    comparisons: [(a: "prior", b: "none", ranks: [First], alternative: Less)],
    correlations: [(condition: "prior", x: SearchTime, y: SearchTime, method: Spearman)],
    plots: [
        BoxPlot(conditions: ["prior", "none"]),
        RankLines(comparisons: [0]),
    ],
    sweeps: [
        Robustness(name: "oat", base: "prior", parameter: "avoid.w", values: [-0.3, -0.7], unit: "m/s"),
        Aleatory(name: "stable", condition: "prior", sizes: [10, 50, 100]),
    ],
    published: [
        Compare(claim: "knowledge faster than none", source: "ch4.1", a: "prior", b: "none",
            alternative: Less, p: Below(0.001), a12: 0.066, a12_of: AOverB, lower: "prior"),
    ],
)"#;

fn table_row(cells: &[&str]) -> String {
    format!("| {} |\n", cells.join(" | "))
}

/// The reference as markdown: the format's sections, overrides, the simulator parameters
/// (from [`crate::sim::params::PARAMS`], defaults from [`crate::sim::SimParams::default`]), the
/// limits and the example.
pub fn reference_markdown() -> String {
    let mut out = String::new();
    out.push_str(
        "An experiment file is RON (`https://github.com/ron-rs/ron`): structs are `Name( key: value, ... )` \
         or `( ... )`, lists `[ ... ]`, maps `{ \"key\": value }`, strings in double quotes; `//` starts a \
         comment. Numbers may be written `300` or `3e2`. `fcmsim check FILE.ron` validates a file and \
         every name it references; an override whose value is wrong does not stop the check, which \
         goes on to the sources and conditions without that override, so every mistake shows at once \
         (nothing runs until all are fixed).\n\n",
    );
    for s in SECTIONS {
        out.push_str(&format!("### {}\n\n", s.name));
        if !s.intro.is_empty() {
            out.push_str(s.intro);
            out.push_str("\n\n");
        }
        match s.part {
            Part::Keys(keys) => {
                out.push_str("| key | type | unit | default | meaning |\n|---|---|---|---|---|\n");
                for key in keys {
                    out.push_str(&table_row(&[
                        &format!("`{}`", key.key),
                        key.ty,
                        key.unit,
                        key.default,
                        key.doc,
                    ]));
                }
            }
            Part::Variants(variants) => {
                out.push_str("| written | meaning |\n|---|---|\n");
                for v in variants {
                    out.push_str(&table_row(&[&format!("`{}`", v.form), v.doc]));
                }
            }
        }
        out.push('\n');
    }
    out.push_str(
        "### Overrides\n\n\
         `overrides: {\"PATH\": VALUE}` sets a value for one condition. `VALUE` is a number \
         (dimensionless, or in the SI unit of a `sim.` parameter) or a string with a unit: \
         `\"-0.4 m/s\"`, `\"50 cm\"`, `\"10 deg\"` (units: m, cm, mm, s, ms, m/s, deg, rad); \
         `sim.motion` takes a name, `\"arc\"` or `\"argos\"`. \
         `PATH` is either\n\n\
         - `sim.NAME`: a simulator parameter below (the same as `fcmsim sim --set sim.NAME=VALUE`); \
         its value must lie in the parameter's range (`parameter-range`) and a unit must be the \
         parameter's (`bad-override`);\n\
         - a constant of the graph or the world (`walk_time`, `arena_side`), or a parameter of a \
         template instance, `ALIAS.PARAM` (`avoid.w`); a path nothing uses is \
         `unknown-override`, with a did-you-mean. The value replaces the written one before the source is \
         checked, so it must fit every use of it (a weight, a probability, a wheel speed, a \
         count); a problem is reported at the override's key in the experiment file, with the \
         place it is used as a related label.\n\n\
         Every value must be finite and within f32 (`1e39` is not).\n\n",
    );
    out.push_str("### Simulator parameters\n\n");
    out.push_str(
        "`fcmsim params` prints the same table. Parameters marked fixed cannot be set.\n\n",
    );
    out.push_str("| path | unit | default | valid | meaning |\n|---|---|---|---|---|\n");
    let defaults = crate::sim::params::all_params(&crate::sim::SimParams::default());
    for (p, (_, value)) in crate::sim::params::PARAMS.iter().zip(&defaults) {
        let path = if p.settable {
            format!("`sim.{}`", p.name)
        } else {
            format!("`{}` (fixed)", p.name)
        };
        let default = if p.unit == crate::sim::params::CHOICE_UNIT {
            crate::sim::motion::Motion::NAMES[*value as usize].to_string()
        } else {
            value.to_string()
        };
        out.push_str(&table_row(&[
            &path,
            p.unit,
            &default,
            &p.range.replace('|', "\\|"),
            p.meaning,
        ]));
    }
    out.push_str("\n### Limits\n\nEach is a `resource-limit` error when exceeded, reported before anything is allocated for it.\n\n");
    out.push_str("| what | limit |\n|---|---|\n");
    let limits: [(&str, String); 7] = [
        (
            "robots in a condition (`robots`, a sweep's `robots`)",
            MAX_ROBOTS.to_string(),
        ),
        (
            "trials per condition (`trials`, an aleatory size)",
            MAX_TRIALS.to_string(),
        ),
        (
            "samples of an `Lhs`, values of a `Robustness`, sizes of an `Aleatory`",
            MAX_SAMPLES.to_string(),
        ),
        ("subsamples of an `Aleatory`", MAX_SUBSAMPLES.to_string()),
        (
            "conditions, written and generated",
            MAX_CONDITIONS.to_string(),
        ),
        ("time cap (`max_time`), s", MAX_TIME.to_string()),
        (
            "iterations of an update rule (`update kosko(iterations = N)` in a graph)",
            crate::check::resolve::MAX_ITERATIONS.to_string(),
        ),
    ];
    for (what, limit) in &limits {
        out.push_str(&table_row(&[what, limit]));
    }
    out.push_str("\n### Example\n\n```ron\n");
    out.push_str(EXAMPLE);
    out.push_str("\n```\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::schema::*;
    use serde::de::{self, Deserialize, Visitor};
    use std::cell::RefCell;

    /// What a probe saw: a struct's fields or an enum's variants, then it stops.
    #[derive(Debug, Default)]
    struct Seen {
        fields: Vec<&'static str>,
        variants: Vec<&'static str>,
    }

    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("probe")
        }
    }
    impl std::error::Error for Stop {}
    impl de::Error for Stop {
        fn custom<T: std::fmt::Display>(_: T) -> Stop {
            Stop
        }
    }

    /// A deserializer that records the field names serde's derive asks for (or, with
    /// `variant`, the fields of that struct variant) and then fails.
    struct Probe<'a> {
        seen: &'a RefCell<Seen>,
        variant: Option<u32>,
    }

    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            self.seen.borrow_mut().fields = fields.to_vec();
            Err(Stop)
        }
        fn deserialize_enum<V: Visitor<'de>>(
            self,
            _: &'static str,
            variants: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, Stop> {
            self.seen.borrow_mut().variants = variants.to_vec();
            match self.variant {
                Some(_) => visitor.visit_enum(self),
                None => Err(Stop),
            }
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map
            identifier ignored_any
        }
    }

    impl<'de> de::EnumAccess<'de> for Probe<'_> {
        type Error = Stop;
        type Variant = Self;
        fn variant_seed<S: de::DeserializeSeed<'de>>(
            self,
            seed: S,
        ) -> Result<(S::Value, Self), Stop> {
            let i = self.variant.unwrap_or(0);
            let v = seed.deserialize(de::value::U32Deserializer::<Stop>::new(i))?;
            Ok((v, self))
        }
    }

    impl<'de> de::VariantAccess<'de> for Probe<'_> {
        type Error = Stop;
        fn unit_variant(self) -> Result<(), Stop> {
            Err(Stop)
        }
        fn newtype_variant_seed<S: de::DeserializeSeed<'de>>(self, _: S) -> Result<S::Value, Stop> {
            Err(Stop)
        }
        fn tuple_variant<V: Visitor<'de>>(self, _: usize, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn struct_variant<V: Visitor<'de>>(
            self,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            self.seen.borrow_mut().fields = fields.to_vec();
            Err(Stop)
        }
    }

    fn fields_of<T: for<'de> Deserialize<'de>>(variant: Option<u32>) -> Seen {
        let seen = RefCell::new(Seen::default());
        let _ = T::deserialize(Probe {
            seen: &seen,
            variant,
        });
        seen.into_inner()
    }

    fn section(name: &str) -> &'static SectionDoc {
        SECTIONS
            .iter()
            .find(|s| s.name == name)
            .unwrap_or_else(|| panic!("no section `{name}`"))
    }

    fn keys(name: &str) -> Vec<&'static str> {
        match section(name).part {
            Part::Keys(k) => k.iter().map(|k| k.key).collect(),
            Part::Variants(_) => panic!("`{name}` lists variants"),
        }
    }

    fn variants(name: &str) -> Vec<&'static str> {
        match section(name).part {
            // The variant's name, without its argument.
            Part::Variants(vs) => vs
                .iter()
                .map(|v| v.form.split('(').next().unwrap())
                .collect(),
            Part::Keys(_) => panic!("`{name}` lists keys"),
        }
    }

    #[test]
    fn every_key_of_the_schema_is_documented_and_no_other() {
        assert_eq!(keys("Experiment"), fields_of::<ExperimentFile>(None).fields);
        assert_eq!(keys("Condition"), fields_of::<ConditionFile>(None).fields);
        assert_eq!(keys("Comparison"), fields_of::<ComparisonFile>(None).fields);
        assert_eq!(
            keys("Correlation"),
            fields_of::<CorrelationFile>(None).fields
        );
        let plots = fields_of::<PlotFile>(None).variants;
        assert_eq!(variants("Plot"), plots);
        for (i, name) in plots.iter().enumerate() {
            assert_eq!(
                keys(name),
                fields_of::<PlotFile>(Some(i as u32)).fields,
                "{name}"
            );
        }
        let sweeps = fields_of::<SweepFile>(None).variants;
        assert_eq!(variants("Sweep"), sweeps);
        for (i, name) in sweeps.iter().enumerate() {
            assert_eq!(
                keys(name),
                fields_of::<SweepFile>(Some(i as u32)).fields,
                "{name}"
            );
        }
        let claims = fields_of::<ClaimFile>(None).variants;
        assert_eq!(variants("Claim"), claims);
        for (i, name) in claims.iter().enumerate() {
            assert_eq!(
                keys(name),
                fields_of::<ClaimFile>(Some(i as u32)).fields,
                "{name}"
            );
        }
        assert_eq!(
            keys("RankRow"),
            fields_of::<claims::RankRowFile>(None).fields
        );
    }

    #[test]
    fn every_variant_of_the_schema_is_documented_and_no_other() {
        assert_eq!(variants("Stop"), fields_of::<StopFile>(None).variants);
        assert_eq!(
            variants("Knowledge"),
            fields_of::<KnowledgeFile>(None).variants
        );
        assert_eq!(variants("Measure"), fields_of::<Measure>(None).variants);
        assert_eq!(variants("Rank"), fields_of::<RankSel>(None).variants);
        assert_eq!(
            variants("Alternative"),
            fields_of::<Alternative>(None).variants
        );
        assert_eq!(variants("Test"), fields_of::<TestKind>(None).variants);
        assert_eq!(
            variants("Method"),
            fields_of::<CorrelationKind>(None).variants
        );
        assert_eq!(variants("PValue"), fields_of::<PValue>(None).variants);
        assert_eq!(
            variants("Orientation"),
            fields_of::<AOrientation>(None).variants
        );
        assert_eq!(
            variants("Class"),
            fields_of::<claims::ClassFile>(None).variants
        );
    }

    #[test]
    fn documented_defaults_are_the_codes() {
        let default = |section: &str, key: &str| match self::section(section).part {
            Part::Keys(k) => k.iter().find(|k| k.key == key).unwrap().default,
            Part::Variants(_) => unreachable!(),
        };
        fn list<T: std::fmt::Debug>(v: &[T]) -> String {
            let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            format!("`[{}]`", items.join(", "))
        }
        assert_eq!(
            default("Comparison", "measure"),
            format!("`{:?}`", default_measure())
        );
        assert_eq!(default("Comparison", "ranks"), list(&default_ranks()));
        assert_eq!(
            default("Comparison", "alternative"),
            format!("`{:?}`", default_alternative())
        );
        assert_eq!(default("Comparison", "tests"), list(&default_tests()));
        assert_eq!(default("Correlation", "x"), format!("`{:?}`", default_x()));
        assert_eq!(default("Correlation", "ranks"), list(&default_every()));
        assert_eq!(
            default("Correlation", "method"),
            format!("`{:?}`", default_pearson())
        );
        assert_eq!(
            default("BoxPlot", "rank"),
            format!("`{:?}`", default_first())
        );
        assert_eq!(default("BoxPlot", "log"), format!("`{:?}`", default_true()));
        assert_eq!(
            default("Aleatory", "subsamples"),
            format!("`{}`", default_subsamples())
        );
    }

    #[test]
    fn the_example_is_a_valid_experiment_using_every_section() {
        let (exp, diags) = parse_experiment(FileId(0), EXAMPLE);
        assert!(diags.is_empty(), "{diags:?}");
        let exp = exp.unwrap();
        assert!(!exp.comparisons.is_empty() && !exp.correlations.is_empty());
        assert!(!exp.plots.is_empty() && !exp.sweeps.is_empty());
        assert!(!exp.published.is_empty());
    }

    #[test]
    fn the_reference_lists_every_simulator_parameter_and_limit() {
        let md = reference_markdown();
        for p in crate::sim::params::PARAMS {
            assert!(
                md.contains(&format!("`{}`", p.name)) || md.contains(&format!("`sim.{}`", p.name)),
                "{}",
                p.name
            );
        }
        for limit in [
            MAX_ROBOTS.to_string(),
            MAX_TRIALS.to_string(),
            MAX_SAMPLES.to_string(),
        ] {
            assert!(md.contains(&format!("| {limit} |")), "{limit}");
        }
        // The lint's documentation names the same limits.
        let doc = crate::check::lints::experiment::RESOURCE_LIMIT
            .doc()
            .replace('\n', " ");
        for phrase in [
            format!("more than {MAX_ROBOTS} robots"),
            format!("more than {MAX_TRIALS} trials"),
            format!("more than {MAX_SAMPLES} samples"),
            format!("{MAX_SUBSAMPLES} subsamples"),
            format!("{MAX_CONDITIONS} conditions"),
            format!("over {MAX_TIME} s"),
            format!(
                "more than {} iterations",
                crate::check::resolve::MAX_ITERATIONS
            ),
        ] {
            assert!(
                doc.contains(&phrase),
                "resource-limit's doc lacks `{phrase}`: {doc}"
            );
        }
    }
}
