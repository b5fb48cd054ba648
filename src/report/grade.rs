//! Grading a run against the study's published findings (an experiment's `published` claims).
//!
//! The rule (`../shared/thesis-results.md`): a comparison is **reproduced** when fcmsim's
//! result has the study's direction, the study's significance verdict at 0.05, and a
//! Vargha-Delaney A class within one class of the study's (negligible < 0.56 <= small < 0.64
//! <= medium < 0.71 <= large, folded below 0.5). A per-rank table is reproduced when at least
//! its `share` (80%) of ranks are. Each part is graded only where the study printed it: the
//! direction where it printed an A (as oriented) or a significant result, the class where it
//! printed an A or a class.
//!
//! fcmsim's side is computed here from the trials, with the study's own test: the one-sided
//! (or two-sided) Mann-Whitney U the claim names and A12 = P(a > b) + ties / 2, so a claim
//! needs no comparison of the experiment file to match it. Shapes (thesis 5.3, 6.2.4, appendix
//! A 6.6) are graded by the checks their claim states, each reported.

use serde::Serialize;

use crate::experiment::results::{MeetingKind, TrialResult};
use crate::experiment::spec::{
    ALPHA, Alternative, Claim, ClaimKind, CompareSpec, Condition, Experiment, Measure, Rank, Side,
};
use crate::report::summary::{by_condition, far_distances, rank_sample};
use crate::stats::{self, Magnitude, VARGHA_DELANEY_2000};

/// The run of another experiment, for claims whose condition lives there (`b_from`).
#[derive(Clone, Copy, Debug)]
pub struct Run<'a> {
    pub experiment: &'a Experiment,
    pub trials: &'a [TrialResult],
}

/// What grading concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Reproduced,
    NotReproduced,
    /// The run lacks what the claim needs (a condition, another experiment's run).
    NotGraded,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NotGraded => "not graded",
        }
    }
}

/// One graded comparison (a `Compare` claim, or one rank of a `PerRank` table).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonGrade {
    pub a: String,
    pub b: String,
    pub measure: &'static str,
    pub rank: String,
    pub alternative: &'static str,
    /// The study's p as printed (`< 0.001`).
    pub study_p: String,
    /// The study's A as P(a > b), when printed.
    pub study_a12: Option<f64>,
    pub study_class: Option<&'static str>,
    /// The condition the study found lower, when it reports a direction.
    pub study_lower: Option<String>,
    pub n_a: usize,
    pub n_b: usize,
    pub p: Option<f64>,
    pub a12: Option<f64>,
    pub class: Option<&'static str>,
    /// The condition fcmsim finds lower (`None` at A12 = 0.5).
    pub lower: Option<String>,
    pub verdict: Verdict,
    /// Why not, part by part (empty when reproduced).
    pub reasons: Vec<String>,
}

/// One graded claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimGrade {
    pub claim: String,
    pub source: String,
    /// `compare`, `per-rank`, `correlation-shape`, `advantage-shape`, `meeting-distance`.
    pub kind: &'static str,
    /// The study's figures, in words.
    pub study: String,
    /// fcmsim's, in words.
    pub fcmsim: String,
    pub verdict: Verdict,
    pub reasons: Vec<String>,
    /// The comparisons graded (one for `compare`, one per rank for `per-rank`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub comparisons: Vec<ComparisonGrade>,
}

impl ClaimGrade {
    /// `reproduced`, or the verdict with its reasons.
    pub fn verdict_text(&self) -> String {
        if self.reasons.is_empty() {
            self.verdict.name().to_string()
        } else {
            format!("{}: {}", self.verdict.name(), self.reasons.join("; "))
        }
    }
}

/// How many claims were graded and reproduced.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Tally {
    pub claims: usize,
    pub reproduced: usize,
    pub not_graded: usize,
}

pub fn tally(grades: &[ClaimGrade]) -> Tally {
    Tally {
        claims: grades.len(),
        reproduced: grades
            .iter()
            .filter(|g| g.verdict == Verdict::Reproduced)
            .count(),
        not_graded: grades
            .iter()
            .filter(|g| g.verdict == Verdict::NotGraded)
            .count(),
    }
}

/// Grades every claim of `experiment` on its `trials`; `others` are runs of other experiments
/// (claims with `b_from` look their condition up there, by experiment name and seed).
pub fn grade(experiment: &Experiment, trials: &[TrialResult], others: &[Run]) -> Vec<ClaimGrade> {
    let own = Run { experiment, trials };
    experiment
        .published
        .iter()
        .map(|c| grade_claim(c, own, others))
        .collect()
}

