//! Experiment commands: `run`, `report`, `merge`.
//!
//! A run directory holds `experiment.ron` (the definition as run), `run.json` (seed and trial
//! count actually used), `trials.csv` (one row per robot per finished trial, appended and
//! flushed as each trial ends), and, at the end, `summary.json`, `report.md` and SVG plots.
//! An experiment whose controllers have a landmark node also has `meetings.csv` (one row per
//! NEAR/FAR meeting), written before the trial's rows of `trials.csv`: a trial is finished when
//! its `trials.csv` rows are, and then its meetings are complete too. Other experiments have
//! no `meetings.csv` at all.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;

use crate::check;
use crate::cli::files;
use crate::cli::{CmdResult, FAILED, Failure, Format, OK};
use crate::diag::{Diagnostic, FileId, SourceMap};
use crate::experiment::results::{self, TrialResult};
use crate::experiment::runner::{self, Job, Shard};
use crate::experiment::spec::{Experiment, parse_experiment};
use crate::experiment::trial::{self, Prepared};

/// An experiment file loaded with the sources it names.
pub struct ExperimentLoad {
    pub sources: SourceMap,
    pub diagnostics: Vec<Diagnostic>,
    pub experiment: Option<Experiment>,
    /// One per condition, in order, when there are no errors.
    pub prepared: Vec<Prepared>,
    pub text: String,
}

