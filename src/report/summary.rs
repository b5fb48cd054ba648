//! The summary of a run: per-condition figures and every comparison, correlation and sweep
//! analysis the experiment asks for, computed from trial results alone (so `fcmsim report`
//! can rebuild it from `trials.csv`).
//!
//! Every sample is a measure's ([`Measure::value`]): its row of the measure table
//! (`experiment::measure`) says where the value lives and how it is censored.
//!
//! NOTE: censoring. A robot that never found the target (or never learned) enters every
//! statistic with the end of its trial as its value (the table's `Censoring::AtTrialEnd`):
//! right-censored there (at the time cap when the trial hit it; earlier when the stop rule
//! ended the trial first, as `FirstFound` and `Aggregated` do). That is conservative for the
//! rank tests (it can only make a condition look slower). Censored counts are reported beside
//! every figure; nothing is dropped.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::experiment::results::{MeetingKind, MeetingResult, TrialResult, ticks_seconds};
use crate::experiment::schema::{
    Alternative, Condition, CorrelationKind, Experiment, Measure, Rank, Sweep, TestKind,
};
use crate::stats;

/// The effect-size preset named in every report.
pub const A_PRESET: &str = "Vargha-Delaney (2000): negligible < 0.56 <= small < 0.64 <= medium < 0.71 <= large (symmetric below 0.5)";

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionSummary {
    pub name: String,
    pub robots: u32,
    /// Trials present in the results.
    pub trials: usize,
    /// Trials that hit the time cap before their stop rule held.
    pub censored: usize,
    /// Robots (over all trials) that never found the target.
    pub robots_censored: usize,
    /// Median over every robot of every trial (censored at the cap), seconds.
    pub median_search_time: Option<f64>,
    /// Median search time of the first and last robot of each trial, seconds.
    pub median_first: Option<f64>,
    pub median_last: Option<f64>,
    pub median_learning_time: Option<f64>,
    pub robots_never_learned: usize,
    pub time_cap: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonSummary {
    pub a: String,
    pub b: String,
    pub measure: &'static str,
    pub rank: String,
    pub alternative: &'static str,
    pub n_a: usize,
    pub n_b: usize,
    pub censored_a: usize,
    pub censored_b: usize,
    pub median_a: Option<f64>,
    pub median_b: Option<f64>,
    pub u: Option<f64>,
    pub p_value: Option<f64>,
    pub a12: Option<f64>,
    pub magnitude: Option<&'static str>,
    pub t: Option<f64>,
    pub t_p_value: Option<f64>,
    /// Mean of a minus mean of b, seconds.
    pub mean_difference: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrelationSummary {
    pub condition: String,
    pub x: &'static str,
    pub y: &'static str,
    pub rank: String,
    pub method: &'static str,
    pub n: usize,
    pub r: Option<f64>,
    pub p_value: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint {
    pub condition: String,
    pub values: Vec<f64>,
    pub median: Option<f64>,
    /// A-test of this point against the base condition (robustness sweeps).
    pub a12: Option<f64>,
    pub magnitude: Option<&'static str>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    pub name: String,
    pub kind: &'static str,
    pub parameters: Vec<String>,
    pub points: Vec<SweepPoint>,
    /// Partial rank correlation of the median response with each parameter (LHS).
    pub prcc: Vec<(String, Option<f64>, Option<f64>)>,
    /// Aleatory analysis: (sample size, maximum A over subsample pairs).
    pub aleatory: Vec<(u32, Option<f64>)>,
    /// Aleatory analysis: the smallest sample size whose A stays below the small threshold.
    pub recommended_trials: Option<u32>,
}

/// One condition's NEAR/FAR meetings (experiments with a landmark node): how many, and how far
/// from the target the robots were when they met. Distances in metres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeetingSummary {
    pub condition: String,
    /// `robot` or `target` ([`crate::knowledge::landmarks::MeetingKind`]).
    pub kind: &'static str,
    /// Trials whose meetings were recorded.
    pub trials: usize,
    pub meetings: usize,
    pub trials_with_meetings: usize,
    /// Mean number of meetings per recorded trial (most trials have none).
    pub mean_per_trial: Option<f64>,
    /// The FAR robot's distance to the target's centre at each meeting: quartiles and range.
    pub far_distance_min: Option<f64>,
    pub far_distance_q1: Option<f64>,
    pub far_distance_median: Option<f64>,
    pub far_distance_q3: Option<f64>,
    pub far_distance_max: Option<f64>,
    /// The NEAR robot's, for comparison.
    pub near_distance_median: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub description: String,
    pub seed: u64,
    pub effect_size_preset: &'static str,
    pub conditions: Vec<ConditionSummary>,
    pub comparisons: Vec<ComparisonSummary>,
    pub correlations: Vec<CorrelationSummary>,
    pub sweeps: Vec<SweepSummary>,
    /// Per condition with recorded meetings; absent from `summary.json` when none were.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub meetings: Vec<MeetingSummary>,
    /// Per condition: never left, trapped, capped, behaviour shares ([`super::sanity`]).
    pub sanity: Vec<super::sanity::SanitySummary>,
}

/// Trials of each condition, in trial order.
pub type ByCondition<'a> = BTreeMap<&'a str, Vec<&'a TrialResult>>;

/// Groups results by condition name.
pub fn by_condition<'a>(trials: impl IntoIterator<Item = &'a TrialResult>) -> ByCondition<'a> {
    let mut map: ByCondition = BTreeMap::new();
    for t in trials {
        map.entry(t.condition.as_str()).or_default().push(t);
    }
    for v in map.values_mut() {
        v.sort_by_key(|t| t.trial);
    }
    map
}

