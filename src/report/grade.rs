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
use crate::experiment::schema::{
    ALPHA, Claim, ClaimKind, CompareSpec, Condition, Experiment, Measure, Rank, Side,
};
use crate::report::summary::{
    alt_name, by_condition, far_distances, rank_sample, to_stats_alt as stats_alt,
};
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
pub fn judge(
    published: &crate::experiment::schema::Published,
    p: f64,
    a12: f64,
    (a, b): (&str, &str),
) -> Vec<String> {
    let mut reasons = Vec::new();
    let lower = side_of(a12);
    if let Some(want) = published.lower
        && lower != Some(want)
    {
        reasons.push(format!(
            "direction: A12 {a12:.3} puts {}, the study {a12_study} lower",
            match lower {
                Some(Side::A) => format!("{a} lower"),
                Some(Side::B) => format!("{b} lower"),
                None => "neither lower".to_string(),
            },
            a12_study = match want {
                Side::A => a,
                Side::B => b,
            }
        ));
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
    g.reasons = judge(pb, mw.p, at.a, (&g.a, &g.b));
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
    if let Some((a, v)) = values.first()
        && !gt(*v, 0.0)
    {
        reasons.push(format!("{a}: no advantage ({v:.1} s)"));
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
pub fn cell(s: &str) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;
    use crate::experiment::results::RobotResult;
    use crate::experiment::schema::{AOrientation, PValue, Published, parse_experiment};

    const AB: (&str, &str) = ("prior", "none");

    /// The figures of `Compare(p: .., a12: .., a12_of: ..)` as the lowering builds them.
    fn figures(p: PValue, a12: Option<f64>, of: AOrientation, lower: Option<Side>) -> Published {
        let src = format!(
            r#"Experiment(name: "x", seed: 1, trials: 3, max_time: 100, stop: AllFound,
    sources: ["g.fcm"], defaults: (graph: "g", world: "w", knowledge: None, robots: 1),
    conditions: [(name: "a"), (name: "b")],
    published: [Compare(claim: "c", source: "s", a: "a", b: "b", alternative: Less,
        p: {p:?}{}, a12_of: {of:?}{})],
)"#,
            a12.map_or(String::new(), |a| format!(", a12: {a}")),
            match lower {
                Some(Side::A) => ", lower: \"a\"",
                Some(Side::B) => ", lower: \"b\"",
                None => "",
            }
        );
        let (exp, diags) = parse_experiment(FileId(0), &src);
        assert!(diags.is_empty(), "{diags:?}");
        match &exp.unwrap().published[0].kind {
            ClaimKind::Compare(c) => c.published.clone(),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_rule_grades_direction_significance_and_class_within_one() {
        // E1 as printed: p < 0.001, A 0.066 = P(prior > none): large, prior lower.
        let e1 = figures(
            PValue::Below(0.001),
            Some(0.066),
            AOrientation::AOverB,
            None,
        );
        assert_eq!(e1.lower, Some(Side::A));
        assert_eq!(e1.class, Some(Magnitude::Large));
        // fcmsim's committed e1: p 2.3e-13, A12 0.291 (scaled 0.709 < 0.71: medium).
        assert!(judge(&e1, 2.3e-13, 0.291, AB).is_empty());
        // A12 0.40 (scaled 0.60): small, two classes from large.
        let r = judge(&e1, 1e-4, 0.40, AB);
        assert_eq!(r.len(), 1, "{r:?}");
        assert!(r[0].starts_with("effect size: small against the study's large (2 classes"));
        // Not significant at 0.05.
        let r = judge(&e1, 0.06, 0.29, AB);
        assert_eq!(r.len(), 1, "{r:?}");
        assert!(r[0].starts_with("significance: p 0.060 >= 0.05"), "{r:?}");
        // The wrong way: direction, significance and class (negligible, 3 apart) all fail.
        assert_eq!(judge(&e1, 0.9, 0.55, AB).len(), 3);
        // Exactly 0.5 has no direction: a published direction is not met.
        assert_eq!(
            judge(&e1, 1e-9, 0.5, AB)[0],
            "direction: A12 0.500 puts neither lower, the study prior lower"
        );
    }

    #[test]
    fn class_boundaries_follow_the_study_s_thresholds_folded_below_half() {
        let c = |a: f64| VARGHA_DELANEY_2000.classify(a);
        assert_eq!(c(0.5599), Magnitude::Negligible);
        assert_eq!(c(0.56), Magnitude::Small);
        assert_eq!(c(0.4401), Magnitude::Negligible);
        assert_eq!(c(0.44), Magnitude::Small);
        assert_eq!(c(0.36), Magnitude::Medium);
        assert_eq!(c(0.29), Magnitude::Large);
        // Thesis E4 "0.285 (medium/large)" and E6 "0.646 small" are graded by their values.
        assert_eq!(c(0.285), Magnitude::Large);
        assert_eq!(c(0.646), Magnitude::Medium);
    }

    #[test]
    fn a_printed_a_is_reoriented_and_a_silent_insignificant_row_has_no_direction() {
        // E2 "randomised vs none (randomised faster)", A 0.596 = P(none > randomised).
        let r = figures(
            PValue::Below(0.001),
            Some(0.596),
            AOrientation::BOverA,
            None,
        );
        assert!((r.a12.unwrap() - 0.404).abs() < 1e-12);
        assert_eq!((r.lower, r.class), (Some(Side::A), Some(Magnitude::Small)));
        // Committed e2 with e1's walker: p 0.005, A12 0.425 (small): reproduced.
        assert!(judge(&r, 0.005, 0.425, AB).is_empty());
        // E5 ranks 1-5: p > 0.05, class only: `lower` is not graded there.
        let src = r#"Experiment(name: "x", seed: 1, trials: 3, max_time: 100, stop: AllFound,
    sources: ["g.fcm"], defaults: (graph: "g", world: "w", knowledge: None, robots: 10),
    conditions: [(name: "a"), (name: "b")],
    published: [PerRank(claim: "c", source: "s", a: "a", b: "b", alternative: Less, lower: "a",
        rows: [(ranks: (1, 5), p: Above(0.05), class: Negligible),
               (ranks: (6, 9), p: Below(0.05), class: Negligible)])],
)"#;
        let (exp, diags) = parse_experiment(FileId(0), src);
        assert!(diags.is_empty(), "{diags:?}");
        let ClaimKind::PerRank { ranks, share } = &exp.unwrap().published[0].kind else {
            panic!()
        };
        assert_eq!((ranks.len(), *share), (9, 0.8));
        assert_eq!(ranks[0].published.lower, None);
        assert_eq!(ranks[5].published.lower, Some(Side::A));
        // Not significant, negligible, the "wrong" way: still reproduced at rank 1.
        assert!(judge(&ranks[0].published, 0.7, 0.52, AB).is_empty());
    }

    #[test]
    fn contradictory_or_ambiguous_figures_are_errors_where_written() {
        let base = r#"Experiment(name: "x", seed: 1, trials: 3, max_time: 100, stop: AllFound,
    sources: ["g.fcm"], defaults: (graph: "g", world: "w", knowledge: None, robots: 2),
    conditions: [(name: "a"), (name: "b")],
    published: [Compare(claim: "the claim", source: "s", a: "a", b: "b", alternative: Less, CLAIM)],
)"#;
        for (claim, needle) in [
            (
                "p: Below(0.001), a12: 0.3, lower: \"b\"",
                "says the other condition",
            ),
            ("p: Below(0.001)", "needs `lower`"),
            (
                "p: Below(0.1), a12: 0.3",
                "does not say whether p is below 0.05",
            ),
            ("p: Is(0.01), a12: 1.3", "not a probability"),
            ("p: Is(0.01), a12: 0.3, lower: \"c\"", "neither `a`"),
            ("p: Is(0.01), a12: 0.3, rank: Rank(3)", "rank 3 is beyond"),
            ("p: Is(0.01), a12: 0.3, rank: Every", "one rank"),
        ] {
            let src = base.replace("CLAIM", claim);
            let (_, diags) = parse_experiment(FileId(0), &src);
            assert!(
                diags.iter().any(|d| d.message.contains(needle)),
                "{claim}: {diags:?}"
            );
        }
        let unknown = base
            .replace("b: \"b\", alt", "b: \"bb\", alt")
            .replace("CLAIM", "p: Is(0.5)");
        let (_, diags) = parse_experiment(FileId(0), &unknown);
        assert_eq!(diags[0].message, "unknown condition `bb`");
    }

    fn trial(condition: &str, trial: u32, times: &[Option<u64>]) -> TrialResult {
        TrialResult {
            condition: condition.into(),
            trial,
            seed: 0,
            ticks: 100_000,
            censored: false,
            robots: times
                .iter()
                .enumerate()
                .map(|(r, t)| RobotResult {
                    robot: r as u32,
                    search_ticks: *t,
                    learning_ticks: t.map(|t| t / 2),
                    room_changes: 0,
                    distance: 0.0,
                    max_room_changes_100s: 0,
                    longest_gateway_ticks: 0,
                    behaviour_ticks: Vec::new(),
                })
                .collect(),
            meetings: None,
        }
    }

    const TWO: &str = r#"Experiment(name: "x", seed: 1, trials: 5, max_time: 10000, stop: AllFound,
    sources: ["g.fcm"], defaults: (graph: "g", world: "w", knowledge: None, robots: 1),
    conditions: [(name: "fast"), (name: "slow")],
    published: [
        Compare(claim: "fast faster", source: "s", a: "fast", b: "slow", alternative: Less,
            p: Below(0.01), a12: 0.0, lower: "fast"),
        Compare(claim: "slow faster", source: "s", a: "slow", b: "fast", alternative: Less,
            p: Below(0.01), a12: 0.0),
        Compare(claim: "elsewhere", source: "s", a: "fast", b: "none", b_from: "other",
            alternative: Less, p: Below(0.01), a12: 0.0),
    ],
)"#;

    #[test]
    fn comparisons_are_graded_on_the_trials_with_the_study_s_own_test() {
        let (exp, diags) = parse_experiment(FileId(0), TWO);
        assert!(diags.is_empty(), "{diags:?}");
        let exp = exp.unwrap();
        // fast: 10..50 s, slow: 60..100 s: A12 = 0 and the exact one-sided U p = 1 / C(10, 5).
        let mut trials: Vec<TrialResult> = (0..5)
            .map(|i| trial("fast", i, &[Some(100 * (i as u64 + 1))]))
            .collect();
        trials.extend((0..5).map(|i| trial("slow", i, &[Some(100 * (i as u64 + 6))])));
        let g = grade(&exp, &trials, &[]);
        let c = &g[0].comparisons[0];
        assert_eq!((c.n_a, c.n_b, c.a12), (5, 5, Some(0.0)));
        assert!((c.p.unwrap() - 1.0 / 252.0).abs() < 1e-12, "{c:?}");
        assert_eq!(g[0].verdict, Verdict::Reproduced, "{:?}", g[0].reasons);
        assert_eq!(g[0].fcmsim, "p 0.004 (less), A12 0.000 (large), fast lower");
        // The claim that slow is faster: the wrong direction and p = 1 fail; the class (large
        // both: A12 1 folds to 1) does not.
        assert_eq!(g[1].verdict, Verdict::NotReproduced);
        assert_eq!(g[1].reasons.len(), 2, "{:?}", g[1].reasons);
        // Another experiment's condition without its run: not graded, and says how.
        assert_eq!(g[2].verdict, Verdict::NotGraded);
        assert!(
            g[2].reasons[0].contains("needs the run of other"),
            "{:?}",
            g[2].reasons
        );
        let t = tally(&g);
        assert_eq!((t.claims, t.reproduced, t.not_graded), (3, 1, 1));
        // With the other run, it is graded there.
        let other = parse_experiment(
            FileId(0),
            r#"Experiment(name: "other", seed: 1, trials: 5, max_time: 10000, stop: AllFound,
    sources: ["g.fcm"], defaults: (graph: "g", world: "w", knowledge: None, robots: 1),
    conditions: [(name: "none")])"#,
        )
        .0
        .unwrap();
        let none: Vec<TrialResult> = (0..5)
            .map(|i| trial("none", i, &[Some(1000 * (i as u64 + 6))]))
            .collect();
        let g = grade(
            &exp,
            &trials,
            &[Run {
                experiment: &other,
                trials: &none,
            }],
        );
        assert_eq!(g[2].verdict, Verdict::Reproduced, "{:?}", g[2].reasons);
        assert_eq!(g[2].comparisons[0].b, "other/none");
    }

    #[test]
    fn per_rank_tables_need_their_share_of_ranks() {
        let src = r#"Experiment(name: "x", seed: 1, trials: 5, max_time: 10000, stop: AllFound,
    sources: ["g.fcm"], defaults: (graph: "g", world: "w", knowledge: None, robots: 5),
    conditions: [(name: "a"), (name: "b")],
    published: [PerRank(claim: "a faster", source: "s", a: "a", b: "b", alternative: Less,
        lower: "a", share: 0.8, rows: [(ranks: (1, 5), p: Below(0.05), class: Large)])],
)"#;
        let exp = parse_experiment(FileId(0), src).0.unwrap();
        // a's k-th robot below b's at ranks 1-4, level with it at rank 5.
        let mut trials = Vec::new();
        for i in 0..5u32 {
            let i = i as u64;
            let a: Vec<Option<u64>> = (1..=5)
                .map(|k| Some(if k == 5 { 50_000 + i } else { 100 * k + i }))
                .collect();
            let b: Vec<Option<u64>> = (1..=5)
                .map(|k| Some(if k == 5 { 50_000 + i } else { 1000 * k + i }))
                .collect();
            trials.push(trial("a", i as u32, &a));
            trials.push(trial("b", i as u32, &b));
        }
        let g = grade(&exp, &trials, &[]);
        assert_eq!(g[0].fcmsim, "4 of 5 ranks reproduced");
        assert_eq!(g[0].verdict, Verdict::Reproduced);
        assert_eq!(g[0].comparisons[4].verdict, Verdict::NotReproduced);
        assert_eq!(
            failing_ranks(&g[0].comparisons),
            "5 (direction+significance+effect size)"
        );
        // At share 1 the same table fails, and says which rank and why.
        let strict = parse_experiment(FileId(0), &src.replace("share: 0.8", "share: 1"))
            .0
            .unwrap();
        let g = grade(&strict, &trials, &[]);
        assert_eq!(g[0].verdict, Verdict::NotReproduced);
        assert!(g[0].reasons[0].starts_with("4 of 5 ranks reproduced, 5 needed; failing: 5 ("));
    }

    #[test]
    fn the_advantage_is_zero_where_not_significant_or_negligible() {
        // Rank 1: b is 100 s later everywhere (significant, large): advantage 100 s. Rank 2:
        // the same values (negligible): 0. Mean over ranks: 50 s.
        let a1: Vec<f64> = (0..20).map(f64::from).collect();
        let b1: Vec<f64> = a1.iter().map(|x| x + 100.0).collect();
        let got = advantage(&[(a1.clone(), b1), (a1.clone(), a1)]);
        assert!((got - 50.0).abs() < 1e-9, "{got}");
    }
}