/// Loads an experiment: its sources (paths relative to the experiment file) are checked, the
/// experiment file is validated, and every condition is prepared (graph compiled, world and
/// knowledge resolved, overrides applied). Every problem becomes a diagnostic.
pub fn load_experiment(path: &Path) -> Result<ExperimentLoad, Failure> {
    let text = files::read(path)?;
    // Parse first in a scratch map, to learn the sources.
    let mut scratch = SourceMap::new();
    let f0 = scratch.add(files::display(path), text.as_str());
    let (exp, mut diags) = parse_experiment(f0, &text);
    let Some(exp) = exp else {
        return Ok(ExperimentLoad {
            sources: scratch,
            diagnostics: diags,
            experiment: None,
            prepared: Vec::new(),
            text,
        });
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    let roots: Vec<PathBuf> = exp
        .sources
        .iter()
        .map(|s| check::session::normalise(&dir.join(s)))
        .collect();
    // A source that does not exist is reported at its entry in `sources`, not as an empty
    // file of its own, so the message says which line of the experiment to fix.
    let missing: Vec<Diagnostic> = exp
        .sources
        .iter()
        .zip(&roots)
        .filter(|(_, root)| !root.is_file())
        .map(|(s, root)| {
            let needle = format!("\"{s}\"");
            let start = text.find(&needle).unwrap_or(0);
            let end = if start == 0 && !text.starts_with(&needle) {
                text.find('\n').unwrap_or(text.len())
            } else {
                start + needle.len()
            };
            Diagnostic::error(
                "import-not-found",
                crate::diag::Span::new(f0, start, end),
                format!("source `{}` does not exist", files::display(root)),
            )
            .with_label("no such file")
            .with_help("source paths are relative to the experiment file")
        })
        .collect();
    if !missing.is_empty() {
        diags.extend(missing);
        return Ok(ExperimentLoad {
            sources: scratch,
            diagnostics: diags,
            experiment: None,
            prepared: Vec::new(),
            text,
        });
    }
    let mut loader = crate::cli::lang::disk_loader();
    let mut checked = check::check(&roots, &mut loader);
    // The experiment file joins the checked sources' map, so that every diagnostic renders
    // from one map; re-run validation there so its spans carry the right file id.
    let file: FileId = checked
        .program
        .sources
        .add(files::display(path), text.as_str());
    let (exp, exp_diags) = parse_experiment(file, &text);
    diags = checked.diagnostics.clone();
    diags.extend(exp_diags);
    let Some(exp) = exp else {
        return Ok(ExperimentLoad {
            sources: checked.program.sources,
            diagnostics: diags,
            experiment: None,
            prepared: Vec::new(),
            text,
        });
    };
    let mut prepared = Vec::new();
    if !checked.has_errors() {
        for c in &exp.conditions {
            match trial::prepare(&checked, c, c.span) {
                Ok(p) => prepared.push(p),
                Err(e) => {
                    for mut d in e {
                        narrow(&mut d, &text, &exp, c.span);
                        if !diags.contains(&d) {
                            diags.push(d);
                        }
                    }
                }
            }
        }
    }
    checked.diagnostics.clear();
    Ok(ExperimentLoad {
        sources: checked.program.sources,
        diagnostics: diags,
        experiment: Some(exp),
        prepared,
        text,
    })
}

/// Moves a diagnostic that `prepare` placed on a condition's name onto the value it is about:
/// the first name quoted in its message (`` `one_to_none` ``) that the file spells as a string,
/// preferably inside the condition's own entry, else before the conditions (in `defaults`).
fn narrow(d: &mut Diagnostic, text: &str, exp: &Experiment, at: crate::diag::Span) {
    if d.primary.span != at {
        return;
    }
    let start = at.start as usize;
    // The condition's entry ends where the next condition (in file order) is named.
    let end = exp
        .conditions
        .iter()
        .map(|c| c.span.start as usize)
        .filter(|&s| s > start)
        .min()
        .unwrap_or(text.len())
        .min(text.len());
    let first_condition = exp
        .conditions
        .iter()
        .map(|c| c.span.start as usize)
        .min()
        .unwrap_or(0)
        .min(text.len());
    let names: Vec<&str> = d.message.split('`').skip(1).step_by(2).collect();
    let find = |lo: usize, hi: usize| {
        names.iter().find_map(|n| {
            let needle = format!("\"{n}\"");
            text.get(lo..hi)?
                .find(&needle)
                .map(|i| (lo + i, lo + i + needle.len()))
        })
    };
    if let Some((s, e)) = find(start, end).or_else(|| find(0, first_condition)) {
        d.primary.span = crate::diag::Span::new(at.file, s, e);
        if d.primary.message.is_empty() {
            d.primary.message = format!(
                "in condition `{}`",
                text[start..at.end as usize].trim_matches('"')
            );
        }
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The experiment file (RON).
    experiment: PathBuf,
    /// Trials per condition, instead of the file's.
    #[arg(long)]
    trials: Option<u32>,
    /// Root seed, instead of the file's.
    #[arg(long)]
    seed: Option<u64>,
    /// Parallel jobs (default: every core).
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Output folder (default: out/EXPERIMENT-NAME).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Run only shard K of N (1-based), e.g. 2/4; merge the shards with `fcmsim merge`.
    #[arg(long)]
    shard: Option<String>,
    /// Continue an interrupted run in --out: run only the trials missing from its trials.csv.
    #[arg(long)]
    resume: bool,
    /// Print no progress.
    #[arg(long, short)]
    quiet: bool,
}

/// Settings a run was made with, stored as `run.json` so `report` and `merge` can rebuild it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct RunInfo {
    seed: u64,
    trials: u32,
    shard: Option<String>,
}

fn apply_run_info(exp: &mut Experiment, info: &RunInfo) {
    exp.seed = info.seed;
    exp.trials = info.trials;
}

fn condition_sizes(exp: &Experiment) -> BTreeMap<String, u32> {
    exp.conditions
        .iter()
        .map(|c| (c.name.clone(), c.robots))
        .collect()
}

fn order(exp: &Experiment) -> Vec<String> {
    exp.conditions.iter().map(|c| c.name.clone()).collect()
}

/// Reads the finished trials of `dir/trials.csv` (none if absent), with their meetings from
/// `dir/meetings.csv` when that exists.
fn read_trials(
    dir: &Path,
    exp: &Experiment,
) -> Result<BTreeMap<(String, u32), TrialResult>, Failure> {
    let path = dir.join("trials.csv");
    if !path.exists() {
        return Ok(BTreeMap::new());
    }
    let text = files::read(&path)?;
    let mut trials = results::parse_csv(&text, &condition_sizes(exp))
        .map_err(|e| Failure::usage(format!("{}: {e}", files::display(&path))))?;
    // Trials beyond the configured count (a run with more trials) are not this run's.
    trials.retain(|(_, t), _| *t < exp.trials);
    let meetings = dir.join(MEETINGS);
    if meetings.exists() {
        let found = results::parse_meetings_csv(&files::read(&meetings)?)
            .map_err(|e| Failure::usage(format!("{}: {e}", files::display(&meetings))))?;
        results::attach_meetings(&mut trials, found);
    }
    Ok(trials)
}

/// The meetings file's name.
const MEETINGS: &str = "meetings.csv";

/// Writes the canonical trials.csv, summary.json, report.md and plots of `trials`.
fn finish(
    dir: &Path,
    exp: &Experiment,
    trials: &BTreeMap<(String, u32), TrialResult>,
) -> Result<(), Failure> {
    files::write(
        &dir.join("trials.csv"),
        &results::canonical_csv(&order(exp), trials.values()),
    )?;
    if trials.values().any(|t| t.meetings.is_some()) {
        files::write(
            &dir.join(MEETINGS),
            &results::canonical_meetings_csv(&order(exp), trials.values()),
        )?;
    }
    let all: Vec<TrialResult> = trials.values().cloned().collect();
    let report = crate::report::build(exp, &all).map_err(|e| Failure::failed(e.to_string()))?;
    files::write(&dir.join("summary.json"), &report.summary_json)?;
    files::write(&dir.join("report.md"), &report.markdown)?;
    for (name, _, svg) in &report.plots {
        files::write(&dir.join(name), svg)?;
    }
    Ok(())
}

impl RunArgs {
    pub fn run(self) -> CmdResult {
        let shard = self
            .shard
            .as_deref()
            .map(Shard::parse)
            .transpose()
            .map_err(Failure::usage)?;
        if self.trials == Some(0) {
            return Err(Failure::usage("--trials must be at least 1"));
        }
        let load = load_experiment(&self.experiment)?;
        let counts =
            files::print_diagnostics(&load.diagnostics, &load.sources, Format::Human, false);
        if counts.errors > 0 {
            eprintln!(
                "{}: {} error(s); nothing was run",
                files::display(&self.experiment),
                counts.errors
            );
            return Ok(FAILED);
        }
        let Some(mut exp) = load.experiment else {
            return Ok(FAILED);
        };
        let info = RunInfo {
            seed: self.seed.unwrap_or(exp.seed),
            trials: self.trials.unwrap_or(exp.trials),
            shard: self.shard.clone(),
        };
        apply_run_info(&mut exp, &info);
        let dir = self
            .out
            .unwrap_or_else(|| PathBuf::from("out").join(&exp.name));

        // Never overwrite finished trials: a second run into the same folder must resume.
        let stored = dir.join("run.json");
        let csv = dir.join("trials.csv");
        if csv.exists() && !self.resume {
            return Err(Failure::usage(format!(
                "{} exists: add --resume to finish that run, or choose another --out",
                files::display(&csv)
            )));
        }
        // The stored definition must be the one being resumed: trials of another definition
        // (another cap, other conditions) would be silently mixed with this one's.
        let stored_def = dir.join("experiment.ron");
        if self.resume && stored_def.exists() && files::read(&stored_def)? != load.text {
            return Err(Failure::usage(format!(
                "--resume: {} differs from {}; resume with the definition the run was made with, or choose another --out",
                files::display(&stored_def),
                files::display(&self.experiment)
            )));
        }
        if self.resume && stored.exists() {
            let before: RunInfo = serde_json::from_str(&files::read(&stored)?)
                .map_err(|e| Failure::usage(format!("{}: {e}", files::display(&stored))))?;
            if before != info {
                return Err(Failure::usage(format!(
                    "--resume: {} was made with seed {}, {} trials, shard {:?}; this run asks for seed {}, {} trials, shard {:?}",
                    files::display(&dir),
                    before.seed,
                    before.trials,
                    before.shard,
                    info.seed,
                    info.trials,
                    info.shard
                )));
            }
        }
        files::write(&dir.join("experiment.ron"), &load.text)?;
        files::write(
            &stored,
            &(serde_json::to_string_pretty(&info).unwrap_or_default() + "\n"),
        )?;

        let done = read_trials(&dir, &exp)?;
        let done_keys: BTreeSet<(String, u32)> = done.keys().cloned().collect();
        let jobs = runner::plan_jobs(&exp, shard, &done_keys);
        let threads = self
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));

        // Rewrite the files canonically (drops torn rows of an interrupted run, and meetings of
        // trials that did not finish), then append.
        let append = |path: &Path| {
            OpenOptions::new().append(true).open(path).map_err(|e| {
                Failure::usage(format!("cannot append to {}: {e}", files::display(path)))
            })
        };
        files::write(&csv, &results::canonical_csv(&order(&exp), done.values()))?;
        let trials_file = append(&csv)?;
        let meetings_path = dir.join(MEETINGS);
        let meetings_file = if load.prepared.iter().any(|p| !p.plan.landmarks.is_empty()) {
            files::write(
                &meetings_path,
                &results::canonical_meetings_csv(&order(&exp), done.values()),
            )?;
            Some(append(&meetings_path)?)
        } else {
            None
        };
        let sink = Mutex::new((trials_file, meetings_file));
        let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
        let progress = Progress::new(jobs.len(), self.quiet, &exp.name, done.len());
        let t0 = Instant::now();
        let prepared = &load.prepared;
        let exp_ref = &exp;
        runner::run_parallel(
            &jobs,
            threads,
            |job: Job| {
                let cond = &exp_ref.conditions[job.condition];
                let seed = runner::trial_seed(exp_ref.seed, &cond.name, job.trial);
                prepared[job.condition].run(job.trial, seed)
            },
            |_job, result| {
                match result {
                    Ok(t) => {
                        let rows = t.to_csv();
                        // NOTE: one write and a flush per trial, under the lock: a killed run
                        // leaves whole trials (and at most one torn last line, dropped on resume).
                        // Meetings go first, so a trial in trials.csv has all its meetings.
                        let mut files = sink.lock().unwrap_or_else(|e| e.into_inner());
                        let (trials_file, meetings_file) = &mut *files;
                        let written = match meetings_file {
                            Some(m) => m
                                .write_all(t.meetings_csv().as_bytes())
                                .and_then(|_| m.flush())
                                .map_err(|e| format!("cannot write {MEETINGS}: {e}")),
                            None => Ok(()),
                        }
                        .and_then(|_| {
                            trials_file
                                .write_all(rows.as_bytes())
                                .and_then(|_| trials_file.flush())
                                .map_err(|e| format!("cannot write trials.csv: {e}"))
                        });
                        if let Err(e) = written {
                            errors.lock().unwrap_or_else(|e| e.into_inner()).push(e);
                        }
                    }
                    Err(e) => errors
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(e.to_string()),
                }
                progress.tick();
            },
        )
        .map_err(|e| Failure::usage(format!("cannot start {threads} worker threads: {e}")))?;
        progress.finish();
        drop(sink);
        let errors = errors.into_inner().unwrap_or_else(|e| e.into_inner());
        for e in &errors {
            eprintln!("error: {e}");
        }
        let all = read_trials(&dir, &exp)?;
        finish(&dir, &exp, &all)?;
        if !self.quiet {
            eprintln!(
                "{}: {} trials in {:.1} s with {} job{} -> {}",
                exp.name,
                jobs.len(),
                t0.elapsed().as_secs_f64(),
                threads,
                if threads == 1 { "" } else { "s" },
                files::display(&dir.join("report.md"))
            );
        }
        Ok(if errors.is_empty() { OK } else { FAILED })
    }
}

