//! Old results against new ones: whether a change (to the simulator, a controller, the build)
//! left an experiment's results statistically the same (`fcmsim compare`, issue 29).
//!
//! Per condition, the report's outcome is compared: the search time of the first robot of each
//! trial (and of the last, in swarms), censored at the trial's end as every statistic of the
//! report censors it ([`super::summary`]), one value per trial so that the samples are
//! independent. The test is the two-sided Mann-Whitney U of [`crate::stats`] and the effect
//! size its Vargha-Delaney A12 = P(old > new) + ties / 2. A condition is **equivalent** when
//! `|A - 0.5| < a_margin` and `p > alpha` (defaults 0.06 and 0.01, issue 29's rule).
//!
//! The other per-robot columns of `trials.csv` (and the trial's time) are compared the same
//! way, per trial as the mean over its robots, in a second table; their verdicts are shown but
//! only the outcome's decide [`Comparison::all_equivalent`].

use std::collections::BTreeSet;
use std::fmt::Write;

use serde::Serialize;

use crate::experiment::measure::{COLUMNS, Column, Key, Scope};
use crate::experiment::results::{TrialResult, ticks_seconds};
use crate::experiment::schema::{Condition, Experiment, Measure, Rank};
use crate::report::escape::escape;
use crate::report::grade::p_text;
use crate::report::summary::{by_condition, rank_sample};
use crate::stats::{self, Alternative};

/// The equivalence rule: `|A - 0.5| < a_margin` and `p > alpha`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rule {
    pub a_margin: f64,
    pub alpha: f64,
}

/// Issue 29's rule: `|A - 0.5| < 0.06` and `p > 0.01`.
pub const DEFAULT_RULE: Rule = Rule {
    a_margin: 0.06,
    alpha: 0.01,
};

/// One side of a comparison: a run's experiment, trials, and how messages name its files.
#[derive(Debug, Clone, Copy)]
pub struct Side<'a> {
    pub experiment: &'a Experiment,
    pub trials: &'a [TrialResult],
    /// The run folder, as messages name it.
    pub dir: &'a str,
}

/// What the comparison of one sample concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Equivalent,
    NotEquivalent,
    /// The condition is in one run only, or a sample is empty: nothing to compare.
    NotCompared,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Equivalent => "equivalent",
            Verdict::NotEquivalent => "not equivalent",
            Verdict::NotCompared => "not compared",
        }
    }
}

/// One sample of one condition, old against new.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub experiment: String,
    pub condition: String,
    /// What was compared: `search time (s), first robot`, `distance (m), mean of robots`.
    pub sample: String,
    pub n_old: usize,
    pub n_new: usize,
    pub median_old: Option<f64>,
    pub median_new: Option<f64>,
    /// Values of the sample censored at their trial's end (the robot never found the target
    /// or never learned), old and new.
    pub censored_old: usize,
    pub censored_new: usize,
    /// Trials that hit their time cap, old and new.
    pub capped_old: usize,
    pub capped_new: usize,
    /// Two-sided Mann-Whitney U p-value.
    pub p: Option<f64>,
    /// A12(old, new) = P(old > new) + ties / 2.
    pub a12: Option<f64>,
    pub verdict: Verdict,
    /// Why not compared (empty otherwise).
    pub note: String,
}

/// The comparison of one pair of run folders.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub experiment: String,
    pub old: String,
    pub new: String,
    /// The report's outcome per condition.
    pub outcome: Vec<Row>,
    /// The other per-trial metrics per condition.
    pub metrics: Vec<Row>,
    /// What differs between the runs besides their results: conditions, seeds, trial counts.
    pub warnings: Vec<String>,
}

impl Comparison {
    /// Whether every outcome row is equivalent.
    pub fn all_equivalent(&self) -> bool {
        self.outcome
            .iter()
            .all(|r| r.verdict == Verdict::Equivalent)
    }
}

