//! `fcmsim compare OLD NEW`: whether new results are statistically the same as old ones
//! (issue 29), per experiment and condition; the table is [`crate::report::compare`]'s.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use crate::cli::file_io;
use crate::cli::outcome::{CmdResult, FAILED, Failure, OK, USAGE};
use crate::experiment::results::TrialResult;
use crate::experiment::schema::Experiment;
use crate::report::compare::{self, Comparison, DEFAULT_RULE, Rule, Side};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CompareFormat {
    Markdown,
    Csv,
}

/// `fcmsim compare --help`'s text.
pub const LONG_ABOUT: &str = "Compare new results with old ones: per experiment and condition, the search time of \
each trial's first robot (and last, in swarms; censored at the trial's end as the report does), \
old against new: n, medians, censored and capped counts, the two-sided Mann-Whitney p and the \
Vargha-Delaney A12 = P(old > new). A condition is equivalent when |A12 - 0.5| < --a-margin and \
p > --alpha. A second table compares the other per-trial metrics the same way (not part of the \
verdict).\n\nOLD and NEW are two run folders (as `fcmsim run --out` writes them), or two folders \
of run folders (e.g. experiments/results and a scratch folder), paired by folder name.\n\nExit \
codes: 0 every outcome equivalent, 1 some not (or a condition in one run only), 2 bad input. \
More: docs/comparing-results.md.";

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The old results: a run folder, or a folder of run folders.
    old: PathBuf,
    /// The new results: a run folder, or a folder of run folders (paired with OLD's by name).
    new: PathBuf,
    /// Equivalent only when |A12 - 0.5| is below this.
    #[arg(long, default_value_t = DEFAULT_RULE.a_margin, value_name = "A")]
    a_margin: f64,
    /// Equivalent only when the Mann-Whitney p is above this.
    #[arg(long, default_value_t = DEFAULT_RULE.alpha, value_name = "P")]
    alpha: f64,
    /// What to print: a markdown table (ready for docs/) or CSV (one row per sample).
    #[arg(long, value_enum, default_value = "markdown")]
    format: CompareFormat,
    /// Compare the trials there even when some of a run's are missing.
    #[arg(long)]
    allow_partial: bool,
}

fn is_run(dir: &Path) -> bool {
    dir.join("run.json").is_file()
}

/// The run folders directly inside `dir`, by name.
fn runs_in(dir: &Path) -> Result<Vec<String>, Failure> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        Failure::usage(format!(
            "{}: cannot read the folder: {e}",
            file_io::display(dir)
        ))
    })?;
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| is_run(&e.path()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    Ok(names)
}

/// Run folders (old, new) paired, and the folders without a partner (as messages name them).
struct Paired {
    both: Vec<(PathBuf, PathBuf)>,
    unpaired: Vec<String>,
}

/// Pairs the run folders of OLD and NEW: the two folders themselves, or their subfolders by name.
fn pairs(old: &Path, new: &Path) -> Result<Paired, Failure> {
    for p in [old, new] {
        if !p.is_dir() {
            return Err(Failure::usage(format!(
                "{}: no such folder\n  help: give two run folders (`fcmsim run --out DIR`) or two folders of run folders",
                file_io::display(p)
            )));
        }
    }
    match (is_run(old), is_run(new)) {
        (true, true) => {
            return Ok(Paired {
                both: vec![(old.to_path_buf(), new.to_path_buf())],
                unpaired: Vec::new(),
            });
        }
        (true, false) | (false, true) => {
            let (run, other) = if is_run(old) { (old, new) } else { (new, old) };
            return Err(Failure::usage(format!(
                "{} is a run folder but {} is not (it has no run.json)\n  help: compare two run folders, or two folders of run folders",
                file_io::display(run),
                file_io::display(other)
            )));
        }
        (false, false) => {}
    }
    let (o, n) = (runs_in(old)?, runs_in(new)?);
    for (dir, names) in [(old, &o), (new, &n)] {
        if names.is_empty() {
            return Err(Failure::usage(format!(
                "{} is neither a run folder (it has no run.json) nor holds any\n  help: give a folder `fcmsim run --out` wrote, or one whose subfolders are such",
                file_io::display(dir)
            )));
        }
    }
    let mut both = Vec::new();
    let mut unpaired = Vec::new();
    for name in &o {
        if n.contains(name) {
            both.push((old.join(name), new.join(name)));
        } else {
            unpaired.push(format!(
                "{} (no {})",
                file_io::display(&old.join(name)),
                file_io::display(&new.join(name))
            ));
        }
    }
    for name in n.iter().filter(|name| !o.contains(name)) {
        unpaired.push(format!(
            "{} (no {})",
            file_io::display(&new.join(name)),
            file_io::display(&old.join(name))
        ));
    }
    if both.is_empty() {
        return Err(Failure::usage(format!(
            "no run folder of {} has a partner of the same name in {}: {}",
            file_io::display(old),
            file_io::display(new),
            unpaired.join(", ")
        )));
    }
    Ok(Paired { both, unpaired })
}

/// A run folder's experiment and trials. Every failure is bad input here (exit 2), an
/// experiment file with errors too: exit 1 means "not equivalent".
fn load(dir: &Path, allow_partial: bool) -> Result<(Experiment, Vec<TrialResult>), Failure> {
    crate::cli::run::load_run(dir, allow_partial, true).map_err(|f| Failure {
        code: USAGE,
        message: f.message,
    })
}

impl CompareArgs {
    pub fn run(self) -> CmdResult {
        let rule = Rule {
            a_margin: self.a_margin,
            alpha: self.alpha,
        };
        if !(rule.a_margin > 0.0 && rule.a_margin <= 0.5) {
            return Err(Failure::usage(format!(
                "--a-margin {}: expected a number in (0, 0.5], e.g. 0.06",
                rule.a_margin
            )));
        }
        if !(0.0..1.0).contains(&rule.alpha) {
            return Err(Failure::usage(format!(
                "--alpha {}: expected a number in [0, 1), e.g. 0.01",
                rule.alpha
            )));
        }
        let Paired { both, unpaired } = pairs(&self.old, &self.new)?;
        let mut all: Vec<Comparison> = Vec::new();
        for (old, new) in &both {
            let (eo, to) = load(old, self.allow_partial)?;
            let (en, tn) = load(new, self.allow_partial)?;
            let (od, nd) = (file_io::display(old), file_io::display(new));
            all.push(compare::compare(
                Side {
                    experiment: &eo,
                    trials: &to,
                    dir: &od,
                },
                Side {
                    experiment: &en,
                    trials: &tn,
                    dir: &nd,
                },
                rule,
            ));
        }
        for c in &all {
            for w in &c.warnings {
                eprintln!("warning: {w}");
            }
        }
        for u in &unpaired {
            eprintln!("warning: not compared, no partner: {u}");
        }
        match self.format {
            CompareFormat::Markdown => print!("{}", compare::markdown(&all, &unpaired, rule)),
            CompareFormat::Csv => {
                let text =
                    compare::csv(&all).map_err(|e| Failure::usage(format!("writing CSV: {e}")))?;
                print!("{text}");
            }
        }
        Ok(if all.iter().all(Comparison::all_equivalent) {
            OK
        } else {
            FAILED
        })
    }
}