/// A condition's definition and trials, looked up by name in a run.
struct Sample<'a> {
    cond: &'a Condition,
    trials: Vec<&'a TrialResult>,
}

fn lookup<'a>(run: Run<'a>, name: &str) -> Result<Sample<'a>, String> {
    let Some(i) = run.experiment.condition(name) else {
        return Err(format!("{} has no condition `{name}`", run.experiment.name));
    };
    let trials: Vec<&TrialResult> = by_condition(run.trials).remove(name).unwrap_or_default();
    if trials.is_empty() {
        return Err(format!("no trials of `{name}` in this run"));
    }
    Ok(Sample {
        cond: &run.experiment.conditions[i],
        trials,
    })
}

/// The run holding `from` (another experiment's, with this run's seed when there are several).
fn other<'a>(own: Run<'a>, others: &[Run<'a>], from: &str) -> Result<Run<'a>, String> {
    let candidates: Vec<&Run> = others
        .iter()
        .filter(|r| r.experiment.name == from)
        .collect();
    candidates
        .iter()
        .find(|r| r.experiment.seed == own.experiment.seed)
        .or(candidates.first())
        .map(|r| **r)
        .ok_or_else(|| {
            format!(
                "needs the run of {from} (grade both run folders together: `fcmsim grade DIR...`)"
            )
        })
}

fn alt_name(a: Alternative) -> &'static str {
    match a {
        Alternative::Less => "less",
        Alternative::Greater => "greater",
        Alternative::TwoSided => "two-sided",
    }
}

fn stats_alt(a: Alternative) -> stats::Alternative {
    match a {
        Alternative::Less => stats::Alternative::Less,
        Alternative::Greater => stats::Alternative::Greater,
        Alternative::TwoSided => stats::Alternative::TwoSided,
    }
}

fn rank_label(rank: Rank, b_rank: Option<Rank>) -> String {
    match b_rank {
        Some(rb) => format!("{} vs {}", rank.label(), rb.label()),
        None => rank.label(),
    }
}

/// Classes apart: negligible 0 ... large 3.
fn class_index(m: Magnitude) -> i32 {
    match m {
        Magnitude::Negligible => 0,
        Magnitude::Small => 1,
        Magnitude::Medium => 2,
        Magnitude::Large => 3,
    }
}

