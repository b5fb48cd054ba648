//! The study's published findings an experiment file carries (`published: [...]`): the schema
//! users write and the validated claims `report::grade` grades a run against.
//!
//! A claim states what the study printed (its comparison, the p-value, the Vargha-Delaney A
//! as printed and which way that A points, or a stated shape), never what fcmsim measured:
//! the grader computes fcmsim's side from the trials.

use serde::Deserialize;

use super::{Alternative, Measure, Rank, RankSel};
use crate::stats::Magnitude;

// ---------------------------------------------------------------------------------------------
// The file schema.

/// A published p-value as printed: `Below(0.001)` for "p < 0.001", `Is(0.032)`, `Above(0.05)`
/// for "p > 0.05".
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum PValue {
    Below(f64),
    Is(f64),
    Above(f64),
}

impl PValue {
    /// Whether the study's result is significant at `alpha`; `None` when the printed bound
    /// does not say (`Below(0.1)` or `Above(0.01)` at 0.05).
    pub fn significant(self, alpha: f64) -> Option<bool> {
        match self {
            PValue::Below(x) if x <= alpha => Some(true),
            PValue::Is(x) => Some(x < alpha),
            PValue::Above(x) if x >= alpha => Some(false),
            _ => None,
        }
    }
    /// As printed: `< 0.001`, `0.032`, `> 0.05`.
    pub fn text(self) -> String {
        // `1.5e-15`, not `0.0000000000000015`.
        let n = |x: f64| {
            if x != 0.0 && x < 1e-4 {
                format!("{x:e}")
            } else {
                format!("{x}")
            }
        };
        match self {
            PValue::Below(x) => format!("< {}", n(x)),
            PValue::Is(x) => n(x),
            PValue::Above(x) => format!("> {}", n(x)),
        }
    }
    fn value(self) -> f64 {
        match self {
            PValue::Below(x) | PValue::Is(x) | PValue::Above(x) => x,
        }
    }
}

/// Which probability a printed A is: `AOverB` is P(a > b) (+ half the ties), the A12 of
/// fcmsim's reports; `BOverA` is P(b > a). The thesis prints either, row by row.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub enum AOrientation {
    AOverB,
    BOverA,
}

/// A magnitude class as printed, where the study gives a class and no value.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub enum ClassFile {
    Negligible,
    Small,
    Medium,
    Large,
}

impl ClassFile {
    fn magnitude(self) -> Magnitude {
        match self {
            ClassFile::Negligible => Magnitude::Negligible,
            ClassFile::Small => Magnitude::Small,
            ClassFile::Medium => Magnitude::Medium,
            ClassFile::Large => Magnitude::Large,
        }
    }
}

/// One row of a per-rank table: a run of ranks with the same printed figures.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RankRowFile {
    /// First and last rank (1-based, inclusive).
    pub(super) ranks: (u32, u32),
    pub(super) p: PValue,
    #[serde(default)]
    pub(super) a12: Option<f64>,
    #[serde(default)]
    pub(super) class: Option<ClassFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) enum ClaimFile {
    /// One two-sample comparison at one rank.
    Compare {
        claim: String,
        source: String,
        a: String,
        b: String,
        /// The experiment whose run holds `b` when this one does not (graded with `fcmsim
        /// grade` over both run folders).
        #[serde(default)]
        b_from: Option<String>,
        #[serde(default = "super::default_measure")]
        measure: Measure,
        #[serde(default = "super::default_first")]
        rank: RankSel,
        #[serde(default)]
        b_rank: Option<RankSel>,
        alternative: Alternative,
        p: PValue,
        #[serde(default)]
        a12: Option<f64>,
        #[serde(default)]
        class: Option<ClassFile>,
        #[serde(default = "default_orientation")]
        a12_of: AOrientation,
        #[serde(default)]
        lower: Option<String>,
    },
    /// A per-rank table: every listed rank compared; reproduced when `share` of them are.
    PerRank {
        claim: String,
        source: String,
        a: String,
        b: String,
        #[serde(default = "super::default_measure")]
        measure: Measure,
        alternative: Alternative,
        #[serde(default = "default_orientation")]
        a12_of: AOrientation,
        #[serde(default)]
        lower: Option<String>,
        #[serde(default = "default_share")]
        share: f64,
        rows: Vec<RankRowFile>,
    },
    /// The shape of Pearson r between two measures by rank (thesis 5.3), over swarms listed
    /// from the smallest to the largest.
    CorrelationShape {
        claim: String,
        source: String,
        conditions: Vec<String>,
        #[serde(default = "super::default_x")]
        x: Measure,
        #[serde(default = "super::default_measure")]
        y: Measure,
        /// The highest r within the first quarter of the ranks is at least this.
        early: f64,
        /// The last rank's r is at least this much below that peak.
        drop: f64,
        /// Every rank's r is significant at 0.05.
        #[serde(default)]
        significant: bool,
    },
    /// The advantage of `a` over `b` by rank (thesis 6.2.4) shrinks from pair to pair.
    AdvantageShape {
        claim: String,
        source: String,
        pairs: Vec<(String, String)>,
        #[serde(default = "super::default_measure")]
        measure: Measure,
    },
    /// The FAR robot's distance to the target at NEAR/FAR meetings (appendix A 6.6).
    MeetingDistance {
        claim: String,
        source: String,
        conditions: Vec<String>,
        /// Metres, inclusive.
        range: (f64, f64),
        /// The least share of meetings within `range`.
        share: f64,
    },
}

fn default_orientation() -> AOrientation {
    AOrientation::AOverB
}
fn default_share() -> f64 {
    0.8
}