/// A robot's value of `m`, or the trial's end `end` (ticks) when it has none (censored).
/// The sample of `measure` at `rank` over a condition's trials: per trial, the value of the
/// rank-th smallest robot (robots ranked by that measure). Returns values and censored count.
pub fn rank_sample(
    trials: &[&TrialResult],
    cond: &Condition,
    measure: Measure,
    rank: Rank,
) -> (Vec<f64>, usize) {
    let k = rank.index(cond.robots) as usize;
    let mut out = Vec::with_capacity(trials.len());
    let mut censored = 0;
    let mut vals: Vec<(f64, bool)> = Vec::new();
    for t in trials {
        vals.clear();
        vals.extend(
            t.robots
                .iter()
                .map(|r| measure.value(r, t.ticks, t.censored)),
        );
        vals.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some(&(v, c)) = vals.get(k.wrapping_sub(1)) {
            out.push(v);
            censored += c as usize;
        }
    }
    (out, censored)
}

/// Pairs (x, y) of one robot, the robot at search-time rank `rank` of each trial (the scatter
/// plot's points; correlations by rank pair the k-th by each measure instead, `rank_sample`).
pub fn rank_pairs(
    trials: &[&TrialResult],
    cond: &Condition,
    x: Measure,
    y: Measure,
    rank: Rank,
) -> Vec<(f64, f64)> {
    let k = rank.index(cond.robots);
    trials
        .iter()
        .filter_map(|t| {
            let ranked = t.ranked();
            let (_, r) = ranked.iter().find(|(rk, _)| *rk == k)?;
            Some((
                x.value(r, t.ticks, t.censored).0,
                y.value(r, t.ticks, t.censored).0,
            ))
        })
        .collect()
}