/// The ranks of the outcome compared in a condition of `robots`: the first robot, and in a
/// swarm the last too (the report's `median first` and `median last`).
fn ranks(robots: u32) -> &'static [Rank] {
    if robots > 1 {
        &[Rank::First, Rank::Last]
    } else {
        &[Rank::First]
    }
}

/// Compares `new` against `old` with `rule`.
pub fn compare(old: Side, new: Side, rule: Rule) -> Comparison {
    let mut warnings = Vec::new();
    let (eo, en) = (old.experiment, new.experiment);
    if eo.name != en.name {
        warnings.push(format!(
            "{}/experiment.ron is experiment `{}`, {}/experiment.ron is `{}`",
            old.dir, eo.name, new.dir, en.name
        ));
    }
    if eo.seed != en.seed {
        warnings.push(format!(
            "root seeds differ: {} in {}/experiment.ron, {} in {}/experiment.ron (the trials are other samples, not the same trials re-run)",
            eo.seed, old.dir, en.seed, new.dir
        ));
    }
    if eo.trials != en.trials {
        warnings.push(format!(
            "trials per condition differ: {} in {}/experiment.ron, {} in {}/experiment.ron",
            eo.trials, old.dir, en.trials, new.dir
        ));
    }
    let (go, gn) = (by_condition(old.trials), by_condition(new.trials));
    let empty: Vec<&TrialResult> = Vec::new();
    let mut names: Vec<&str> = eo.conditions.iter().map(|c| c.name.as_str()).collect();
    for c in &en.conditions {
        if !names.contains(&c.name.as_str()) {
            names.push(&c.name);
        }
    }
    let mut outcome = Vec::new();
    let mut metrics = Vec::new();
    for name in names {
        let (co, cn) = (
            eo.condition(name).map(|i| &eo.conditions[i]),
            en.condition(name).map(|i| &en.conditions[i]),
        );
        let (Some(co), Some(cn)) = (co, cn) else {
            let (has, lacks) = if co.is_some() {
                (old.dir, new.dir)
            } else {
                (new.dir, old.dir)
            };
            warnings.push(format!(
                "condition `{name}` is in {has}/experiment.ron but not in {lacks}/experiment.ron"
            ));
            outcome.push(missing(&eo.name, name, has));
            continue;
        };
        let (to, tn) = (
            go.get(name).unwrap_or(&empty),
            gn.get(name).unwrap_or(&empty),
        );
        pair_warnings(name, co, cn, to, tn, old.dir, new.dir, &mut warnings);
        let capped = (
            to.iter().filter(|t| t.censored).count(),
            tn.iter().filter(|t| t.censored).count(),
        );
        for &rank in ranks(co.robots.max(cn.robots)) {
            let (xo, so) = rank_sample(to, co, Measure::SearchTime, rank);
            let (xn, sn) = rank_sample(tn, cn, Measure::SearchTime, rank);
            let sample = format!("{}, {} robot", Measure::SearchTime.label(), rank.label());
            outcome.push(row(
                &eo.name,
                name,
                sample,
                (&xo, &xn),
                (so, sn),
                capped,
                rule,
            ));
        }
        // Search time is the outcome, above.
        for col in COLUMNS
            .iter()
            .filter(|c| c.measure != Some(Measure::SearchTime))
        {
            let Some(((xo, so), (xn, sn))) = per_trial(col, to).zip(per_trial(col, tn)) else {
                continue;
            };
            let how = if co.robots.max(cn.robots) > 1 && matches!(col.scope, Scope::Robot(_)) {
                ", mean of robots"
            } else {
                ""
            };
            metrics.push(row(
                &eo.name,
                name,
                format!("{}{how}", col.label),
                (&xo, &xn),
                (so, sn),
                capped,
                rule,
            ));
        }
    }
    Comparison {
        experiment: eo.name.clone(),
        old: old.dir.to_string(),
        new: new.dir.to_string(),
        outcome,
        metrics,
        warnings,
    }
}

