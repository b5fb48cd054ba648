//! Reports: the summary of a run, its markdown tables and SVG plots, all computed from trial
//! results alone (so `fcmsim report DIR` rebuilds them from `trials.csv`).

pub mod animation;
pub mod compare;
pub mod escape;
pub mod grade;
pub mod markdown;
pub mod plots;
pub mod render;
pub mod sanity;
pub mod served;
pub mod summary;
pub mod trace_csv;
pub mod viewer;

use crate::experiment::results::{MeetingKind, TrialResult};
use std::collections::BTreeSet;

use crate::experiment::schema::{Experiment, Measure, Plot, Rank, Sweep};
use summary::{by_condition, rank_pairs, rank_sample};

pub use plots::PlotError;
pub use summary::{Summary, summarise};

/// Everything a run writes besides `trials.csv`: file names and contents.
#[derive(Debug, Clone)]
pub struct Report {
    pub summary: Summary,
    /// The study's published findings, graded ([`grade`]).
    pub published: Vec<grade::ClaimGrade>,
    /// `summary.json` text.
    pub summary_json: String,
    /// `report.md` text.
    pub markdown: String,
    /// (file name, title, SVG text) of every plot.
    pub plots: Vec<(String, String, String)>,
}

/// Builds the summary, the markdown report and every plot the experiment asks for.
pub fn build(experiment: &Experiment, trials: &[TrialResult]) -> Result<Report, PlotError> {
    let summary = summarise(experiment, trials);
    let published = grade::grade(experiment, trials, &[]);
    let plots = draw_plots(experiment, trials, &summary)?;
    let listed: Vec<(String, String)> = plots
        .iter()
        .map(|(f, t, _)| (f.clone(), t.clone()))
        .collect();
    let markdown = markdown::render(&summary, &published, &listed);
    // `summary.json`: the summary, then the graded findings (absent when the experiment
    // states none).
    #[derive(serde::Serialize)]
    struct SummaryFile<'a> {
        #[serde(flatten)]
        summary: &'a Summary,
        #[serde(skip_serializing_if = "<[_]>::is_empty")]
        published: &'a [grade::ClaimGrade],
    }
    // NOTE: serialising plain structs of numbers and strings cannot fail.
    let summary_json = serde_json::to_string_pretty(&SummaryFile {
        summary: &summary,
        published: &published,
    })
    .unwrap_or_default()
        + "\n";
    Ok(Report {
        summary,
        published,
        summary_json,
        markdown,
        plots,
    })
}

fn slug(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    while out.contains("--") {
        out = out.replace("--", "-");
    }
    out.trim_matches('-').to_string()
}