/// A p-value for tables: 3 significant digits, scientific below 0.001.
pub fn p_text(p: f64) -> String {
    if p == 0.0 {
        "0".into()
    } else if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// The three parts of the rule for one comparison, given fcmsim's `p` and `a12`.
/// Returns the reasons it fails (empty: reproduced).
pub fn judge(published: &crate::experiment::spec::Published, p: f64, a12: f64) -> Vec<String> {
    let mut reasons = Vec::new();
    let lower = side_of(a12);
    if let Some(want) = published.lower {
        if lower != Some(want) {
            reasons.push(format!(
                "direction: A12 {a12:.3} puts {} lower, the study {}",
                match lower {
                    Some(Side::A) => "a",
                    Some(Side::B) => "b",
                    None => "neither",
                },
                match want {
                    Side::A => "a",
                    Side::B => "b",
                }
            ));
        }
    }
    let ours = p < ALPHA;
    if ours != published.significant() {
        reasons.push(format!(
            "significance: p {} {} 0.05, the study's p {}",
            p_text(p),
            if ours { "<" } else { ">=" },
            published.p.text()
        ));
    }
    if let Some(study) = published.class {
        let mine = VARGHA_DELANEY_2000.classify(a12);
        let apart = (class_index(mine) - class_index(study)).abs();
        if apart > 1 {
            reasons.push(format!(
                "effect size: {} against the study's {} ({apart} classes apart)",
                mine.name(),
                study.name()
            ));
        }
    }
    reasons
}

fn side_of(a12: f64) -> Option<Side> {
    if a12 < 0.5 {
        Some(Side::A)
    } else if a12 > 0.5 {
        Some(Side::B)
    } else {
        None
    }
}

fn compare(spec: &CompareSpec, own: Run, others: &[Run]) -> ComparisonGrade {
    let pb = &spec.published;
    let name_of = |s: Option<Side>| {
        s.map(|s| match s {
            Side::A => spec.a.name.clone(),
            Side::B => spec.b.name.clone(),
        })
    };
    let mut g = ComparisonGrade {
        a: spec.a.name.clone(),
        b: match &spec.b.from {
            Some(e) => format!("{e}/{}", spec.b.name),
            None => spec.b.name.clone(),
        },
        measure: spec.measure.name(),
        rank: rank_label(spec.rank, spec.b_rank),
        alternative: alt_name(spec.alternative),
        study_p: pb.p.text(),
        study_a12: pb.a12,
        study_class: pb.class.map(Magnitude::name),
        study_lower: name_of(pb.lower),
        n_a: 0,
        n_b: 0,
        p: None,
        a12: None,
        class: None,
        lower: None,
        verdict: Verdict::NotGraded,
        reasons: Vec::new(),
    };
    let b_run = match &spec.b.from {
        Some(from) => other(own, others, from),
        None => Ok(own),
    };
    let samples = lookup(own, &spec.a.name).and_then(|a| Ok((a, lookup(b_run?, &spec.b.name)?)));
    let (sa, sb) = match samples {
        Ok(s) => s,
        Err(why) => {
            g.reasons.push(why);
            return g;
        }
    };
    let (xa, _) = rank_sample(&sa.trials, sa.cond, spec.measure, spec.rank);
    let (xb, _) = rank_sample(
        &sb.trials,
        sb.cond,
        spec.measure,
        spec.b_rank.unwrap_or(spec.rank),
    );
    g.n_a = xa.len();
    g.n_b = xb.len();
    let mw = stats::mann_whitney_u(&xa, &xb, stats_alt(spec.alternative));
    let at = stats::a12(&xa, &xb);
    let (Ok(mw), Ok(at)) = (mw, at) else {
        g.reasons
            .push("too few values for the U test and the A-test".into());
        return g;
    };
    g.p = Some(mw.p);
    g.a12 = Some(at.a);
    g.class = Some(VARGHA_DELANEY_2000.classify(at.a).name());
    g.lower = name_of(side_of(at.a));
    g.reasons = judge(pb, mw.p, at.a);
    g.verdict = if g.reasons.is_empty() {
        Verdict::Reproduced
    } else {
        Verdict::NotReproduced
    };
    g
}

fn study_words(spec: &CompareSpec) -> String {
    let pb = &spec.published;
    let mut s = format!("p {}", pb.p.text());
    if let Some((a, _)) = pb.printed_a12 {
        s += &format!(", A {a}");
    }
    if let Some(c) = pb.class {
        s += &format!(" ({})", c.name());
    }
    if let Some(l) = pb.lower {
        s += &format!(
            ", {} lower",
            match l {
                Side::A => &spec.a.name,
                Side::B => &spec.b.name,
            }
        );
    }
    s
}

fn ours_words(g: &ComparisonGrade) -> String {
    match (g.p, g.a12) {
        (Some(p), Some(a)) => format!(
            "p {} ({}), A12 {a:.3} ({}){}",
            p_text(p),
            g.alternative,
            g.class.unwrap_or("–"),
            g.lower
                .as_ref()
                .map_or(String::new(), |l| format!(", {l} lower"))
        ),
        _ => "–".into(),
    }
}

fn grade_claim(claim: &Claim, own: Run, others: &[Run]) -> ClaimGrade {
    let mut out = ClaimGrade {
        claim: claim.claim.clone(),
        source: claim.source.clone(),
        kind: "compare",
        study: String::new(),
        fcmsim: String::new(),
        verdict: Verdict::NotGraded,
        reasons: Vec::new(),
        comparisons: Vec::new(),
    };
    match &claim.kind {
        ClaimKind::Compare(spec) => {
            let g = compare(spec, own, others);
            out.study = study_words(spec);
            out.fcmsim = ours_words(&g);
            out.verdict = g.verdict;
            out.reasons = g.reasons.clone();
            out.comparisons.push(g);
        }
        ClaimKind::PerRank { ranks, share } => {
            out.kind = "per-rank";
            let grades: Vec<ComparisonGrade> =
                ranks.iter().map(|r| compare(r, own, others)).collect();
            let graded = grades
                .iter()
                .filter(|g| g.verdict != Verdict::NotGraded)
                .count();
            let good = grades
                .iter()
                .filter(|g| g.verdict == Verdict::Reproduced)
                .count();
            out.study = format!(
                "{} ranks published; reproduced when {:.0}% of them are",
                ranks.len(),
                share * 100.0
            );
            out.fcmsim = format!("{good} of {} ranks reproduced", ranks.len());
            if graded < ranks.len() {
                out.reasons.extend(
                    grades
                        .iter()
                        .find(|g| g.verdict == Verdict::NotGraded)
                        .map(|g| format!("rank {}: {}", g.rank, g.reasons.join("; "))),
                );
            } else {
                let need = (share * ranks.len() as f64 - 1e-9).ceil() as usize;
                if good >= need {
                    out.verdict = Verdict::Reproduced;
                } else {
                    out.verdict = Verdict::NotReproduced;
                    out.reasons.push(format!(
                        "{good} of {} ranks reproduced, {need} needed; failing: {}",
                        ranks.len(),
                        failing_ranks(&grades)
                    ));
                }
            }
            out.comparisons = grades;
        }
        ClaimKind::CorrelationShape {
            conditions,
            x,
            y,
            early,
            drop,
            significant,
        } => {
            out.kind = "correlation-shape";
            correlation_shape(
                &mut out,
                own,
                conditions,
                (*x, *y),
                (*early, *drop),
                *significant,
            );
        }
        ClaimKind::AdvantageShape { pairs, measure } => {
            out.kind = "advantage-shape";
            advantage_shape(&mut out, own, pairs, *measure);
        }
        ClaimKind::MeetingDistance {
            conditions,
            range,
            share,
        } => {
            out.kind = "meeting-distance";
            meeting_distance(&mut out, own, conditions, *range, *share);
        }
    }
    out
}

/// Failing ranks, grouped by the parts that fail: `1-3 (significance), 7 (direction)`.
fn failing_ranks(grades: &[ComparisonGrade]) -> String {
    let part = |g: &ComparisonGrade| {
        g.reasons
            .iter()
            .map(|r| r.split(':').next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("+")
    };
    let mut runs: Vec<(String, String, String)> = Vec::new();
    let mut prev: Option<usize> = None;
    for (i, g) in grades.iter().enumerate() {
        if g.verdict != Verdict::NotReproduced {
            prev = None;
            continue;
        }
        let why = part(g);
        match runs.last_mut() {
            Some((_, last, w)) if prev == Some(i.wrapping_sub(1)) && *w == why => {
                *last = g.rank.clone();
            }
            _ => runs.push((g.rank.clone(), g.rank.clone(), why)),
        }
        prev = Some(i);
    }
    runs.iter()
        .map(|(a, b, w)| {
            if a == b {
                format!("{a} ({w})")
            } else {
                format!("{a}-{b} ({w})")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `x >= y`, false when either is NaN.
fn ge(x: f64, y: f64) -> bool {
    x.partial_cmp(&y).is_some_and(|o| o.is_ge())
}

/// `x > y`, false when either is NaN.
fn gt(x: f64, y: f64) -> bool {
    x.partial_cmp(&y).is_some_and(|o| o.is_gt())
}

/// Pearson r by rank, the k-th robot by `x` paired with the k-th by `y` of the same trial
/// (thesis 5.3: "the robot with the same rank in the searching time and in the learning time,
/// is not necessarily the same one").
fn r_by_rank(s: &Sample, x: Measure, y: Measure) -> Vec<(f64, f64)> {
    (1..=s.cond.robots)
        .map(|k| {
            let (xs, _) = rank_sample(&s.trials, s.cond, x, Rank::Nth(k));
            let (ys, _) = rank_sample(&s.trials, s.cond, y, Rank::Nth(k));
            stats::pearson(&xs, &ys).map_or((f64::NAN, 1.0), |c| (c.r, c.p))
        })
        .collect()
}

fn correlation_shape(
    out: &mut ClaimGrade,
    own: Run,
    conditions: &[String],
    (x, y): (Measure, Measure),
    (early, drop): (f64, f64),
    significant: bool,
) {
    out.study = format!(
        "peak r within the first quarter of ranks >= {early}; last rank's r at least {drop} below it{}; \
         the last rank's r and the mean r of the second half fall from swarm to swarm ({})",
        if significant {
            "; every rank p < 0.05"
        } else {
            ""
        },
        conditions.join(", ")
    );
    let mut words = Vec::new();
    let mut reasons = Vec::new();
    let mut lasts = Vec::new();
    let mut halves = Vec::new();
    for name in conditions {
        let s = match lookup(own, name) {
            Ok(s) => s,
            Err(why) => {
                out.reasons.push(why);
                return;
            }
        };
        let rs = r_by_rank(&s, x, y);
        let n = rs.len();
        let quarter = n.div_ceil(4).max(1);
        let peak = rs[..quarter]
            .iter()
            .map(|r| r.0)
            .fold(f64::NEG_INFINITY, f64::max);
        let last = rs.last().map_or(f64::NAN, |r| r.0);
        let half: Vec<f64> = rs[n / 2..].iter().map(|r| r.0).collect();
        let half = stats::mean(&half).unwrap_or(f64::NAN);
        words.push(format!(
            "{name}: r {:.2} at rank 1, peak {peak:.2}, {last:.2} at rank {n}, second half {half:.2}",
            rs[0].0
        ));
        if !ge(peak, early) {
            reasons.push(format!("{name}: peak r {peak:.2} < {early}"));
        }
        if !ge(peak - drop, last) {
            reasons.push(format!(
                "{name}: the last rank's r {last:.2} is not {drop} below the peak"
            ));
        }
        if significant {
            let bad: Vec<String> = rs
                .iter()
                .enumerate()
                .filter(|(_, r)| !gt(ALPHA, r.1))
                .map(|(k, _)| (k + 1).to_string())
                .collect();
            if !bad.is_empty() {
                reasons.push(format!("{name}: p >= 0.05 at rank {}", bad.join(", ")));
            }
        }
        lasts.push(last);
        halves.push(half);
    }
    if lasts.windows(2).any(|w| !gt(w[0], w[1])) {
        reasons.push("the last rank's r does not fall from swarm to swarm".into());
    }
    if halves.windows(2).any(|w| !gt(w[0], w[1])) {
        reasons.push("the mean r of the second half does not fall from swarm to swarm".into());
    }
    out.fcmsim = words.join("; ");
    out.verdict = if reasons.is_empty() {
        Verdict::Reproduced
    } else {
        Verdict::NotReproduced
    };
    out.reasons = reasons;
}

/// Thesis 6.2.4: per rank, the difference of means (b - a), set to 0 where the one-sided U
/// test (a less) has p > 0.05, the A-test is negligible or the t-test (one-sided) has p >
/// 0.05; its mean over the ranks.
pub fn advantage(xa_by_rank: &[(Vec<f64>, Vec<f64>)]) -> f64 {
    let per: Vec<f64> = xa_by_rank
        .iter()
        .map(|(xa, xb)| {
            let u = stats::mann_whitney_u(xa, xb, stats::Alternative::Less).map_or(1.0, |m| m.p);
            let a = stats::a12(xa, xb).map_or(Magnitude::Negligible, |a| a.magnitude);
            let t = stats::welch_t_test(xa, xb).ok();
            let t_p = t.map_or(1.0, |t| {
                if t.mean_difference < 0.0 {
                    t.p / 2.0
                } else {
                    1.0 - t.p / 2.0
                }
            });
            if u > ALPHA || a == Magnitude::Negligible || t_p > ALPHA {
                0.0
            } else {
                t.map_or(0.0, |t| -t.mean_difference)
            }
        })
        .collect();
    stats::mean(&per).unwrap_or(0.0)
}

fn advantage_shape(out: &mut ClaimGrade, own: Run, pairs: &[(String, String)], measure: Measure) {
    out.study = format!(
        "the mean over ranks of the advantage (b's mean minus a's, 0 where not significant or negligible, thesis 6.2.4) is positive and falls from pair to pair ({})",
        pairs
            .iter()
            .map(|(a, b)| format!("{a}/{b}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut values = Vec::new();
    for (a, b) in pairs {
        let (sa, sb) = match lookup(own, a).and_then(|sa| Ok((sa, lookup(own, b)?))) {
            Ok(s) => s,
            Err(why) => {
                out.reasons.push(why);
                return;
            }
        };
        let n = sa.cond.robots.min(sb.cond.robots);
        let by_rank: Vec<(Vec<f64>, Vec<f64>)> = (1..=n)
            .map(|k| {
                (
                    rank_sample(&sa.trials, sa.cond, measure, Rank::Nth(k)).0,
                    rank_sample(&sb.trials, sb.cond, measure, Rank::Nth(k)).0,
                )
            })
            .collect();
        values.push((a.clone(), advantage(&by_rank)));
    }
    out.fcmsim = values
        .iter()
        .map(|(a, v)| format!("{a}: {v:.1} s"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut reasons = Vec::new();
    if let Some((a, v)) = values.first() {
        if !gt(*v, 0.0) {
            reasons.push(format!("{a}: no advantage ({v:.1} s)"));
        }
    }
    if values.windows(2).any(|w| !gt(w[0].1, w[1].1)) {
        reasons.push("the advantage does not shrink from pair to pair".into());
    }
    out.verdict = if reasons.is_empty() {
        Verdict::Reproduced
    } else {
        Verdict::NotReproduced
    };
    out.reasons = reasons;
}

fn meeting_distance(
    out: &mut ClaimGrade,
    own: Run,
    conditions: &[String],
    range: (f64, f64),
    share: f64,
) {
    out.study = format!(
        "at least {:.0}% of the FAR robots' distances at robot meetings within {}-{} m",
        share * 100.0,
        range.0,
        range.1
    );
    let mut d = Vec::new();
    for name in conditions {
        match lookup(own, name) {
            Ok(s) => d.extend(far_distances(&s.trials, MeetingKind::Robot)),
            Err(why) => {
                out.reasons.push(why);
                return;
            }
        }
    }
    if d.is_empty() {
        out.fcmsim = "no meetings".into();
        out.verdict = Verdict::NotReproduced;
        out.reasons.push("no NEAR/FAR robot meetings".into());
        return;
    }
    let inside = d.iter().filter(|&&x| x >= range.0 && x <= range.1).count();
    let got = inside as f64 / d.len() as f64;
    let median = stats::median(&d).unwrap_or(f64::NAN);
    out.fcmsim = format!(
        "{inside} of {} meetings ({:.0}%) within range, median {median:.2} m",
        d.len(),
        got * 100.0
    );
    if got >= share {
        out.verdict = Verdict::Reproduced;
    } else {
        out.verdict = Verdict::NotReproduced;
        out.reasons.push(format!(
            "{:.0}% within {}-{} m, {:.0}% needed",
            got * 100.0,
            range.0,
            range.1,
            share * 100.0
        ));
    }
}

/// A table cell: `|` escaped, line breaks as blanks.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// The report's section: every claim beside the study's figures, then each per-rank table.
pub fn markdown(grades: &[ClaimGrade]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    if grades.is_empty() {
        return s;
    }
    let t = tally(grades);
    let _ = writeln!(s, "## The study's published findings\n");
    let _ = writeln!(
        s,
        "Each finding of the study this experiment reproduces (`published` in the experiment file, \
         from `thesis-results.md`), graded on these trials: reproduced when the direction, the \
         significance verdict at 0.05 and the A class within one class agree with the study's \
         (each part only where the study printed it), a per-rank table when its share of ranks \
         is; shapes by the checks written beside them. fcmsim's p is the study's test (the \
         alternative shown), its A12 is P(a > b). **{} of {} reproduced**{}.\n",
        t.reproduced,
        t.claims,
        if t.not_graded > 0 {
            format!(" ({} not graded)", t.not_graded)
        } else {
            String::new()
        }
    );
    let _ = writeln!(s, "| claim | source | the study | fcmsim | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for g in grades {
        let what = match g.comparisons.as_slice() {
            [c] if g.kind == "compare" => {
                format!("{} ({} vs {}, {})", g.claim, c.a, c.b, c.rank)
            }
            _ => g.claim.clone(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            cell(&what),
            cell(&g.source),
            cell(&g.study),
            cell(&g.fcmsim),
            cell(&g.verdict_text())
        );
    }
    for g in grades.iter().filter(|g| g.kind == "per-rank") {
        let (a, b) = g
            .comparisons
            .first()
            .map_or((String::new(), String::new()), |c| {
                (c.a.clone(), c.b.clone())
            });
        let _ = writeln!(s, "\n### {} ({a} vs {b}), by rank\n", cell(&g.claim));
        let _ = writeln!(
            s,
            "| rank | study p | study A12 | study class | study lower | p | A12 | class | verdict |"
        );
        let _ = writeln!(s, "|---|---:|---:|---|---|---:|---:|---|---|");
        for c in &g.comparisons {
            let num = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.3}"));
            let verdict = if c.reasons.is_empty() {
                c.verdict.name().to_string()
            } else {
                format!("{}: {}", c.verdict.name(), c.reasons.join("; "))
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                c.rank,
                c.study_p,
                num(c.study_a12),
                c.study_class.unwrap_or("–"),
                c.study_lower.as_deref().unwrap_or("–"),
                c.p.map_or("–".into(), p_text),
                num(c.a12),
                c.class.unwrap_or("–"),
                cell(&verdict)
            );
        }
    }
    s.push('\n');
    s
}
