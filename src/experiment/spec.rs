//! Experiment files: the serde schema of `experiments/*.ron` and its lowering into a validated
//! [`Experiment`] (ripgrep's low-args -> high-args pattern).
//!
//! Parsing never panics; every problem becomes a [`Diagnostic`] pointing into the RON text.
//! Serde gives no spans for valid values, so validation errors locate the offending key or
//! string in the source text (the first match after the enclosing condition's name, when
//! there is one).
//!
//! This file holds the schema and the validated types; [`lower`] the lowering.

use std::collections::{BTreeMap, BTreeSet};

use serde::Deserialize;

use crate::diag::{Diagnostic, FileId, Span};

mod lower;

pub use lower::parse_experiment;

// ---------------------------------------------------------------------------------------------
// The file schema (what users write). Unknown fields are rejected.

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename = "Experiment")]
struct ExperimentFile {
    name: String,
    #[serde(default)]
    description: String,
    seed: u64,
    trials: u32,
    /// Trial time cap, seconds.
    max_time: f64,
    stop: StopFile,
    /// Source files (`.fcm`, `.world`), relative to the experiment file.
    sources: Vec<String>,
    #[serde(default)]
    defaults: ConditionFile,
    conditions: Vec<ConditionFile>,
    #[serde(default)]
    comparisons: Vec<ComparisonFile>,
    #[serde(default)]
    correlations: Vec<CorrelationFile>,
    #[serde(default)]
    plots: Vec<PlotFile>,
    #[serde(default)]
    sweeps: Vec<SweepFile>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
enum StopFile {
    FirstFound,
    AllFound,
    Aggregated(u32),
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConditionFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    graph: Option<String>,
    #[serde(default)]
    world: Option<String>,
    #[serde(default)]
    layout: Option<String>,
    /// `Inherit` (the default) takes the value from `defaults`.
    #[serde(default)]
    knowledge: KnowledgeFile,
    #[serde(default)]
    robots: Option<u32>,
    #[serde(default)]
    start: Option<String>,
    #[serde(default)]
    stop: Option<StopFile>,
    #[serde(default)]
    max_time: Option<f64>,
    #[serde(default)]
    overrides: BTreeMap<String, OverrideFile>,
}

/// An override value: a plain number (dimensionless, or SI for `sim.` paths) or a quantity
/// with its unit as text (`"-0.4 m/s"`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
enum OverrideFile {
    Number(f64),
    Text(String),
}

impl OverrideFile {
    fn text(&self) -> String {
        match self {
            OverrideFile::Number(v) => format!("{v}"),
            OverrideFile::Text(t) => t.trim().to_string(),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
enum KnowledgeFile {
    #[default]
    #[serde(skip)]
    Inherit,
    None,
    Prior(String),
    Randomised(String),
    Learned(String),
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub enum Measure {
    SearchTime,
    LearningTime,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub enum RankSel {
    First,
    Middle,
    Last,
    Every,
    Rank(u32),
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub enum Alternative {
    /// a's values tend to be smaller than b's.
    Less,
    /// a's values tend to be larger than b's.
    Greater,
    TwoSided,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub enum TestKind {
    MannWhitney,
    ATest,
    TTest,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ComparisonFile {
    a: String,
    b: String,
    #[serde(default = "default_measure")]
    measure: Measure,
    #[serde(default = "default_ranks")]
    ranks: Vec<RankSel>,
    /// Compare every rank of `a` against this one rank of `b` (e.g. the last robot of a swarm
    /// against a single robot); by default `b` uses the same rank as `a`.
    #[serde(default)]
    b_rank: Option<RankSel>,
    #[serde(default = "default_alternative")]
    alternative: Alternative,
    #[serde(default = "default_tests")]
    tests: Vec<TestKind>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub enum CorrelationKind {
    Pearson,
    Spearman,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CorrelationFile {
    condition: String,
    #[serde(default = "default_x")]
    x: Measure,
    #[serde(default = "default_measure")]
    y: Measure,
    #[serde(default = "default_every")]
    ranks: Vec<RankSel>,
    #[serde(default = "default_pearson")]
    method: CorrelationKind,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
enum PlotFile {
    /// Box plot of one measure at one rank, one box per condition.
    BoxPlot {
        #[serde(default)]
        title: Option<String>,
        conditions: Vec<String>,
        #[serde(default = "default_measure")]
        measure: Measure,
        #[serde(default = "default_first")]
        rank: RankSel,
        #[serde(default = "default_true")]
        log: bool,
    },
    /// Box plots of one condition's measure at every rank.
    RankBoxPlot {
        #[serde(default)]
        title: Option<String>,
        conditions: Vec<String>,
        #[serde(default = "default_measure")]
        measure: Measure,
        #[serde(default = "default_true")]
        log: bool,
    },
    /// Learning time against search time, every robot of the conditions.
    Scatter {
        #[serde(default)]
        title: Option<String>,
        conditions: Vec<String>,
        #[serde(default = "default_x")]
        x: Measure,
        #[serde(default = "default_measure")]
        y: Measure,
    },
    /// Per rank: the Pearson r of a correlation, or the difference of means of a comparison.
    RankLines {
        #[serde(default)]
        title: Option<String>,
        #[serde(default)]
        comparisons: Vec<usize>,
        #[serde(default)]
        correlations: Vec<usize>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
enum SweepFile {
    /// Latin-hypercube sample of parameters around a base condition; partial rank correlation
    /// of the median response with each parameter.
    Lhs {
        name: String,
        base: String,
        samples: u32,
        parameters: BTreeMap<String, (f64, f64)>,
        /// Unit of each parameter's values (`"m"`, `"m/s"`); dimensionless when absent.
        #[serde(default)]
        units: BTreeMap<String, String>,
        /// Parameters sampled as whole numbers (counts, such as a layout's landmark count);
        /// `robots` always is.
        #[serde(default)]
        whole: Vec<String>,
        #[serde(default = "default_measure")]
        measure: Measure,
        #[serde(default = "default_first")]
        rank: RankSel,
    },
    /// One-at-a-time robustness: each value of a parameter against the base condition (A-test).
    Robustness {
        name: String,
        base: String,
        parameter: String,
        values: Vec<f64>,
        /// Unit of the values (`"m"`, `"m/s"`); dimensionless when absent.
        #[serde(default)]
        unit: Option<String>,
        #[serde(default = "default_measure")]
        measure: Measure,
        #[serde(default = "default_first")]
        rank: RankSel,
    },
    /// Aleatory analysis: how many trials make the median stable (A-test between subsample medians).
    Aleatory {
        name: String,
        condition: String,
        sizes: Vec<u32>,
        #[serde(default = "default_subsamples")]
        subsamples: u32,
        #[serde(default = "default_measure")]
        measure: Measure,
        #[serde(default = "default_first")]
        rank: RankSel,
    },
}

fn default_measure() -> Measure {
    Measure::SearchTime
}
fn default_x() -> Measure {
    Measure::LearningTime
}
fn default_ranks() -> Vec<RankSel> {
    vec![RankSel::First, RankSel::Middle, RankSel::Last]
}
fn default_every() -> Vec<RankSel> {
    vec![RankSel::Every]
}
fn default_first() -> RankSel {
    RankSel::First
}
fn default_alternative() -> Alternative {
    Alternative::TwoSided
}
fn default_tests() -> Vec<TestKind> {
    vec![TestKind::MannWhitney, TestKind::ATest, TestKind::TTest]
}
fn default_pearson() -> CorrelationKind {
    CorrelationKind::Pearson
}
fn default_true() -> bool {
    true
}
fn default_subsamples() -> u32 {
    20
}

// ---------------------------------------------------------------------------------------------
// The validated experiment (what the runner and the report use).

/// When a trial ends (besides the time cap).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The first robot finds the target.
    FirstFound,
    /// Every robot has found the target.
    AllFound,
    /// At least k robots are on the target at once.
    Aggregated(u32),
}

/// The knowledge a condition runs with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KnowledgeChoice {
    None,
    /// A prior table by name.
    Prior(String),
    /// A table with generated (`uniform`) entries, drawn per trial.
    Randomised(String),
    /// The learning model by name.
    Learned(String),
}

impl KnowledgeChoice {
    /// The table name, if any.
    pub fn table(&self) -> Option<&str> {
        match self {
            KnowledgeChoice::None => None,
            KnowledgeChoice::Prior(n)
            | KnowledgeChoice::Randomised(n)
            | KnowledgeChoice::Learned(n) => Some(n),
        }
    }
}

/// One experimental condition, fully specified.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub name: String,
    pub graph: String,
    pub world: String,
    pub layout: Option<String>,
    pub knowledge: KnowledgeChoice,
    pub robots: u32,
    /// Room to start in instead of the world's start region.
    pub start: Option<String>,
    pub stop: Stop,
    /// Time cap in ticks.
    pub max_ticks: u64,
    /// Parameter overrides by path, SI units. Paths starting with `sim.` address simulator
    /// parameters; the others address constants and template parameters of the sources.
    pub overrides: BTreeMap<String, String>,
    /// Span of the condition's name in the experiment file (for diagnostics).
    pub span: Span,
}

/// Which robots of a trial a comparison looks at, once a condition's swarm size is known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Rank {
    First,
    Middle,
    Last,
    /// 1-based rank.
    Nth(u32),
}

impl Rank {
    /// The 1-based rank in a swarm of `robots`.
    pub fn index(self, robots: u32) -> u32 {
        match self {
            Rank::First => 1,
            Rank::Middle => robots.div_ceil(2).max(1),
            Rank::Last => robots,
            Rank::Nth(k) => k,
        }
    }
    pub fn label(self) -> String {
        match self {
            Rank::First => "first".into(),
            Rank::Middle => "middle".into(),
            Rank::Last => "last".into(),
            Rank::Nth(k) => k.to_string(),
        }
    }
}

/// Expands rank selectors for swarms of sizes `na` and `nb` (ranks beyond the smaller swarm are dropped).
fn expand_ranks(sel: &[RankSel], na: u32, nb: u32) -> Vec<Rank> {
    let mut out = BTreeSet::new();
    for s in sel {
        match *s {
            RankSel::First => {
                out.insert(Rank::First);
            }
            RankSel::Middle => {
                out.insert(Rank::Middle);
            }
            RankSel::Last => {
                out.insert(Rank::Last);
            }
            RankSel::Rank(k) => {
                out.insert(Rank::Nth(k));
            }
            RankSel::Every => {
                for k in 1..=na.min(nb) {
                    out.insert(Rank::Nth(k));
                }
            }
        }
    }
    out.into_iter().collect()
}

#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub a: usize,
    pub b: usize,
    pub measure: Measure,
    pub ranks: Vec<Rank>,
    /// The fixed rank of `b`, when it differs from `a`'s.
    pub b_rank: Option<Rank>,
    pub alternative: Alternative,
    pub tests: Vec<TestKind>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Correlation {
    pub condition: usize,
    pub x: Measure,
    pub y: Measure,
    pub ranks: Vec<Rank>,
    pub method: CorrelationKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Plot {
    BoxPlot {
        title: String,
        conditions: Vec<usize>,
        measure: Measure,
        rank: Rank,
        log: bool,
    },
    RankBoxPlot {
        title: String,
        conditions: Vec<usize>,
        measure: Measure,
        log: bool,
    },
    Scatter {
        title: String,
        conditions: Vec<usize>,
        x: Measure,
        y: Measure,
    },
    RankLines {
        title: String,
        comparisons: Vec<usize>,
        correlations: Vec<usize>,
    },
}

/// A sweep's analysis over the conditions it generated.
#[derive(Debug, Clone, PartialEq)]
pub enum Sweep {
    Lhs {
        name: String,
        base: usize,
        parameters: Vec<(String, f64, f64)>,
        /// Generated conditions, with the sampled value of each parameter (same order).
        points: Vec<(usize, Vec<f64>)>,
        measure: Measure,
        rank: Rank,
    },
    Robustness {
        name: String,
        base: usize,
        parameter: String,
        /// Generated conditions, one per value.
        points: Vec<(usize, f64)>,
        measure: Measure,
        rank: Rank,
    },
    Aleatory {
        name: String,
        condition: usize,
        sizes: Vec<u32>,
        subsamples: u32,
        measure: Measure,
        rank: Rank,
    },
}

/// A validated experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub name: String,
    pub description: String,
    pub seed: u64,
    pub trials: u32,
    pub sources: Vec<String>,
    pub conditions: Vec<Condition>,
    pub comparisons: Vec<Comparison>,
    pub correlations: Vec<Correlation>,
    pub plots: Vec<Plot>,
    pub sweeps: Vec<Sweep>,
}

impl Experiment {
    /// The index of the condition with this name.
    pub fn condition(&self, name: &str) -> Option<usize> {
        self.conditions.iter().position(|c| c.name == name)
    }
}

/// Human name of a measure, with its unit.
pub fn measure_label(m: Measure) -> &'static str {
    match m {
        Measure::SearchTime => "search time (s)",
        Measure::LearningTime => "learning time (s)",
    }
}

/// Largest swarm of a condition (and of a sweep's `robots` range). Beyond it, ranks,
/// per-robot buffers and trials grow without a useful bound (`robots: 4294967295` made the
/// loader enumerate four billion ranks; found by `tests/fuzz.rs`).
pub const MAX_ROBOTS: u32 = 10_000;

/// Most samples of an LHS sweep: each is a condition of its own (`samples: 4294967295`
/// asked the Latin hypercube for 100 GB; found by `tests/fuzz.rs`).
pub const MAX_SAMPLES: u32 = 10_000;

/// FNV-1a of a string: the stable id of a condition name in seed derivation.
pub fn fnv(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"Experiment(
    name: "demo",
    seed: 7,
    trials: 4,
    max_time: 300,
    stop: AllFound,
    sources: ["../graphs/semantic_search.fcm", "../worlds/four_rooms.world"],
    defaults: (graph: "semantic_search", world: "four_rooms", layout: "one_to_one", robots: 1),
    conditions: [
        (name: "prior", knowledge: Prior("prior")),
        (name: "none", knowledge: None, overrides: {"avoid.w": "-0.4 m/s"}),
    ],
    comparisons: [(a: "prior", b: "none", alternative: Less)],
)"#;

    #[track_caller]
    fn messages(src: &str) -> Vec<(&'static str, String)> {
        let (_, diags) = parse_experiment(FileId(0), src);
        diags.into_iter().map(|d| (d.code, d.message)).collect()
    }

    #[test]
    fn good_file_lowers() {
        let (exp, diags) = parse_experiment(FileId(0), GOOD);
        assert!(diags.is_empty(), "{diags:?}");
        let exp = exp.unwrap();
        assert_eq!(exp.conditions.len(), 2);
        assert_eq!(exp.conditions[1].knowledge, KnowledgeChoice::None);
        assert_eq!(
            exp.conditions[0].knowledge,
            KnowledgeChoice::Prior("prior".into())
        );
        assert_eq!(exp.conditions[1].overrides["avoid.w"], "-0.4 m/s");
        assert_eq!(exp.conditions[0].max_ticks, 3000);
        assert_eq!(
            exp.comparisons[0].ranks,
            vec![Rank::First, Rank::Middle, Rank::Last]
        );
    }

    #[test]
    fn bad_inputs_are_diagnostics() {
        let zero = GOOD.replace("trials: 4", "trials: 0");
        assert!(
            messages(&zero)
                .iter()
                .any(|(_, m)| m.contains("at least one trial"))
        );
        let huge = GOOD.replace("robots: 1", "robots: 4294967295");
        assert!(
            messages(&huge)
                .iter()
                .any(|(_, m)| m.contains("more than 10000")),
            "{:?}",
            messages(&huge)
        );
        let swarm0 = GOOD.replace("robots: 1", "robots: 0");
        assert!(
            messages(&swarm0)
                .iter()
                .any(|(_, m)| m.contains("swarm of 0"))
        );
        let unknown = GOOD.replace("b: \"none\"", "b: \"nonee\"");
        let c = messages(&unknown);
        assert!(
            c.iter().any(|(_, m)| m == "unknown condition `nonee`"),
            "{c:?}"
        );
        let field = GOOD.replace("seed: 7", "seed: 7, colour: 3");
        assert_eq!(messages(&field)[0].0, "experiment-syntax");
        let ty = GOOD.replace("trials: 4", "trials: \"four\"");
        assert_eq!(messages(&ty)[0].0, "experiment-syntax");
        for bad in ["2.5", "2e3", "-1"] {
            let frac = GOOD.replace("trials: 4", &format!("trials: {bad}"));
            let (_, diags) = parse_experiment(FileId(0), &frac);
            let d = &diags[0];
            assert_eq!(
                d.message,
                format!("`trials` must be a whole number, found `{bad}`")
            );
            let span = d.primary.span;
            assert_eq!(&frac[span.start as usize..span.end as usize], bad);
        }
    }

    #[test]
    fn diagnostics_point_at_the_problem() {
        let unknown = GOOD.replace("b: \"none\"", "b: \"nonee\"");
        let (_, diags) = parse_experiment(FileId(0), &unknown);
        let span = diags[0].primary.span;
        assert_eq!(
            &unknown[span.start as usize..span.end as usize],
            "\"nonee\""
        );
        assert_eq!(diags[0].help.as_deref(), Some("did you mean `none`?"));
    }

    #[test]
    fn sweeps_expand_into_conditions() {
        let src = GOOD.replace(
            "comparisons:",
            r#"sweeps: [
        Lhs(name: "lhs", base: "prior", samples: 5, parameters: {"avoid.w": (-0.8, -0.2), "robots": (1, 10)}),
        Robustness(name: "oat", base: "prior", parameter: "avoid.w", values: [-0.3, -0.7], unit: "m/s"),
    ],
    comparisons:"#,
        );
        let (exp, diags) = parse_experiment(FileId(0), &src);
        assert!(diags.is_empty(), "{diags:?}");
        let exp = exp.unwrap();
        assert_eq!(exp.conditions.len(), 2 + 5 + 2);
        assert_eq!(exp.conditions[2].name, "lhs/0");
        assert_eq!(exp.conditions[8].overrides["avoid.w"], "-0.7 m/s");
        let Sweep::Lhs { points, .. } = &exp.sweeps[0] else {
            panic!("not an lhs sweep")
        };
        for (ci, values) in points {
            assert!((-0.8..=-0.2).contains(&values[0]));
            assert_eq!(values[1].fract(), 0.0);
            assert_eq!(exp.conditions[*ci].robots, values[1] as u32);
        }
    }

    #[test]
    fn whole_number_sweep_parameters() {
        let with = |sweep: &str| {
            GOOD.replace(
                "comparisons:",
                &format!("sweeps: [{sweep}],\n    comparisons:"),
            )
        };
        let src = with(
            r#"Lhs(name: "lhs", base: "prior", samples: 6, parameters: {"n": (0, 32), "side": (7, 20)}, units: {"side": "m"}, whole: ["n"])"#,
        );
        let (exp, diags) = parse_experiment(FileId(0), &src);
        assert!(diags.is_empty(), "{diags:?}");
        let exp = exp.unwrap();
        for c in &exp.conditions[2..] {
            let n: f64 = c.overrides["n"].parse().unwrap();
            assert_eq!(n.fract(), 0.0, "{}", c.overrides["n"]);
            assert!(c.overrides["side"].ends_with(" m"));
        }
        let bad = messages(&with(
            r#"Lhs(name: "lhs", base: "prior", samples: 6, parameters: {"n": (0.5, 32)}, whole: ["n"])"#,
        ));
        assert!(
            bad.iter().any(|(_, m)| m.contains("whole-number ends")),
            "{bad:?}"
        );
        let bad = messages(&with(
            r#"Lhs(name: "lhs", base: "prior", samples: 6, parameters: {"n": (0, 32)}, whole: ["m"])"#,
        ));
        assert!(
            bad.iter()
                .any(|(_, m)| m.contains("`m` is listed in `whole`")),
            "{bad:?}"
        );
        let bad = messages(&with(
            r#"Lhs(name: "lhs", base: "prior", samples: 6, parameters: {"robots": (0, 4)})"#,
        ));
        assert!(
            bad.iter().any(|(_, m)| m.contains("at least 1 robot")),
            "{bad:?}"
        );
    }
}
