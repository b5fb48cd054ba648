//! `fcmsim grade`: the study's published findings graded on one or more run folders, and
//! which verdicts flip between runs of one experiment made with different `--seed`.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::cli::file_io;
use crate::cli::load::ExperimentFile;
use crate::cli::outcome::{CmdResult, Failure, OK};
use crate::experiment::results::TrialResult;
use crate::experiment::schema::Experiment;
use crate::report::grade::{self, ClaimGrade, Run, Verdict, cell};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GradeFormat {
    Markdown,
    Json,
}

#[derive(Debug, Args)]
pub struct GradeArgs {
    /// Run folders (made by `fcmsim run` or `fcmsim merge`). Several runs of one experiment
    /// (different `--seed`) are graded side by side, and a claim whose verdict differs
    /// between them is marked unstable.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Experiment files whose `published` findings replace those of the run folders'
    /// `experiment.ron` (matched by experiment name): grade runs made before the findings
    /// were written into the file.
    #[arg(long, num_args = 1..)]
    findings: Vec<PathBuf>,
    /// What to print.
    #[arg(long, value_enum, default_value = "markdown")]
    format: GradeFormat,
    /// Grade the trials there even when some of a run's are missing.
    #[arg(long)]
    allow_partial: bool,
}

/// One run folder, graded.
#[derive(Debug, serde::Serialize)]
struct Graded {
    experiment: String,
    dir: String,
    seed: u64,
    trials: u32,
    grades: Vec<ClaimGrade>,
}

impl GradeArgs {
    pub fn run(self) -> CmdResult {
        let mut findings: BTreeMap<String, Experiment> = BTreeMap::new();
        for path in &self.findings {
            let file = ExperimentFile::read(path)?;
            let Some(exp) = file.experiment else {
                file_io::print_diagnostics(
                    &file.diagnostics,
                    &file.sources(),
                    crate::cli::outcome::Format::Human,
                    false,
                );
                return Err(Failure::failed(format!(
                    "{} is not a valid experiment",
                    file_io::display(path)
                )));
            };
            findings.insert(exp.name.clone(), exp);
        }
        // Every run's experiment first: a run's trials are read when it has claims or a claim
        // of another run needs its conditions (`b_from`).
        let mut heads: Vec<Experiment> = Vec::new();
        for dir in &self.dirs {
            let (mut exp, _) = crate::cli::run::load_run(dir, self.allow_partial, false)?;
            if let Some(f) = findings.get(&exp.name) {
                exp.published = f.published.clone();
            }
            heads.push(exp);
        }
        let mut runs: Vec<(String, Experiment, Vec<TrialResult>)> = Vec::new();
        let mut nothing: Vec<String> = Vec::new();
        for (dir, head) in self.dirs.iter().zip(heads.iter()) {
            let needed = !head.published.is_empty() || heads.iter().any(|e| needs(e, &head.name));
            if !needed {
                nothing.push(head.name.clone());
                continue;
            }
            let (mut exp, trials) = crate::cli::run::load_run(dir, self.allow_partial, true)?;
            exp.published = head.published.clone();
            runs.push((file_io::display(dir), exp, trials));
        }
        let others: Vec<Run> = runs
            .iter()
            .map(|(_, e, t)| Run {
                experiment: e,
                trials: t,
            })
            .collect();
        let graded: Vec<Graded> = runs
            .iter()
            .filter(|(_, e, _)| !e.published.is_empty())
            .map(|(dir, e, t)| Graded {
                experiment: e.name.clone(),
                dir: dir.clone(),
                seed: e.seed,
                trials: e.trials,
                grades: grade::grade(e, t, &others),
            })
            .collect();
        nothing.sort();
        nothing.dedup();
        match self.format {
            GradeFormat::Json => {
                let text = serde_json::to_string_pretty(&graded).unwrap_or_default();
                println!("{text}");
            }
            GradeFormat::Markdown => print!("{}", markdown(&graded, &nothing)),
        }
        Ok(OK)
    }
}

/// Whether an experiment's claims name a condition of `name`'s run.
fn needs(exp: &Experiment, name: &str) -> bool {
    use crate::experiment::schema::ClaimKind;
    exp.published.iter().any(|c| match &c.kind {
        ClaimKind::Compare(s) => s.b.from.as_deref() == Some(name),
        _ => false,
    })
}