fn draw_plots(
    experiment: &Experiment,
    trials: &[TrialResult],
    summary: &Summary,
) -> Result<Vec<(String, String, String)>, PlotError> {
    let groups = by_condition(trials);
    let empty = Vec::new();
    let of = |i: usize| {
        groups
            .get(experiment.conditions[i].name.as_str())
            .unwrap_or(&empty)
    };
    let mut out = Vec::new();
    for (n, plot) in experiment.plots.iter().enumerate() {
        let (title, svg) = match plot {
            Plot::BoxPlot {
                title,
                conditions,
                measure,
                rank,
                log,
            } => {
                let data: Vec<(String, Vec<f64>)> = conditions
                    .iter()
                    .map(|&i| {
                        let c = &experiment.conditions[i];
                        (c.name.clone(), rank_sample(of(i), c, *measure, *rank).0)
                    })
                    .collect();
                let y = summary::label(*measure);
                (
                    title.clone(),
                    plots::box_plot(title, &log_label(y, *log), &data, *log)?,
                )
            }
            Plot::RankBoxPlot {
                title,
                conditions,
                measure,
                log,
            } => {
                let mut data = Vec::new();
                for &i in conditions {
                    let c = &experiment.conditions[i];
                    for rank in [Rank::First, Rank::Middle, Rank::Last] {
                        let label = format!("{} {}", c.name, rank.label());
                        data.push((label, rank_sample(of(i), c, *measure, rank).0));
                    }
                }
                let y = summary::label(*measure);
                (
                    title.clone(),
                    plots::box_plot(title, &log_label(y, *log), &data, *log)?,
                )
            }
            Plot::Scatter {
                title,
                conditions,
                x,
                y,
            } => {
                let series: Vec<(String, Vec<(f64, f64)>)> = conditions
                    .iter()
                    .map(|&i| {
                        let c = &experiment.conditions[i];
                        let pts = (1..=c.robots)
                            .flat_map(|k| rank_pairs(of(i), c, *x, *y, Rank::Nth(k)))
                            .collect();
                        (c.name.clone(), pts)
                    })
                    .collect();
                (
                    title.clone(),
                    plots::scatter(title, summary::label(*x), summary::label(*y), &series)?,
                )
            }
            Plot::RankLines {
                title,
                comparisons,
                correlations,
            } => {
                let mut series = Vec::new();
                // The comparisons' measure names the axis (`difference of mean search time
                // (s)`), or their shared unit when they compare several.
                let measures: BTreeSet<Measure> = comparisons
                    .iter()
                    .map(|&ci| experiment.comparisons[ci].measure)
                    .collect();
                let units: BTreeSet<&str> = measures.iter().map(|m| m.column().unit).collect();
                let unit = match units.iter().collect::<Vec<_>>().as_slice() {
                    [u] if !u.is_empty() => format!(" ({u})"),
                    _ => String::new(),
                };
                let y_label = match (comparisons.is_empty(), correlations.is_empty()) {
                    (false, true) => match measures.iter().collect::<Vec<_>>().as_slice() {
                        [m] => format!("difference of mean {}{unit}", m.column().noun),
                        _ => format!("difference of means{unit}"),
                    },
                    (true, false) => "Pearson r".to_string(),
                    _ => format!("mean difference{unit} or Pearson r"),
                };
                for &ci in comparisons {
                    let cmp = &experiment.comparisons[ci];
                    let (a, b) = (
                        &experiment.conditions[cmp.a].name,
                        &experiment.conditions[cmp.b].name,
                    );
                    let pts: Vec<(f64, f64)> = summary
                        .comparisons
                        .iter()
                        .filter(|r| &r.a == a && &r.b == b)
                        .filter_map(|r| Some((r.rank.parse::<f64>().ok()?, r.mean_difference?)))
                        .collect();
                    let unit = cmp.measure.column().unit;
                    let unit = if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" ({unit})")
                    };
                    series.push((format!("mean {a} - {b}{unit}"), pts));
                }
                for &ri in correlations {
                    let cor = &experiment.correlations[ri];
                    let name = &experiment.conditions[cor.condition].name;
                    let pts: Vec<(f64, f64)> = summary
                        .correlations
                        .iter()
                        .filter(|r| &r.condition == name)
                        .filter_map(|r| Some((r.rank.parse::<f64>().ok()?, r.r?)))
                        .collect();
                    series.push((format!("r {name}"), pts));
                }
                (
                    title.clone(),
                    plots::line_plot(
                        title,
                        "rank (k-th robot to find the target)",
                        &y_label,
                        &series,
                    )?,
                )
            }
        };
        out.push((format!("{:02}-{}.svg", n + 1, slug(&title)), title, svg));
    }
    // The FAR robots' distance to the target at each meeting, one plot per kind and one box per
    // condition that had any (linear scale: distances are bounded by the arena).
    for kind in [MeetingKind::Robot, MeetingKind::Target] {
        let met: Vec<(String, Vec<f64>)> = experiment
            .conditions
            .iter()
            .map(|c| {
                let d = summary::far_distances(of_name(&groups, &c.name), kind);
                (c.name.clone(), d)
            })
            .filter(|(_, d)| !d.is_empty())
            .collect();
        if !met.is_empty() {
            let title = format!(
                "distance to the target of the FAR robot at each NEAR/FAR meeting ({})",
                kind.name()
            );
            let svg = plots::box_plot(&title, "distance to the target centre (m)", &met, false)?;
            out.push((
                format!("meetings-{}-far-distance.svg", kind.name()),
                title,
                svg,
            ));
        }
    }
    // Response against parameter, for every sweep.
    for (sw, sweep) in summary.sweeps.iter().zip(&experiment.sweeps) {
        if sw.kind == "aleatory" {
            let pts: Vec<(f64, f64)> = sw
                .aleatory
                .iter()
                .filter_map(|(n, a)| Some((*n as f64, (*a)?)))
                .collect();
            let title = format!("aleatory analysis: {}", sw.name);
            let svg = plots::line_plot(
                &title,
                "trials per sample",
                "max A12 between subsamples",
                &[("max A12".into(), pts)],
            )?;
            out.push((format!("sweep-{}.svg", slug(&sw.name)), title, svg));
            continue;
        }
        for (pi, param) in sw.parameters.iter().enumerate() {
            let pts: Vec<(f64, f64)> = sw
                .points
                .iter()
                .filter_map(|p| Some((*p.values.get(pi)?, p.median?)))
                .collect();
            let title = format!("{}: median response against {param}", sw.name);
            let svg = plots::scatter(
                &title,
                param,
                &format!("median {}", sweep_measure(sweep).label()),
                &[(sw.name.clone(), pts)],
            )?;
            out.push((
                format!("sweep-{}-{}.svg", slug(&sw.name), slug(param)),
                title,
                svg,
            ));
        }
    }
    Ok(out)
}

fn of_name<'a>(groups: &'a summary::ByCondition<'a>, name: &str) -> &'a [&'a TrialResult] {
    groups.get(name).map_or(&[], Vec::as_slice)
}

/// The measure a sweep analyses.
fn sweep_measure(sweep: &Sweep) -> Measure {
    match sweep {
        Sweep::Lhs { measure, .. }
        | Sweep::Robustness { measure, .. }
        | Sweep::Aleatory { measure, .. } => *measure,
    }
}

fn log_label(y: &str, log: bool) -> String {
    if log {
        format!("{y}, log scale")
    } else {
        y.to_string()
    }
}