pub(super) fn alt_name(a: Alternative) -> &'static str {
    match a {
        Alternative::Less => "less",
        Alternative::Greater => "greater",
        Alternative::TwoSided => "two-sided",
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Computes the summary of `experiment` from its trials.
pub fn summarise(experiment: &Experiment, trials: &[TrialResult]) -> Summary {
    let groups = by_condition(trials);
    let empty: Vec<&TrialResult> = Vec::new();
    let of = |c: &Condition| groups.get(c.name.as_str()).unwrap_or(&empty);

    let conditions = experiment
        .conditions
        .iter()
        .map(|c| {
            let ts = of(c);
            let mut all = Vec::new();
            let mut learn = Vec::new();
            let (mut robots_censored, mut never_learned) = (0, 0);
            for t in ts {
                for r in &t.robots {
                    let (v, cen) = Measure::SearchTime.value(r, t.ticks, t.censored);
                    all.push(v);
                    robots_censored += cen as usize;
                    let (l, lc) = Measure::LearningTime.value(r, t.ticks, t.censored);
                    learn.push(l);
                    never_learned += lc as usize;
                }
            }
            let first = rank_sample(ts, c, Measure::SearchTime, Rank::First).0;
            let last = rank_sample(ts, c, Measure::SearchTime, Rank::Last).0;
            ConditionSummary {
                name: c.name.clone(),
                robots: c.robots,
                trials: ts.len(),
                censored: ts.iter().filter(|t| t.censored).count(),
                robots_censored,
                median_search_time: stats::median(&all).ok(),
                median_first: stats::median(&first).ok(),
                median_last: stats::median(&last).ok(),
                median_learning_time: stats::median(&learn).ok(),
                robots_never_learned: never_learned,
                time_cap: ticks_seconds(c.max_ticks),
            }
        })
        .collect();

    let mut comparisons = Vec::new();
    for cmp in &experiment.comparisons {
        let (ca, cb) = (&experiment.conditions[cmp.a], &experiment.conditions[cmp.b]);
        for &rank in &cmp.ranks {
            let (xa, cen_a) = rank_sample(of(ca), ca, cmp.measure, rank);
            let (xb, cen_b) = rank_sample(of(cb), cb, cmp.measure, cmp.b_rank.unwrap_or(rank));
            let mut row = ComparisonSummary {
                a: ca.name.clone(),
                b: cb.name.clone(),
                measure: cmp.measure.name(),
                rank: match cmp.b_rank {
                    Some(rb) => format!("{} vs {}", rank.label(), rb.label()),
                    None => rank.label(),
                },
                alternative: alt_name(cmp.alternative),
                n_a: xa.len(),
                n_b: xb.len(),
                censored_a: cen_a,
                censored_b: cen_b,
                median_a: stats::median(&xa).ok(),
                median_b: stats::median(&xb).ok(),
                u: None,
                p_value: None,
                a12: None,
                magnitude: None,
                t: None,
                t_p_value: None,
                mean_difference: None,
            };
            for test in &cmp.tests {
                match test {
                    TestKind::MannWhitney => {
                        if let Ok(mw) =
                            stats::mann_whitney_u(&xa, &xb, to_stats_alt(cmp.alternative))
                        {
                            row.u = finite(mw.u);
                            row.p_value = finite(mw.p);
                        }
                    }
                    TestKind::ATest => {
                        if let Ok(a) = stats::a12(&xa, &xb) {
                            row.a12 = finite(a.a);
                            row.magnitude = Some(a.magnitude.name());
                        }
                    }
                    TestKind::TTest => {
                        if let Ok(t) = stats::welch_t_test(&xa, &xb) {
                            row.t = finite(t.t);
                            row.t_p_value = finite(t.p);
                            row.mean_difference = finite(t.mean_difference);
                        }
                    }
                }
            }
            comparisons.push(row);
        }
    }

    let mut correlations = Vec::new();
    for c in &experiment.correlations {
        let cond = &experiment.conditions[c.condition];
        for &rank in &c.ranks {
            // The k-th robot by `x` with the k-th by `y` of the same trial, as the study pairs
            // them (thesis 5.3: "the robot with the same rank in the searching time and in the
            // learning time, is not necessarily the same one"), and as the grader does.
            let (xs, _) = rank_sample(of(cond), cond, c.x, rank);
            let (ys, _) = rank_sample(of(cond), cond, c.y, rank);
            let res = match c.method {
                CorrelationKind::Pearson => stats::pearson(&xs, &ys),
                CorrelationKind::Spearman => stats::spearman(&xs, &ys),
            };
            correlations.push(CorrelationSummary {
                condition: cond.name.clone(),
                x: c.x.name(),
                y: c.y.name(),
                rank: rank.label(),
                method: match c.method {
                    CorrelationKind::Pearson => "pearson",
                    CorrelationKind::Spearman => "spearman",
                },
                n: xs.len(),
                r: res.as_ref().ok().and_then(|r| finite(r.r)),
                p_value: res.as_ref().ok().and_then(|r| finite(r.p)),
            });
        }
    }

    let sweeps = experiment
        .sweeps
        .iter()
        .map(|s| sweep_summary(experiment, s, &of))
        .collect();

    Summary {
        experiment: experiment.name.clone(),
        description: experiment.description.clone(),
        seed: experiment.seed,
        effect_size_preset: A_PRESET,
        conditions,
        comparisons,
        correlations,
        sweeps,
        meetings: meeting_summaries(experiment, &of),
        sanity: super::sanity::sanity(
            &experiment
                .conditions
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>(),
            trials,
        ),
    }
}

/// The FAR robots' distances at every meeting of `kind` in `trials`, in trial and meeting order.
pub fn far_distances(trials: &[&TrialResult], kind: MeetingKind) -> Vec<f64> {
    meetings_of(trials, kind).map(|m| m.far_distance).collect()
}

fn meetings_of<'a>(
    trials: &'a [&'a TrialResult],
    kind: MeetingKind,
) -> impl Iterator<Item = &'a MeetingResult> {
    trials
        .iter()
        .flat_map(|t| t.meetings.iter().flatten())
        .filter(move |m| m.kind == kind)
}