impl ClaimFile {
    pub(super) fn claim(&self) -> &str {
        match self {
            ClaimFile::Compare { claim, .. }
            | ClaimFile::PerRank { claim, .. }
            | ClaimFile::CorrelationShape { claim, .. }
            | ClaimFile::AdvantageShape { claim, .. }
            | ClaimFile::MeetingDistance { claim, .. } => claim,
        }
    }
    pub(super) fn source(&self) -> &str {
        match self {
            ClaimFile::Compare { source, .. }
            | ClaimFile::PerRank { source, .. }
            | ClaimFile::CorrelationShape { source, .. }
            | ClaimFile::AdvantageShape { source, .. }
            | ClaimFile::MeetingDistance { source, .. } => source,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The validated claims.

/// Which side of a comparison the study found lower (shorter times).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    A,
    B,
}

/// A condition a claim compares: one of this experiment's, or (`from`) of another's run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CondRef {
    pub name: String,
    /// The experiment whose run holds the condition; `None` for this experiment.
    pub from: Option<String>,
}

/// What the study printed for one comparison, and the test fcmsim runs to match it.
#[derive(Debug, Clone, PartialEq)]
pub struct Published {
    pub p: PValue,
    /// The printed A, re-oriented as P(a > b) (fcmsim's A12 of a against b).
    pub a12: Option<f64>,
    /// The printed A as printed, and its orientation.
    pub printed_a12: Option<(f64, AOrientation)>,
    /// The class to grade against: of the printed A by the study's thresholds, else as
    /// printed.
    pub class: Option<Magnitude>,
    /// The direction the study reports (`None`: it reports none).
    pub lower: Option<Side>,
}

impl Published {
    /// Whether the study's result is significant at 0.05.
    pub fn significant(&self) -> bool {
        self.p.significant(ALPHA).unwrap_or(false)
    }
}

/// The significance level of every verdict (thesis-results: "at alpha 0.05").
pub const ALPHA: f64 = 0.05;

/// One comparison of two conditions at one rank.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareSpec {
    pub a: CondRef,
    pub b: CondRef,
    pub measure: Measure,
    pub rank: Rank,
    pub b_rank: Option<Rank>,
    pub alternative: Alternative,
    pub published: Published,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ClaimKind {
    Compare(CompareSpec),
    /// One comparison per published rank; reproduced when at least `share` of them are.
    PerRank {
        ranks: Vec<CompareSpec>,
        share: f64,
    },
    CorrelationShape {
        /// By name, from the smallest swarm to the largest.
        conditions: Vec<String>,
        x: Measure,
        y: Measure,
        early: f64,
        drop: f64,
        significant: bool,
    },
    AdvantageShape {
        /// (a, b) by name: the advantage is b's mean minus a's.
        pairs: Vec<(String, String)>,
        measure: Measure,
    },
    MeetingDistance {
        conditions: Vec<String>,
        range: (f64, f64),
        share: f64,
    },
}

/// A published finding of the study, as an experiment file states it.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// What the study found, in words (`knowledge faster than none`).
    pub claim: String,
    /// Where the study prints it (`ch4.1`).
    pub source: String,
    pub kind: ClaimKind,
}

/// The validated figures of one published comparison.
/// Returns an error message when the printed figures contradict each other.
pub(super) fn published(
    p: PValue,
    a12: Option<f64>,
    class: Option<ClassFile>,
    a12_of: AOrientation,
    lower: Option<Side>,
) -> Result<Published, String> {
    if !(p.value().is_finite() && (0.0..=1.0).contains(&p.value())) {
        return Err(format!("the p-value {} is not a probability", p.value()));
    }
    if p.significant(ALPHA).is_none() {
        return Err(format!(
            "`{}` does not say whether p is below {ALPHA}",
            match p {
                PValue::Below(x) => format!("Below({x})"),
                PValue::Above(x) => format!("Above({x})"),
                PValue::Is(x) => format!("Is({x})"),
            }
        ));
    }
    if let Some(a) = a12
        && !(a.is_finite() && (0.0..=1.0).contains(&a))
    {
        return Err(format!("the A value {a} is not a probability"));
    }
    let oriented = a12.map(|a| match a12_of {
        AOrientation::AOverB => a,
        AOrientation::BOverA => 1.0 - a,
    });
    let from_a = oriented.and_then(|a| {
        if a < 0.5 {
            Some(Side::A)
        } else if a > 0.5 {
            Some(Side::B)
        } else {
            None
        }
    });
    if let (Some(d), Some(l)) = (from_a, lower)
        && d != l
    {
        return Err(
                "the printed A, as `a12_of` orients it, says the other condition is lower than `lower` does"
                    .into(),
            );
    }
    let significant = p.significant(ALPHA) == Some(true);
    // The direction: the printed A's where it has one; else `lower`, which a significant
    // result without a printed A must give.
    // A result neither significant nor with a printed A has no direction to grade.
    let lower = match (from_a, lower) {
        (Some(d), _) => Some(d),
        (None, Some(l)) if significant || a12.is_some() => Some(l),
        (None, None) if significant && a12.is_none() => {
            return Err("a significant result without a printed A needs `lower`".into());
        }
        (None, _) => None,
    };
    let class = match (oriented, class) {
        (Some(a), _) => Some(crate::stats::VARGHA_DELANEY_2000.classify(a)),
        (None, Some(c)) => Some(c.magnitude()),
        (None, None) => None,
    };
    Ok(Published {
        p,
        a12: oriented,
        printed_a12: a12.map(|a| (a, a12_of)),
        class,
        lower,
    })
}