/// A progress bar on a terminal, plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    quiet: bool,
    name: String,
}

impl Progress {
    fn new(total: usize, quiet: bool, name: &str, already: usize) -> Progress {
        let bar = (!quiet && files::stderr_is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            let style = indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} trials, {elapsed} elapsed, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
            bar.set_style(style);
            bar.set_prefix(name.to_string());
            bar
        });
        if !quiet && bar.is_none() {
            eprintln!("{name}: {total} trials to run ({already} already done)");
        }
        Progress {
            bar,
            total,
            done: Default::default(),
            quiet,
            name: name.to_string(),
        }
    }
    fn tick(&self) {
        let n = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        match &self.bar {
            Some(b) => b.inc(1),
            None if !self.quiet => {
                let step = (self.total / 10).max(1);
                if n % step == 0 && n < self.total {
                    eprintln!("{}: {n}/{} trials", self.name, self.total);
                }
            }
            None => {}
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Loads `dir/experiment.ron` and `dir/run.json` as the run stored them.
fn stored_experiment(dir: &Path) -> Result<(Experiment, String, RunInfo), Failure> {
    let path = dir.join("experiment.ron");
    let text = files::read(&path)?;
    let mut sources = SourceMap::new();
    let file = sources.add(files::display(&path), text.as_str());
    let (exp, diags) = parse_experiment(file, &text);
    let Some(mut exp) = exp else {
        files::print_diagnostics(&diags, &sources, Format::Human, false);
        return Err(Failure::failed(format!(
            "{} is not a valid experiment",
            files::display(&path)
        )));
    };
    let info_path = dir.join("run.json");
    let info: RunInfo = serde_json::from_str(&files::read(&info_path)?)
        .map_err(|e| Failure::usage(format!("{}: {e}", files::display(&info_path))))?;
    apply_run_info(&mut exp, &info);
    Ok((exp, text, info))
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A run folder (made by `fcmsim run` or `fcmsim merge`).
    dir: PathBuf,
}

impl ReportArgs {
    pub fn run(self) -> CmdResult {
        let (exp, _, _) = stored_experiment(&self.dir)?;
        let trials = read_trials(&self.dir, &exp)?;
        finish(&self.dir, &exp, &trials)?;
        eprintln!(
            "{}: report of {} trials -> {}",
            exp.name,
            trials.len(),
            files::display(&self.dir.join("report.md"))
        );
        Ok(OK)
    }
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Run folders to merge (shards of one experiment).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The merged run folder.
    #[arg(long, short, required = true)]
    out: PathBuf,
}

impl MergeArgs {
    pub fn run(self) -> CmdResult {
        let mut merged: BTreeMap<(String, u32), TrialResult> = BTreeMap::new();
        let mut first: Option<(Experiment, String, RunInfo)> = None;
        for dir in &self.dirs {
            let (exp, text, info) = stored_experiment(dir)?;
            if let Some((e0, t0, i0)) = &first {
                if *t0 != text || i0.seed != info.seed || i0.trials != info.trials {
                    return Err(Failure::usage(format!(
                        "{} is a run of another experiment (or seed, or trial count) than {}",
                        files::display(dir),
                        files::display(&self.dirs[0])
                    )));
                }
                let _ = e0;
            }
            for (k, t) in read_trials(dir, &exp)? {
                merged.entry(k).or_insert(t);
            }
            if first.is_none() {
                first = Some((exp, text, info));
            }
        }
        let Some((exp, text, mut info)) = first else {
            return Err(Failure::usage("nothing to merge"));
        };
        info.shard = None;
        files::write(&self.out.join("experiment.ron"), &text)?;
        files::write(
            &self.out.join("run.json"),
            &(serde_json::to_string_pretty(&info).unwrap_or_default() + "\n"),
        )?;
        finish(&self.out, &exp, &merged)?;
        let expected = exp.conditions.len() * exp.trials as usize;
        eprintln!(
            "{}: merged {} of {} trials from {} folder{} -> {}",
            exp.name,
            merged.len(),
            expected,
            self.dirs.len(),
            if self.dirs.len() == 1 { "" } else { "s" },
            files::display(&self.out.join("report.md"))
        );
        Ok(OK)
    }
}