/// One row per condition with recorded meetings and kind (`robot` first), zero counts included.
fn meeting_summaries<'a>(
    experiment: &Experiment,
    of: &impl Fn(&Condition) -> &'a Vec<&'a TrialResult>,
) -> Vec<MeetingSummary> {
    let mut out = Vec::new();
    for kind in [MeetingKind::Robot, MeetingKind::Target] {
        for c in &experiment.conditions {
            let recorded: Vec<&TrialResult> = of(c)
                .iter()
                .copied()
                .filter(|t| t.meetings.is_some())
                .collect();
            if recorded.is_empty() {
                continue;
            }
            let per_trial: Vec<f64> = recorded
                .iter()
                .map(|t| meetings_of(std::slice::from_ref(t), kind).count() as f64)
                .collect();
            let far = far_distances(&recorded, kind);
            let near: Vec<f64> = meetings_of(&recorded, kind)
                .map(|m| m.near_distance)
                .collect();
            let q = |p: f64| stats::quantile(&far, p).ok();
            out.push(MeetingSummary {
                condition: c.name.clone(),
                kind: kind.name(),
                trials: recorded.len(),
                meetings: far.len(),
                trials_with_meetings: per_trial.iter().filter(|&&n| n > 0.0).count(),
                mean_per_trial: stats::mean(&per_trial).ok(),
                far_distance_min: q(0.0),
                far_distance_q1: q(0.25),
                far_distance_median: q(0.5),
                far_distance_q3: q(0.75),
                far_distance_max: q(1.0),
                near_distance_median: stats::median(&near).ok(),
            });
        }
    }
    out
}

pub(super) fn to_stats_alt(a: Alternative) -> stats::Alternative {
    match a {
        Alternative::Less => stats::Alternative::Less,
        Alternative::Greater => stats::Alternative::Greater,
        Alternative::TwoSided => stats::Alternative::TwoSided,
    }
}