/// A row for a condition that only one run has.
fn missing(experiment: &str, condition: &str, has: &str) -> Row {
    Row {
        experiment: experiment.to_string(),
        condition: condition.to_string(),
        sample: Measure::SearchTime.label().to_string(),
        n_old: 0,
        n_new: 0,
        median_old: None,
        median_new: None,
        censored_old: 0,
        censored_new: 0,
        capped_old: 0,
        capped_new: 0,
        p: None,
        a12: None,
        verdict: Verdict::NotCompared,
        note: format!("only in {has}"),
    }
}

/// What differs between a condition's two runs besides its results.
#[allow(clippy::too_many_arguments)]
fn pair_warnings(
    name: &str,
    co: &Condition,
    cn: &Condition,
    to: &[&TrialResult],
    tn: &[&TrialResult],
    old: &str,
    new: &str,
    warnings: &mut Vec<String>,
) {
    if co.robots != cn.robots {
        warnings.push(format!(
            "condition `{name}`: {} robots in {old}/experiment.ron, {} in {new}/experiment.ron",
            co.robots, cn.robots
        ));
    }
    if co.max_ticks != cn.max_ticks {
        warnings.push(format!(
            "condition `{name}`: time cap {} s in {old}/experiment.ron, {} s in {new}/experiment.ron",
            ticks_seconds(co.max_ticks),
            ticks_seconds(cn.max_ticks)
        ));
    }
    if to.len() != tn.len() {
        warnings.push(format!(
            "condition `{name}`: {} trials in {old}/trials.csv, {} in {new}/trials.csv",
            to.len(),
            tn.len()
        ));
    }
    let seeds = |ts: &[&TrialResult]| -> BTreeSet<(u32, u64)> {
        ts.iter().map(|t| (t.trial, t.seed)).collect()
    };
    let (so, sn) = (seeds(to), seeds(tn));
    let other: Vec<&(u32, u64)> = so
        .iter()
        .filter(|(trial, seed)| sn.iter().any(|(k, s)| k == trial && s != seed))
        .collect();
    if let Some((trial, _)) = other.first() {
        warnings.push(format!(
            "condition `{name}`: {} trials have other seeds in {new}/trials.csv than in {old}/trials.csv (first: trial {trial})",
            other.len()
        ));
    }
}

/// A column's per-trial sample over `trials`: the trial's value, or the mean of its robots'
/// (with the number of censored robot values); `None` for the columns that are no metric.
fn per_trial(col: &Column, trials: &[&TrialResult]) -> Option<(Vec<f64>, usize)> {
    let mut out = Vec::with_capacity(trials.len());
    let mut censored = 0;
    match &col.scope {
        Scope::Key(Key::TrialTime) => out.extend(trials.iter().map(|t| ticks_seconds(t.ticks))),
        Scope::Robot(f) => {
            for t in trials {
                let mut sum = 0.0;
                for r in &t.robots {
                    let (v, c) = f.value(r, t.ticks, col.censoring);
                    sum += v;
                    censored += c as usize;
                }
                if !t.robots.is_empty() {
                    out.push(sum / t.robots.len() as f64);
                }
            }
        }
        // The keys identify rows; the trial flag is the capped count of every row.
        Scope::Key(_) | Scope::Trial(_) => return None,
    }
    Some((out, censored))
}

fn row(
    experiment: &str,
    condition: &str,
    sample: String,
    (xo, xn): (&[f64], &[f64]),
    (censored_old, censored_new): (usize, usize),
    (capped_old, capped_new): (usize, usize),
    rule: Rule,
) -> Row {
    let mw = stats::mann_whitney_u(xo, xn, Alternative::TwoSided);
    let at = stats::a12(xo, xn);
    let (p, a12, verdict, note) = match (mw, at) {
        (Ok(mw), Ok(at)) => {
            let same = (at.a - 0.5).abs() < rule.a_margin && mw.p > rule.alpha;
            let v = if same {
                Verdict::Equivalent
            } else {
                Verdict::NotEquivalent
            };
            (Some(mw.p), Some(at.a), v, String::new())
        }
        (Err(e), _) | (_, Err(e)) => (None, None, Verdict::NotCompared, e.to_string()),
    };
    Row {
        experiment: experiment.to_string(),
        condition: condition.to_string(),
        sample,
        n_old: xo.len(),
        n_new: xn.len(),
        median_old: stats::median(xo).ok(),
        median_new: stats::median(xn).ok(),
        censored_old,
        censored_new,
        capped_old,
        capped_new,
        p,
        a12,
        verdict,
        note,
    }
}

