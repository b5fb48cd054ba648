//! The markdown report (`report.md`): every condition, comparison, correlation and sweep of a
//! summary as tables, with the effect-size preset and the censoring rule spelled out.

use std::fmt::Write;

use crate::report::escape::{code, escape};
use crate::report::summary::Summary;

fn num(x: Option<f64>) -> String {
    match x {
        None => "–".into(),
        Some(v) if v != 0.0 && v.abs() < 1e-3 => format!("{v:.2e}"),
        Some(v) if v.abs() >= 1e4 => format!("{v:.0}"),
        Some(v) => format!("{v:.3}"),
    }
}

fn secs(x: Option<f64>) -> String {
    match x {
        None => "–".into(),
        Some(v) => format!("{v:.1}"),
    }
}

fn p(x: Option<f64>) -> String {
    match x {
        None => "–".into(),
        // An exact 0 (|r| = 1, or a p-value below the smallest f64) reads better than `0.0e0`.
        Some(0.0) => "0".into(),
        Some(v) if v < 1e-4 => format!("{v:.1e}"),
        Some(v) => format!("{v:.4}"),
    }
}

/// Renders the report. `plots` lists the SVG files written beside it (relative names).
pub fn render(
    summary: &Summary,
    published: &[crate::report::grade::ClaimGrade],
    plots: &[(String, String)],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", escape(&summary.experiment));
    if !summary.description.is_empty() {
        let _ = writeln!(s, "{}\n", summary.description.trim());
    }
    let _ = writeln!(
        s,
        "Seed {}. Times in seconds. Effect size: {}.",
        summary.seed, summary.effect_size_preset
    );
    let _ = writeln!(
        s,
        "Censoring: a robot that never found the target (or never learned) counts at the end of its \
         trial (the time cap, when the trial reached it); censored counts are given beside each figure.\n"
    );

    let (sanity, warning) = super::sanity::markdown(&summary.sanity);
    s.push_str(&warning);
    let _ = writeln!(s, "## Conditions\n");
    let _ = writeln!(
        s,
        "| condition | robots | trials | censored trials | robots not finding | median search | median first | median last | median learning | cap |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for c in &summary.conditions {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            escape(&c.name),
            c.robots,
            c.trials,
            c.censored,
            c.robots_censored,
            secs(c.median_search_time),
            secs(c.median_first),
            secs(c.median_last),
            if c.robots_never_learned == c.trials * c.robots as usize {
                "–".into()
            } else {
                secs(c.median_learning_time)
            },
            secs(Some(c.time_cap)),
        );
    }

    s.push('\n');
    s.push_str(&sanity);
    s.push_str(&super::grade::markdown(published));
    if !summary.comparisons.is_empty() {
        let _ = writeln!(s, "## Comparisons\n");
        let _ = writeln!(
            s,
            "Mann-Whitney U (alternative as named: `less` means a's times tend to be shorter than b's), \
             Vargha-Delaney A12 (probability that a value of a exceeds one of b), Welch t-test \
             (two-sided) with difference of means (a - b).\n"
        );
        let _ = writeln!(
            s,
            "| a | b | measure | rank | n a/b | censored a/b | median a | median b | U | p (alternative) | A12 | magnitude | t | p (t) | mean a - b |"
        );
        let _ = writeln!(
            s,
            "|---|---|---|---|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|"
        );
        for c in &summary.comparisons {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {}/{} | {}/{} | {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} |",
                escape(&c.a),
                escape(&c.b),
                c.measure,
                c.rank,
                c.n_a,
                c.n_b,
                c.censored_a,
                c.censored_b,
                secs(c.median_a),
                secs(c.median_b),
                num(c.u),
                p(c.p_value),
                c.alternative,
                num(c.a12),
                c.magnitude.unwrap_or("–"),
                num(c.t),
                p(c.t_p_value),
                secs(c.mean_difference),
            );
        }
    }

    if !summary.correlations.is_empty() {
        let _ = writeln!(s, "\n## Correlations\n");
        let _ = writeln!(s, "| condition | x | y | rank | method | n | r | p |");
        let _ = writeln!(s, "|---|---|---|---|---|---:|---:|---:|");
        for c in &summary.correlations {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                escape(&c.condition),
                c.x,
                c.y,
                c.rank,
                c.method,
                c.n,
                num(c.r),
                p(c.p_value)
            );
        }
    }

    for sw in &summary.sweeps {
        let _ = writeln!(s, "\n## Sweep {} ({})\n", code(&sw.name), sw.kind);
        match sw.kind {
            "aleatory" => {
                let _ = writeln!(s, "| trials per sample | max A12 between subsamples |");
                let _ = writeln!(s, "|---:|---:|");
                for (n, a) in &sw.aleatory {
                    let _ = writeln!(s, "| {n} | {} |", num(*a));
                }
                let _ = writeln!(
                    s,
                    "\nSmallest sample size with max A12 below the small-effect threshold: {}.",
                    sw.recommended_trials
                        .map_or("none of those tried".into(), |n| n.to_string())
                );
            }
            _ => {
                let head: Vec<String> = sw.parameters.iter().map(|p| escape(p)).collect();
                let head = head.join(" | ");
                let _ = writeln!(
                    s,
                    "| condition | {head} | median | A12 vs base | magnitude |"
                );
                let _ = writeln!(
                    s,
                    "|---|{}---:|---:|---|",
                    "---:|".repeat(sw.parameters.len())
                );
                for pt in &sw.points {
                    let vals: Vec<String> = pt.values.iter().map(|v| num(Some(*v))).collect();
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} |",
                        escape(&pt.condition),
                        vals.join(" | "),
                        secs(pt.median),
                        num(pt.a12),
                        pt.magnitude.unwrap_or("–")
                    );
                }
                if !sw.prcc.is_empty() {
                    let _ = writeln!(s, "\n| parameter | PRCC with median response | p |");
                    let _ = writeln!(s, "|---|---:|---:|");
                    for (name, c, pv) in &sw.prcc {
                        let _ = writeln!(s, "| {} | {} | {} |", escape(name), num(*c), p(*pv));
                    }
                }
            }
        }
    }

    if !summary.meetings.is_empty() {
        let _ = writeln!(s, "\n## NEAR/FAR meetings\n");
        let _ = writeln!(
            s,
            "A meeting: a robot with a far description and one with a near description, one hearing \
             the other over range-and-bearing. `robot`: neither is on the target, and the dominance \
             rule decides whatever their hop-counts (the robot holding the other description takes \
             the dominant one). `target`: the NEAR robot is on the target, and its call decides \
             (the FAR robot takes near under either rule). A pair in conflict on consecutive ticks \
             is one meeting. Distances: robot centre to target centre, metres, ground truth at the \
             meeting's first tick (rows in `meetings.csv`).\n"
        );
        let _ = writeln!(
            s,
            "| condition | kind | trials | meetings | trials with meetings | mean per trial | FAR distance min | q1 | median | q3 | max | NEAR distance median |"
        );
        let _ = writeln!(
            s,
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        let m2 = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.2}"));
        for m in &summary.meetings {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                escape(&m.condition),
                m.kind,
                m.trials,
                m.meetings,
                m.trials_with_meetings,
                num(m.mean_per_trial),
                m2(m.far_distance_min),
                m2(m.far_distance_q1),
                m2(m.far_distance_median),
                m2(m.far_distance_q3),
                m2(m.far_distance_max),
                m2(m.near_distance_median),
            );
        }
    }

    if !plots.is_empty() {
        let _ = writeln!(s, "\n## Plots\n");
        for (file, title) in plots {
            let _ = writeln!(s, "![{title}]({file})\n");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;
    use crate::experiment::results::{RobotResult, TrialResult};
    use crate::experiment::schema::parse_experiment;

    #[test]
    fn names_cannot_add_a_column_or_pass_html_through() {
        let src = r#"Experiment(
    name: "demo", seed: 7, trials: 2, max_time: 300, stop: AllFound,
    sources: ["g.fcm"],
    defaults: (graph: "g", world: "w", knowledge: None, robots: 1),
    conditions: [(name: "a|b <script>x</script>"), (name: "plain")],
    comparisons: [(a: "a|b <script>x</script>", b: "plain")],
)"#;
        let (exp, diags) = parse_experiment(FileId(0), src);
        assert!(diags.is_empty(), "{diags:?}");
        let exp = exp.unwrap();
        let trials: Vec<TrialResult> = exp
            .conditions
            .iter()
            .flat_map(|c| {
                (0..2).map(|t| TrialResult {
                    condition: c.name.clone(),
                    trial: t,
                    ticks: 100,
                    robots: vec![RobotResult {
                        search_ticks: Some(50 + t as u64),
                        behaviour_ticks: vec![("walk|run".into(), 100)],
                        ..RobotResult::default()
                    }],
                    ..TrialResult::default()
                })
            })
            .collect();
        let md = crate::report::build(&exp, &trials).unwrap().markdown;
        assert!(!md.contains("<script>"), "{md}");
        assert!(md.contains(r"a\|b &lt;script&gt;x&lt;/script&gt;"), "{md}");
        // Every row of a table has as many cells as its header.
        let cells = |l: &str| l.replace(r"\|", "").matches('|').count();
        for table in md.split("\n\n").filter(|b| b.starts_with('|')) {
            let mut lines = table.lines();
            let head = cells(lines.next().unwrap());
            for l in lines {
                assert_eq!(cells(l), head, "{l}");
            }
        }
        assert_eq!(escape("a_b-c.d"), "a_b-c.d");
    }
}