fn short(v: Verdict) -> &'static str {
    match v {
        Verdict::Reproduced => "reproduced",
        Verdict::NotReproduced => "not reproduced",
        Verdict::NotGraded => "not graded",
    }
}

/// The table of every claim: per experiment, its first run's figures and verdict, the other
/// runs' verdicts, and whether they agree.
fn markdown(graded: &[Graded], nothing: &[String]) -> String {
    let mut s = String::new();
    // Experiments in the order first given; runs of one experiment in the order given.
    let mut order: Vec<&str> = Vec::new();
    for g in graded {
        if !order.contains(&g.experiment.as_str()) {
            order.push(&g.experiment);
        }
    }
    let most_runs = order
        .iter()
        .map(|e| graded.iter().filter(|g| &g.experiment == e).count())
        .max()
        .unwrap_or(0);
    let mut totals: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
    let mut flips = 0;
    let mut claims = 0;
    let _ = write!(
        s,
        "| experiment | claim | source | the study | fcmsim | verdict |"
    );
    for i in 1..most_runs {
        let _ = write!(s, " run {} |", i + 1);
    }
    if most_runs > 1 {
        s.push_str(" stable |");
    }
    s.push('\n');
    s.push_str("|---|---|---|---|---|---|");
    for _ in 1..most_runs {
        s.push_str("---|");
    }
    if most_runs > 1 {
        s.push_str("---|");
    }
    s.push('\n');
    for e in &order {
        let runs: Vec<&Graded> = graded.iter().filter(|g| &g.experiment == e).collect();
        let first = runs[0];
        for (i, g) in first.grades.iter().enumerate() {
            claims += 1;
            let _ = write!(
                s,
                "| {} (seed {}) | {} | {} | {} | {} | {} |",
                e,
                first.seed,
                cell(&g.claim),
                cell(&g.source),
                cell(&g.study),
                cell(&g.fcmsim),
                cell(&g.verdict_text())
            );
            let verdicts: Vec<Verdict> = runs
                .iter()
                .filter_map(|r| r.grades.get(i).map(|g| g.verdict))
                .collect();
            for r in runs.iter().skip(1) {
                let v = r.grades.get(i).map_or("–", |g| short(g.verdict));
                let _ = write!(s, " {v} (seed {}) |", r.seed);
            }
            for _ in runs.len()..most_runs {
                s.push_str(" – |");
            }
            if most_runs > 1 {
                let stable = verdicts.windows(2).all(|w| w[0] == w[1]);
                if !stable {
                    flips += 1;
                }
                s.push_str(if runs.len() < 2 {
                    " – |"
                } else if stable {
                    " yes |"
                } else {
                    " **unstable** |"
                });
            }
            s.push('\n');
            for (k, r) in runs.iter().enumerate() {
                let t = totals.entry(k).or_default();
                t.0 += 1;
                if r.grades.get(i).map(|g| g.verdict) == Some(Verdict::Reproduced) {
                    t.1 += 1;
                }
            }
        }
    }
    s.push('\n');
    let per_experiment: Vec<String> = order
        .iter()
        .map(|e| {
            let first = graded.iter().find(|g| &g.experiment == e);
            let t = first.map(|g| grade::tally(&g.grades)).unwrap_or_default();
            format!("{e} {}/{}", t.reproduced, t.claims)
        })
        .collect();
    if let Some((n, good)) = totals.get(&0) {
        let _ = writeln!(
            s,
            "**{good} of {n} claims reproduced** by the first run of each experiment ({}).",
            per_experiment.join(", ")
        );
    }
    for (k, (n, good)) in totals.iter().skip(1) {
        let _ = writeln!(
            s,
            "Run {}: {good} of {n} claims of the experiments with that many runs reproduced.",
            k + 1
        );
    }
    if most_runs > 1 {
        let _ = writeln!(
            s,
            "{flips} of {claims} claims flip between runs (unstable: a verdict that holds on one seed only is not a reproduction)."
        );
    }
    if !nothing.is_empty() {
        let _ = writeln!(
            s,
            "\nNo published findings to grade: {}.",
            nothing.join(", ")
        );
    }
    s
}