fn num(x: Option<f64>, decimals: usize) -> String {
    x.map_or("–".into(), |v| format!("{v:.decimals$}"))
}

const HEAD: &str = "| experiment | condition | sample | n old | n new | median old | median new | censored old | censored new | capped old | capped new | p | A12 | verdict |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";

fn table(rows: &[&Row]) -> String {
    let mut s = String::from(HEAD);
    for r in rows {
        let verdict = match r.verdict {
            Verdict::Equivalent => "equivalent".to_string(),
            Verdict::NotEquivalent => "**not equivalent**".to_string(),
            Verdict::NotCompared => format!("**not compared**: {}", escape(&r.note)),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {verdict} |",
            escape(&r.experiment),
            escape(&r.condition),
            r.sample,
            r.n_old,
            r.n_new,
            num(r.median_old, 1),
            num(r.median_new, 1),
            r.censored_old,
            r.censored_new,
            r.capped_old,
            r.capped_new,
            r.p.map_or("–".into(), p_text),
            num(r.a12, 3),
        );
    }
    s
}

/// The markdown of every comparison: the outcome table, the other metrics' table, the
/// warnings, the folders without a partner, and the closing count.
pub fn markdown(all: &[Comparison], unpaired: &[String], rule: Rule) -> String {
    let mut s = String::new();
    let outcome: Vec<&Row> = all.iter().flat_map(|c| &c.outcome).collect();
    let metrics: Vec<&Row> = all.iter().flat_map(|c| &c.metrics).collect();
    s.push_str(&table(&outcome));
    let good = outcome
        .iter()
        .filter(|r| r.verdict == Verdict::Equivalent)
        .count();
    let _ = writeln!(
        s,
        "\n**{good} of {} outcome samples equivalent** (equivalent: |A12 - 0.5| < {} and p > {}; two-sided Mann-Whitney U, A12 = P(old > new) + ties / 2; censored values count at their trial's end).",
        outcome.len(),
        rule.a_margin,
        rule.alpha
    );
    if !metrics.is_empty() {
        s.push_str("\nOther per-trial metrics (shown, not part of the verdict):\n\n");
        s.push_str(&table(&metrics));
    }
    let warnings: Vec<&String> = all.iter().flat_map(|c| &c.warnings).collect();
    if !warnings.is_empty() {
        s.push_str("\nWarnings:\n\n");
        for w in warnings {
            let _ = writeln!(s, "- {}", escape(w));
        }
    }
    if !unpaired.is_empty() {
        s.push_str("\nNot compared (no partner):\n\n");
        for u in unpaired {
            let _ = writeln!(s, "- {}", escape(u));
        }
    }
    s
}

/// Every row as CSV: `table` is `outcome` or `metric`.
pub fn csv(all: &[Comparison]) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "table",
        "experiment",
        "condition",
        "sample",
        "n_old",
        "n_new",
        "median_old",
        "median_new",
        "censored_old",
        "censored_new",
        "capped_old",
        "capped_new",
        "p",
        "a12",
        "verdict",
        "note",
    ])?;
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for c in all {
        for (table, rows) in [("outcome", &c.outcome), ("metric", &c.metrics)] {
            for r in rows {
                w.write_record([
                    table,
                    &r.experiment,
                    &r.condition,
                    &r.sample,
                    &r.n_old.to_string(),
                    &r.n_new.to_string(),
                    &opt(r.median_old),
                    &opt(r.median_new),
                    &r.censored_old.to_string(),
                    &r.censored_new.to_string(),
                    &r.capped_old.to_string(),
                    &r.capped_new.to_string(),
                    &opt(r.p),
                    &opt(r.a12),
                    r.verdict.name(),
                    &r.note,
                ])?;
            }
        }
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}