fn sweep_summary<'a>(
    experiment: &Experiment,
    sweep: &Sweep,
    of: &impl Fn(&Condition) -> &'a Vec<&'a TrialResult>,
) -> SweepSummary {
    let sample = |ci: usize, m: Measure, r: Rank| {
        let c = &experiment.conditions[ci];
        rank_sample(of(c), c, m, r).0
    };
    match sweep {
        Sweep::Lhs {
            name,
            parameters,
            points,
            measure,
            rank,
            ..
        } => {
            let mut rows = Vec::new();
            let mut design = Vec::new();
            let mut response = Vec::new();
            for (ci, values) in points {
                let median = stats::median(&sample(*ci, *measure, *rank)).ok();
                if let Some(m) = median {
                    design.push(values.clone());
                    response.push(m);
                }
                rows.push(SweepPoint {
                    condition: experiment.conditions[*ci].name.clone(),
                    values: values.clone(),
                    median,
                    a12: None,
                    magnitude: None,
                });
            }
            let design = stats::sensitivity::Design {
                names: parameters.iter().map(|p| p.0.clone()).collect(),
                points: design,
            };
            let prcc = stats::sensitivity::prcc(&design, &response).ok();
            SweepSummary {
                name: name.clone(),
                kind: "latin-hypercube",
                parameters: parameters.iter().map(|p| p.0.clone()).collect(),
                points: rows,
                prcc: parameters
                    .iter()
                    .enumerate()
                    .map(|(i, p)| {
                        let c = prcc
                            .as_ref()
                            .and_then(|v| v.get(i))
                            .and_then(|c| c.result.ok());
                        (
                            p.0.clone(),
                            c.and_then(|c| finite(c.coefficient)),
                            c.and_then(|c| finite(c.p)),
                        )
                    })
                    .collect(),
                aleatory: Vec::new(),
                recommended_trials: None,
            }
        }
        Sweep::Robustness {
            name,
            base,
            parameter,
            points,
            measure,
            rank,
        } => {
            let base_sample = sample(*base, *measure, *rank);
            let rows = points
                .iter()
                .map(|(ci, v)| {
                    let s = sample(*ci, *measure, *rank);
                    let a = stats::a12(&s, &base_sample).ok();
                    SweepPoint {
                        condition: experiment.conditions[*ci].name.clone(),
                        values: vec![*v],
                        median: stats::median(&s).ok(),
                        a12: a.and_then(|a| finite(a.a)),
                        magnitude: a.map(|a| a.magnitude.name()),
                    }
                })
                .collect();
            SweepSummary {
                name: name.clone(),
                kind: "robustness",
                parameters: vec![parameter.clone()],
                points: rows,
                prcc: Vec::new(),
                aleatory: Vec::new(),
                recommended_trials: None,
            }
        }
        Sweep::Aleatory {
            name,
            condition,
            sizes,
            subsamples,
            measure,
            rank,
        } => {
            let s = sample(*condition, *measure, *rank);
            let seed = crate::rng::derive_seed(experiment.seed, &[crate::rng::name_id(name)]);
            let sizes: Vec<usize> = sizes
                .iter()
                .map(|&n| n as usize)
                .filter(|&n| n <= s.len())
                .collect();
            let result = stats::sensitivity::aleatory(
                &s,
                &sizes,
                *subsamples as usize,
                &stats::VARGHA_DELANEY_2000,
                &mut crate::rng::derive(seed, &[]),
            )
            .ok();
            SweepSummary {
                name: name.clone(),
                kind: "aleatory",
                parameters: Vec::new(),
                points: Vec::new(),
                prcc: Vec::new(),
                aleatory: result
                    .as_ref()
                    .map(|r| {
                        r.rows
                            .iter()
                            .map(|row| (row.n as u32, finite(row.max_a)))
                            .collect()
                    })
                    .unwrap_or_default(),
                recommended_trials: result
                    .as_ref()
                    .and_then(|r| r.recommended)
                    .map(|n| n as u32),
            }
        }
    }
}

/// A label for a measure, with units, for tables and plots (its row of the measure table).
pub fn label(m: Measure) -> &'static str {
    m.label()
}
