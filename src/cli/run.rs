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
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use clap::Args;

use crate::check;
use crate::cli::file_io;
use crate::cli::load::{self, ExperimentFile, ExperimentLoad};
use crate::cli::lock;
use crate::cli::outcome::{CmdResult, FAILED, Failure, Format, OK};
use crate::cli::safe_write::{self, Appender, Disk};
use crate::experiment::csvio::{self, Expect, Recovered};
use crate::experiment::provenance::Provenance;
use crate::experiment::results::TrialResult;
use crate::experiment::runner::{self, Job, Shard};
use crate::experiment::schema::Experiment;

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The experiment file (RON).
    pub(crate) experiment: PathBuf,
    /// Trials per condition, instead of the file's.
    #[arg(long)]
    pub(crate) trials: Option<u32>,
    /// Root seed, instead of the file's (decimal, or as trials.csv writes seeds: x382a8d3e3c8e0c0a).
    #[arg(long, value_parser = crate::experiment::runner::parse_seed)]
    pub(crate) seed: Option<u64>,
    /// Parallel jobs (default: every core).
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Output folder (default: out/EXPERIMENT-NAME); with --slurm, the merged run's.
    #[arg(long, short)]
    pub(crate) out: Option<PathBuf>,
    /// Run only shard K of N (1-based), e.g. 2/4; merge the shards with `fcmsim merge`.
    #[arg(long)]
    shard: Option<String>,
    /// Continue an interrupted run in --out: run only the trials missing from its trials.csv.
    #[arg(long)]
    resume: bool,
    /// With --resume: continue a run made by another fcmsim build even when it records another
    /// simulation version (or none), so that its trials and this build's could differ. Recorded
    /// in run.json and the report.
    #[arg(long, requires = "resume")]
    allow_other_build: bool,
    /// Print no progress.
    #[arg(long, short)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) slurm: SlurmArgs,
}

/// `fcmsim run --slurm`: the options of the job array it writes instead of running (the
/// scripts are written by `cli/slurm.rs`).
#[derive(Debug, Args)]
#[command(next_help_heading = "SLURM job array (write it instead of running)")]
pub struct SlurmArgs {
    /// Write a SLURM job array into DIR instead of running: array.sbatch (one shard per
    /// task, each resuming what its folder holds), merge.sbatch and submit.sh.
    #[arg(long, value_name = "DIR", requires = "shards", conflicts_with_all = ["shard", "resume", "jobs"])]
    pub(crate) slurm: Option<PathBuf>,
    /// Shards of the run, one array task each (with --slurm).
    #[arg(long, value_name = "N", requires = "slurm")]
    pub(crate) shards: Option<u32>,
    /// Partition of the tasks and of the merge (default: the cluster's default partition).
    #[arg(long, value_name = "NAME", requires = "slurm")]
    pub(crate) partition: Option<String>,
    /// Time limit of each task and of the merge, as SLURM writes it: MINUTES, HH:MM:SS,
    /// DAYS-HH[:MM[:SS]] (default: the partition's).
    #[arg(long, value_name = "LIMIT", requires = "slurm")]
    pub(crate) time: Option<String>,
    /// CPUs of each task, passed on to `fcmsim run` as --jobs.
    #[arg(long, value_name = "N", default_value_t = 1, requires = "slurm")]
    pub(crate) cpus_per_task: u32,
    /// Memory of each task and of the merge, as SLURM writes it: 500M, 4G (default: the
    /// partition's).
    #[arg(long, value_name = "SIZE", requires = "slurm")]
    pub(crate) mem: Option<String>,
    /// An extra #SBATCH option for both scripts, e.g. --sbatch=--account=proj (repeatable).
    #[arg(
        long = "sbatch",
        value_name = "OPTION",
        requires = "slurm",
        allow_hyphen_values = true
    )]
    pub(crate) extra: Vec<String>,
    /// The fcmsim binary the scripts run (default: this one).
    #[arg(long = "fcmsim", value_name = "PATH", requires = "slurm")]
    pub(crate) binary: Option<PathBuf>,
    /// Submit the job array and its merge at once (runs the submit.sh written).
    #[arg(long, requires = "slurm")]
    pub(crate) submit: bool,
}

/// Settings a run was made with, stored as `run.json` so `report` and `merge` can rebuild it,
/// and what made it ([`Provenance`]), so that `--resume` and `merge` can refuse to mix trials
/// of other sources or another fcmsim.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct RunInfo {
    pub(crate) seed: u64,
    pub(crate) trials: u32,
    pub(crate) shard: Option<String>,
    /// `None` in a `run.json` of an fcmsim from before provenance was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) provenance: Option<Provenance>,
    /// The simulation version of the build that made the trials
    /// ([`crate::experiment::provenance::SIMULATION`]); `None` before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) simulation: Option<String>,
    /// A digest of each data file's bytes as fcmsim wrote them, updated after every appended
    /// trial, on resume and by `report`: `report` and `merge` warn when a file no longer
    /// matches (a hand edit). `None` before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rows: Option<BTreeMap<String, RowsDigest>>,
    /// Each time a resume was let past a refusal (`--allow-other-build`), what it overrode.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    overridden: Vec<String>,
}

/// The SHA-256 of a data file's first `bytes` bytes: what fcmsim had written when it last
/// recorded it (an interrupted run may have appended a trial since; those rows are not
/// covered).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct RowsDigest {
    bytes: u64,
    sha256: String,
}

/// The data files a digest covers.
const DIGESTED: [&str; 3] = ["trials.csv", BEHAVIOURS, MEETINGS];

/// The digests of `dir`'s data files as they are now.
fn digests_of(dir: &Path) -> BTreeMap<String, RowsDigest> {
    DIGESTED
        .iter()
        .filter_map(|name| {
            let bytes = std::fs::read(dir.join(name)).ok()?;
            Some((
                name.to_string(),
                RowsDigest {
                    bytes: bytes.len() as u64,
                    sha256: crate::experiment::provenance::sha256_hex(&bytes),
                },
            ))
        })
        .collect()
}

/// Warnings, one per data file of `dir` that no longer holds the rows `info` recorded (or a
/// note that nothing was recorded); empty when every file matches.
fn digest_warnings(dir: &Path, info: &RunInfo) -> Vec<String> {
    let Some(rows) = &info.rows else {
        return vec![format!(
            "note: {} records no digest of its rows (an fcmsim from before digests were kept wrote it): a hand edit of its data cannot be told",
            file_io::display(&dir.join("run.json"))
        )];
    };
    let mut out = Vec::new();
    for (name, d) in rows {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).unwrap_or_default();
        let covered = bytes.get(..d.bytes as usize);
        let same =
            covered.is_some_and(|b| crate::experiment::provenance::sha256_hex(b) == d.sha256);
        if !same {
            out.push(format!(
                "warning: {} is not what fcmsim wrote: its rows differ from the digest in {} (changed by hand, or by another program?); what follows is made from the file as it is now",
                file_io::display(&path),
                file_io::display(&dir.join("run.json"))
            ));
        }
    }
    out
}

/// The digests of the data files of a run in progress, kept up to date as trials are
/// appended, so that `run.json` can be rewritten after each.
struct Digests {
    files: Vec<(String, u64, sha2::Sha256)>,
}

impl Digests {
    /// The digests of `dir`'s data files as written so far.
    fn start(dir: &Path) -> Digests {
        use sha2::Digest;
        let files = DIGESTED
            .iter()
            .filter_map(|name| {
                let bytes = std::fs::read(dir.join(name)).ok()?;
                let mut h = sha2::Sha256::new();
                h.update(&bytes);
                Some((name.to_string(), bytes.len() as u64, h))
            })
            .collect();
        Digests { files }
    }
    fn append(&mut self, name: &str, bytes: &[u8]) {
        use sha2::Digest;
        if let Some((_, len, h)) = self.files.iter_mut().find(|(n, _, _)| n == name) {
            h.update(bytes);
            *len += bytes.len() as u64;
        }
    }
    fn rows(&self) -> BTreeMap<String, RowsDigest> {
        use sha2::Digest;
        self.files
            .iter()
            .map(|(n, len, h)| {
                let d = h.clone().finalize();
                (
                    n.clone(),
                    RowsDigest {
                        bytes: *len,
                        sha256: d.iter().map(|b| format!("{b:02x}")).collect(),
                    },
                )
            })
            .collect()
    }
}

/// `run.json`'s text.
fn run_json(info: &RunInfo) -> String {
    serde_json::to_string_pretty(info).unwrap_or_default() + "\n"
}

impl RunInfo {
    pub(crate) fn shard(&self) -> Result<Option<Shard>, Failure> {
        self.shard
            .as_deref()
            .map(Shard::parse)
            .transpose()
            .map_err(|e| Failure::usage(format!("run.json: {e}")))
    }
}

fn apply_run_info(exp: &mut Experiment, info: &RunInfo) {
    exp.seed = info.seed;
    exp.trials = info.trials;
}

fn order(exp: &Experiment) -> Vec<String> {
    exp.conditions.iter().map(|c| c.name.clone()).collect()
}

/// The path of `to` relative to the folder `from` (both as given, relative to the current
/// folder or absolute), with `/` separators: how provenance names a source, so that it does
/// not depend on the folder fcmsim was started from.
fn relative(from: &Path, to: &Path) -> String {
    let abs = |p: &Path| {
        check::session::normalise(&std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()))
    };
    let (from, to) = (abs(from), abs(to));
    let a: Vec<_> = from.components().collect();
    let b: Vec<_> = to.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..a.len() {
        out.push("..");
    }
    for c in &b[common..] {
        out.push(c);
    }
    file_io::display(&out)
}

/// The provenance of a loaded experiment run by this build.
pub(crate) fn provenance_of(path: &Path, load: &ExperimentLoad) -> Provenance {
    let dir = path.parent().unwrap_or(Path::new(""));
    let own = file_io::display(path);
    let sources = load
        .sources
        .files()
        .filter(|(_, f)| f.name != own)
        .map(|(_, f)| (relative(dir, Path::new(&f.name)), &*f.text));
    // NOTE: `Debug` spells every number exactly (shortest round-trip form), so this text, and
    // its hash, changes exactly when a parameter does.
    let params: String = load
        .prepared
        .iter()
        .map(|p| {
            format!(
                "{}: robots {}, stop {:?}, max_ticks {}, {:?}\n",
                p.name, p.robots, p.stop, p.max_ticks, p.params
            )
        })
        .collect();
    let name = path
        .file_name()
        .map_or(own.clone(), |n| n.to_string_lossy().into_owned());
    Provenance::new((&name, &load.text), sources, &params)
}

/// Every trial the folder should hold: the run's (or its shard's) in canonical order.
pub(crate) fn expected_trials(exp: &Experiment, shard: Option<Shard>) -> Vec<(String, u32)> {
    runner::plan_jobs(exp, shard, &BTreeSet::new())
        .into_iter()
        .map(|j| (exp.conditions[j.condition].name.clone(), j.trial))
        .collect()
}

/// Reads and validates the finished trials of `dir/trials.csv` (none if absent), with their
/// meetings from `dir/meetings.csv` when that exists. What an interrupted append left is
/// dropped and described in [`Recovered::dropped`]; anything else that does not belong to the
/// run is an error naming file and line.
pub(crate) fn read_trials(
    dir: &Path,
    exp: &Experiment,
    shard: Option<Shard>,
) -> Result<Recovered, Failure> {
    let expect = Expect {
        experiment: exp,
        shard,
    };
    let refuse = |path: &Path, e: csvio::CsvError| {
        Failure::usage(format!(
            "{}: {e}\n  help: this is not what the run wrote; restore the file, or run again into a new --out",
            file_io::display(path)
        ))
    };
    let path = dir.join("trials.csv");
    if !path.exists() {
        return Ok(Recovered::default());
    }
    let text = file_io::read(&path)?;
    let mut found = csvio::read_trials(&text, &file_io::display(&path), expect)
        .map_err(|e| refuse(&path, e))?;
    let meetings = dir.join(MEETINGS);
    if meetings.exists() {
        let text = file_io::read(&meetings)?;
        csvio::read_meetings(&text, &file_io::display(&meetings), expect, &mut found)
            .map_err(|e| refuse(&meetings, e))?;
    }
    // NOTE: a trials.csv of the format before behaviour_time.csv holds behaviour times itself
    // (the committed runs); one of the current format needs its behaviour_time.csv.
    let behaviours = dir.join(BEHAVIOURS);
    if behaviours.exists() && !found.legacy {
        let text = file_io::read(&behaviours)?;
        csvio::read_behaviours(&text, &file_io::display(&behaviours), expect, &mut found)
            .map_err(|e| refuse(&behaviours, e))?;
    } else if !found.legacy && !found.trials.is_empty() {
        return Err(Failure::usage(format!(
            "{} is missing: the behaviour times of the {} trials in {} are lost\n  help: restore it, or run again into a new --out",
            file_io::display(&behaviours),
            found.trials.len(),
            file_io::display(&path)
        )));
    }
    Ok(found)
}

/// The meetings file's name.
const MEETINGS: &str = crate::experiment::measure::MEETINGS_FILE;
/// The behaviour times' file's name.
const BEHAVIOURS: &str = crate::experiment::measure::BEHAVIOUR_FILE;

fn io_failure(path: &Path, e: std::io::Error) -> Failure {
    Failure::usage(format!("cannot write {}: {e}", file_io::display(path)))
}

/// The report's closing section: what made the run, and how complete it is.
fn provenance_markdown(info: &RunInfo, held: usize, expected: usize) -> String {
    let mut out = String::from("\n## Provenance\n\n");
    let shard = info
        .shard
        .as_deref()
        .map_or(String::new(), |s| format!(", shard {s}"));
    out.push_str(&format!(
        "Seed {}, {} trials per condition{shard}; {held} of {expected} trials{}.\n\n",
        info.seed,
        info.trials,
        if held < expected {
            " (a partial report)"
        } else {
            ""
        }
    ));
    let Some(p) = &info.provenance else {
        out.push_str("Not recorded: `run.json` was written by an fcmsim from before provenance was recorded.\n");
        return out;
    };
    out.push_str(&format!(
        "Made by fcmsim {}, commit {}.\n\n| file | SHA-256 |\n|---|---|\n",
        p.fcmsim,
        p.commit.as_deref().unwrap_or("unknown")
    ));
    out.push_str(&format!(
        "| `{}` | `{}` |\n",
        p.experiment.path, p.experiment.sha256
    ));
    for s in &p.sources {
        out.push_str(&format!("| `{}` | `{}` |\n", s.path, s.sha256));
    }
    out.push_str(&format!("| simulator parameters | `{}` |\n", p.sim_params));
    if let Some(sim) = &info.simulation {
        out.push_str(&format!("\nSimulation version `{sim}`.\n"));
    }
    for o in &info.overridden {
        out.push_str(&format!("\nResumed past a refusal: {o}.\n"));
    }
    out
}

/// Writes the canonical trials.csv, summary.json, report.md (with its provenance) and plots of
/// `trials`.
fn finish(
    disk: &Disk,
    dir: &Path,
    exp: &Experiment,
    info: &RunInfo,
    trials: &BTreeMap<(String, u32), TrialResult>,
    expected: usize,
    record: bool,
) -> Result<(), Failure> {
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        disk.write(&path, text).map_err(|e| io_failure(&path, e))
    };
    // NOTE: side files first, trials.csv last, as a run appends: a trial in trials.csv has
    // its rows in the others.
    write(
        BEHAVIOURS,
        &csvio::canonical_behaviours_csv(&order(exp), trials.values()),
    )?;
    let meetings = trials.values().any(|t| t.meetings.is_some()) || dir.join(MEETINGS).exists();
    if meetings {
        write(
            MEETINGS,
            &csvio::canonical_meetings_csv(&order(exp), trials.values()),
        )?;
    }
    write(
        "trials.csv",
        &csvio::canonical_csv(&order(exp), trials.values()),
    )?;
    write(DATAPACKAGE, &datapackage_json(exp, meetings))?;
    let all: Vec<TrialResult> = trials.values().cloned().collect();
    let report = crate::report::build(exp, &all).map_err(|e| Failure::failed(e.to_string()))?;
    write("summary.json", &report.summary_json)?;
    let markdown = report.markdown + &provenance_markdown(info, trials.len(), expected);
    write("report.md", &markdown)?;
    for (name, _, svg) in &report.plots {
        write(name, svg)?;
    }
    // The data files are as fcmsim wrote them: record it (unless the caller found them
    // changed, so that the warning stays until the run is made again).
    if record {
        let mut info = info.clone();
        info.rows = Some(digests_of(dir));
        write("run.json", &run_json(&info))?;
    }
    Ok(())
}

/// The data dictionary's file name.
const DATAPACKAGE: &str = "datapackage.json";

/// The run folder's data dictionary (`datapackage.json`), from the measure table.
fn datapackage_json(exp: &Experiment, meetings: bool) -> String {
    let mut files = vec!["trials.csv", BEHAVIOURS];
    if meetings {
        files.push(MEETINGS);
    }
    files.extend(["summary.json", "run.json", "experiment.ron", "report.md"]);
    let package = crate::experiment::measure::datapackage(&exp.name, &files);
    serde_json::to_string_pretty(&package).unwrap_or_default() + "\n"
}

/// Prints what an interrupted append had left and was dropped.
fn print_dropped(found: &Recovered) {
    for d in &found.dropped {
        eprintln!("note: {d}");
    }
}

/// Takes `dir`'s lock exclusively for `f`, after removing temporary files that a killed
/// process left there.
fn locked<R>(dir: &Path, f: impl FnOnce() -> Result<R, Failure>) -> Result<R, Failure> {
    lock::with_lock(dir, lock::Mode::Exclusive, || {
        for name in safe_write::sweep(dir) {
            eprintln!(
                "note: removed {}, a temporary file an interrupted write left",
                file_io::display(&dir.join(name))
            );
        }
        f()
    })?
}

/// Loads the experiment `path` and prints its diagnostics; `None` when it has errors (then
/// nothing was `done`, the message says).
pub(crate) fn load_checked(
    path: &Path,
    done: &str,
) -> Result<Option<(ExperimentLoad, Experiment)>, Failure> {
    let load = load::experiment(path, &mut load::Reader::default())?;
    let counts = file_io::print_diagnostics(&load.diagnostics, &load.sources, Format::Human, false);
    if counts.errors > 0 {
        eprintln!(
            "{}: {} error(s); nothing was {done}",
            file_io::display(path),
            counts.errors
        );
        return Ok(None);
    }
    Ok(load.experiment.clone().map(|exp| (load, exp)))
}

/// Refuses a `--trials` of 0 or beyond the limit.
pub(crate) fn check_trials(trials: Option<u32>) -> Result<(), Failure> {
    if trials == Some(0) {
        return Err(Failure::usage("--trials must be at least 1"));
    }
    if let Some(t) = trials.filter(|&t| t > crate::experiment::schema::MAX_TRIALS) {
        return Err(Failure::usage(format!(
            "--trials {t} is beyond the limit of {} trials per condition",
            crate::experiment::schema::MAX_TRIALS
        )));
    }
    Ok(())
}

impl RunArgs {
    pub fn run(self) -> CmdResult {
        self.run_on(&Disk::real())
    }

    pub(crate) fn run_on(self, disk: &Disk) -> CmdResult {
        let shard = self
            .shard
            .as_deref()
            .map(Shard::parse)
            .transpose()
            .map_err(Failure::usage)?;
        check_trials(self.trials)?;
        let Some((load, mut exp)) = load_checked(&self.experiment, "run")? else {
            return Ok(FAILED);
        };
        let info = RunInfo {
            seed: self.seed.unwrap_or(exp.seed),
            trials: self.trials.unwrap_or(exp.trials),
            shard: self.shard.clone(),
            provenance: Some(provenance_of(&self.experiment, &load)),
            simulation: Some(crate::experiment::provenance::SIMULATION.into()),
            rows: None,
            overridden: Vec::new(),
        };
        apply_run_info(&mut exp, &info);
        let dir = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&exp.name));
        locked(&dir, || {
            self.run_locked(disk, &dir, &load, &exp, info, shard)
        })
    }

    fn run_locked(
        &self,
        disk: &Disk,
        dir: &Path,
        load: &ExperimentLoad,
        exp: &Experiment,
        mut info: RunInfo,
        shard: Option<Shard>,
    ) -> CmdResult {
        // Never overwrite finished trials: a second run into the same folder must resume.
        let stored = dir.join("run.json");
        let csv = dir.join("trials.csv");
        if csv.exists() && !self.resume {
            return Err(Failure::usage(format!(
                "{} exists: add --resume to finish that run, or choose another --out",
                file_io::display(&csv)
            )));
        }
        // The stored definition must be the one being resumed: trials of another definition
        // (another cap, other conditions) would be silently mixed with this one's.
        let stored_def = dir.join("experiment.ron");
        if self.resume && stored_def.exists() && file_io::read(&stored_def)? != load.text {
            return Err(Failure::usage(format!(
                "--resume: {} differs from {}; resume with the definition the run was made with, or choose another --out",
                file_io::display(&stored_def),
                file_io::display(&self.experiment)
            )));
        }
        if self.resume && stored.exists() {
            let before: RunInfo = serde_json::from_str(&file_io::read(&stored)?)
                .map_err(|e| Failure::usage(format!("{}: {e}", file_io::display(&stored))))?;
            if (before.seed, before.trials, &before.shard) != (info.seed, info.trials, &info.shard)
            {
                return Err(Failure::usage(format!(
                    "--resume: {} was made with seed {}, {} trials, shard {:?}; this run asks for seed {}, {} trials, shard {:?}",
                    file_io::display(dir),
                    before.seed,
                    before.trials,
                    before.shard,
                    info.seed,
                    info.trials,
                    info.shard
                )));
            }
            let overridden = refuse_other_provenance(
                "--resume",
                &stored,
                (before.provenance.as_ref(), before.simulation.as_deref()),
                (info.provenance.as_ref(), info.simulation.as_deref()),
                self.allow_other_build,
            )?;
            for w in digest_warnings(dir, &before) {
                eprintln!("--resume: {w}");
            }
            info.overridden = before.overridden.clone();
            info.overridden.extend(overridden);
        }
        let info = &info;
        let write =
            |path: &Path, text: &str| disk.write(path, text).map_err(|e| io_failure(path, e));
        write(&dir.join("experiment.ron"), &load.text)?;
        write(&stored, &run_json(info))?;

        let done = read_trials(dir, exp, shard)?;
        for d in &done.dropped {
            eprintln!("--resume: {d}");
        }
        let done_keys: BTreeSet<(String, u32)> = done.trials.keys().cloned().collect();
        let mut jobs = runner::plan_jobs(exp, shard, &done_keys);
        runner::longest_first(exp, &mut jobs);
        let threads = self
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));

        // Rewrite the files canonically (drops torn rows of an interrupted run, and meetings of
        // trials that did not finish), then append.
        let append = |path: &Path| {
            disk.append_to(path).map_err(|e| {
                Failure::usage(format!("cannot append to {}: {e}", file_io::display(path)))
            })
        };
        let behaviours_path = dir.join(BEHAVIOURS);
        write(
            &behaviours_path,
            &csvio::canonical_behaviours_csv(&order(exp), done.trials.values()),
        )?;
        let behaviours_file = append(&behaviours_path)?;
        let meetings_path = dir.join(MEETINGS);
        let meetings_file = if load
            .prepared
            .iter()
            .any(|p| p.plan.landmarks().next().is_some())
        {
            write(
                &meetings_path,
                &csvio::canonical_meetings_csv(&order(exp), done.trials.values()),
            )?;
            Some(append(&meetings_path)?)
        } else {
            None
        };
        write(
            &dir.join(DATAPACKAGE),
            &datapackage_json(exp, meetings_file.is_some()),
        )?;
        write(
            &csv,
            &csvio::canonical_csv(&order(exp), done.trials.values()),
        )?;
        let trials_file = append(&csv)?;
        // The digest of the rows, in run.json: of the files as rewritten, then after each trial.
        let digests = Digests::start(dir);
        let with_rows = |digests: &Digests| RunInfo {
            rows: Some(digests.rows()),
            ..info.clone()
        };
        write(&stored, &run_json(&with_rows(&digests)))?;
        let sink = Mutex::new((trials_file, meetings_file, behaviours_file, digests));
        let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
        // The first write error stops the run: no trial after it is simulated or written.
        let write_error: Mutex<Option<String>> = Mutex::new(None);
        let stopped = AtomicBool::new(false);
        let progress = Progress::new(jobs.len(), self.quiet, &exp.name, done.trials.len());
        let t0 = Instant::now();
        let prepared = &load.prepared;
        runner::run_parallel(
            &jobs,
            threads,
            |job: Job| {
                if stopped.load(Ordering::Relaxed) {
                    return None;
                }
                let cond = &exp.conditions[job.condition];
                let seed = runner::trial_seed(exp.seed, &cond.name, job.trial);
                Some(prepared[job.condition].run(job.trial, seed))
            },
            |_job, result| {
                match result {
                    None => {}
                    Some(Ok(t)) => {
                        // NOTE: one append per file and trial, under the lock: a killed run
                        // leaves whole trials (and at most one torn last line, dropped on
                        // resume); a failed append is cut back and stops the run. Meetings go
                        // first, so a trial in trials.csv has all its meetings.
                        let mut files = sink.lock().unwrap_or_else(|e| e.into_inner());
                        if stopped.load(Ordering::Relaxed) {
                            return;
                        }
                        let (trials_file, meetings_file, behaviours_file, digests) = &mut *files;
                        let written =
                            append_trial(&t, trials_file, behaviours_file, meetings_file.as_mut())
                                .and_then(|texts| {
                                    for (name, text) in
                                        [BEHAVIOURS, MEETINGS, "trials.csv"].iter().zip(&texts)
                                    {
                                        digests.append(name, text.as_bytes());
                                    }
                                    disk.write(&stored, &run_json(&with_rows(digests))).map_err(
                                        |e| {
                                            format!(
                                                "cannot write {}: {e}",
                                                file_io::display(&stored)
                                            )
                                        },
                                    )
                                });
                        if let Err(e) = written {
                            stopped.store(true, Ordering::Relaxed);
                            *write_error.lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
                        }
                    }
                    Some(Err(e)) => errors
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
        if let Some(e) = write_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
            return Err(Failure::usage(format!(
                "{e}\n  the run stopped there: every trial before it is kept whole in {}; once the cause is fixed, finish it with `fcmsim run {} --resume --out {}`{}",
                file_io::display(&csv),
                file_io::display(&self.experiment),
                file_io::display(dir),
                self.shard
                    .as_deref()
                    .map_or(String::new(), |s| format!(" --shard {s}"))
            )));
        }
        let all = read_trials(dir, exp, shard)?;
        print_dropped(&all);
        let expected = expected_trials(exp, shard).len();
        finish(disk, dir, exp, info, &all.trials, expected, true)?;
        if !self.quiet {
            eprintln!(
                "{}: {} trials in {:.1} s with {} job{} -> {}",
                exp.name,
                jobs.len(),
                t0.elapsed().as_secs_f64(),
                threads,
                if threads == 1 { "" } else { "s" },
                file_io::display(&dir.join("report.md"))
            );
        }
        Ok(if errors.is_empty() { OK } else { FAILED })
    }
}

/// Appends one trial: its behaviour times, its meetings, then its rows; if a later append
/// fails, the earlier ones are cut back too, so every file ends at the same trial. Returns
/// what it appended to each (behaviour times, meetings, rows).
fn append_trial(
    t: &TrialResult,
    trials: &mut Appender,
    behaviours: &mut Appender,
    meetings: Option<&mut Appender>,
) -> Result<[String; 3], String> {
    let texts = [t.behaviours_csv(), t.meetings_csv(), t.to_csv()];
    let rows = &texts[2];
    let b_before = behaviours.len();
    behaviours.append(texts[0].as_bytes())?;
    let cut_behaviours = |b: &mut Appender| {
        let _ = b.truncate(b_before);
    };
    match meetings {
        Some(m) => {
            let before = m.len();
            m.append(texts[1].as_bytes())
                .inspect_err(|_| cut_behaviours(behaviours))?;
            trials.append(rows.as_bytes()).inspect_err(|_| {
                let _ = m.truncate(before);
                cut_behaviours(behaviours);
            })?;
        }
        None => trials
            .append(rows.as_bytes())
            .inspect_err(|_| cut_behaviours(behaviours))?,
    }
    Ok(texts)
}

/// Refuses when `now` is not the provenance `before` (stored in `stored`) recorded, naming
/// every difference; but another build (version or commit) of the same simulation version
/// ([`crate::experiment::provenance::SIMULATION`]) with the same sources makes the same
/// trials and passes, and `allow` lets any other build pass. Returns what `allow` let past,
/// to be recorded.
pub(crate) fn refuse_other_provenance(
    what: &str,
    stored: &Path,
    before: (Option<&Provenance>, Option<&str>),
    now: (Option<&Provenance>, Option<&str>),
    allow: bool,
) -> Result<Vec<String>, Failure> {
    let ((Some(before), sim_before), (Some(now), sim_now)) = (before, now) else {
        return Err(Failure::usage(format!(
            "{what}: {} records no provenance (it was written by an older fcmsim), so its trials cannot be checked against these sources\n  help: run again into a new --out",
            file_io::display(stored)
        )));
    };
    let build_only = Provenance {
        fcmsim: now.fcmsim.clone(),
        commit: now.commit.clone(),
        ..before.clone()
    };
    let diffs = build_only.differences(now);
    if !diffs.is_empty() {
        return Err(Failure::usage(format!(
            "{what}: the trials in {} were made from other sources:\n{}\n  help: trials of different sources cannot be mixed; restore them, or run again into a new --out",
            file_io::display(stored.parent().unwrap_or(Path::new(""))),
            diffs
                .iter()
                .map(|d| format!("  - {d}"))
                .collect::<Vec<_>>()
                .join("\n")
        )));
    }
    let other_build = before.differences(now);
    if other_build.is_empty() || (sim_before.is_some() && sim_before == sim_now) {
        return Ok(Vec::new());
    }
    let why = format!(
        "{}, and it records {} while this build's is {}",
        other_build.join("; "),
        sim_before.map_or("no simulation version".to_string(), |s| format!(
            "simulation version {s}"
        )),
        sim_now.unwrap_or("unknown")
    );
    if allow {
        return Ok(vec![format!("{what} with --allow-other-build: {why}")]);
    }
    Err(Failure::usage(format!(
        "{what}: the trials in {} may differ from this build's: {why}\n  help: run again into a new --out; or, if the simulation is known to be unchanged, add --allow-other-build (recorded in run.json)",
        file_io::display(stored.parent().unwrap_or(Path::new("")))
    )))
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
        let bar = (!quiet && file_io::stderr_is_terminal()).then(|| {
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
                if n.is_multiple_of(step) && n < self.total {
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
pub(crate) fn stored_experiment(dir: &Path) -> Result<(Experiment, String, RunInfo), Failure> {
    let path = dir.join("experiment.ron");
    let file = ExperimentFile::read(&path)?;
    let Some(mut exp) = file.experiment.clone() else {
        file_io::print_diagnostics(&file.diagnostics, &file.sources(), Format::Human, false);
        return Err(Failure::failed(format!(
            "{} is not a valid experiment",
            file_io::display(&path)
        )));
    };
    let info_path = dir.join("run.json");
    let info: RunInfo = serde_json::from_str(&file_io::read(&info_path)?)
        .map_err(|e| Failure::usage(format!("{}: {e}", file_io::display(&info_path))))?;
    apply_run_info(&mut exp, &info);
    Ok((exp, file.text, info))
}

/// The refusal of a folder with missing trials.
fn missing_failure(
    what: &str,
    exp: &Experiment,
    held: &BTreeMap<(String, u32), TrialResult>,
    expected: &[(String, u32)],
    help: String,
) -> Failure {
    missing_failure_by_shard(what, exp, held, expected, None, help)
}

/// [`missing_failure`], naming the missing trials shard by shard when `shards` gives the shard
/// count of the folders and which folder holds each shard.
fn missing_failure_by_shard(
    what: &str,
    exp: &Experiment,
    held: &BTreeMap<(String, u32), TrialResult>,
    expected: &[(String, u32)],
    shards: Option<(u32, &BTreeMap<u32, &Path>)>,
    help: String,
) -> Failure {
    let missing: Vec<&(String, u32)> = expected.iter().filter(|k| !held.contains_key(*k)).collect();
    let listed = match shards {
        None => format!(" ({})", trial_list(&missing)),
        Some((n, folders)) => {
            let mut by_shard: BTreeMap<u32, Vec<&(String, u32)>> = BTreeMap::new();
            for &k in &missing {
                let c = exp
                    .conditions
                    .iter()
                    .position(|c| c.name == k.0)
                    .unwrap_or(0);
                by_shard
                    .entry(runner::shard_of(exp, c, k.1, n))
                    .or_default()
                    .push(k);
            }
            by_shard
                .iter()
                .map(|(s, trials)| {
                    let due =
                        runner::plan_jobs(exp, Some(Shard { k: *s, n }), &BTreeSet::new()).len();
                    match folders.get(s) {
                        None => format!(
                            "\n  - shard {s}/{n}: no folder of it was given (its {due} trials: {})",
                            trial_list(trials)
                        ),
                        Some(dir) => format!(
                            "\n  - shard {s}/{n} ({}): {} of its {due} trials missing ({})",
                            file_io::display(dir),
                            trials.len(),
                            trial_list(trials)
                        ),
                    }
                })
                .collect()
        }
    };
    Failure::failed(format!(
        "{what}: {} of the {} trials of `{}` are there, {} missing{listed}\n  help: {help}",
        expected.len() - missing.len(),
        expected.len(),
        exp.name,
        missing.len(),
    ))
}

/// The first five of `trials`, named, and `...` for the rest.
fn trial_list(trials: &[&(String, u32)]) -> String {
    let shown: Vec<String> = trials
        .iter()
        .take(5)
        .map(|(c, t)| format!("`{c}` trial {t}"))
        .collect();
    format!(
        "{}{}",
        shown.join(", "),
        if trials.len() > shown.len() {
            ", ..."
        } else {
            ""
        }
    )
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A run folder (made by `fcmsim run` or `fcmsim merge`).
    dir: PathBuf,
    /// Report the trials there even when some of the run's are missing (the report says so).
    #[arg(long)]
    allow_partial: bool,
}

impl ReportArgs {
    pub fn run(self) -> CmdResult {
        self.run_on(&Disk::real())
    }

    pub(crate) fn run_on(self, disk: &Disk) -> CmdResult {
        if !self.dir.join("run.json").is_file() {
            return Err(Failure::usage(format!(
                "{} is not a run folder (it has no run.json)",
                file_io::display(&self.dir)
            )));
        }
        locked(&self.dir, || {
            let (exp, _, info) = stored_experiment(&self.dir)?;
            let shard = info.shard()?;
            let found = read_trials(&self.dir, &exp, shard)?;
            print_dropped(&found);
            let warnings = digest_warnings(&self.dir, &info);
            for w in &warnings {
                eprintln!("{w}");
            }
            if found.legacy {
                eprintln!(
                    "note: {} is in the format before behaviour_time.csv (behaviour times in one column, seeds in decimal); the report rewrites it in the current one",
                    file_io::display(&self.dir.join("trials.csv"))
                );
            }
            let changed = warnings.iter().any(|w| w.starts_with("warning"));
            let expected = expected_trials(&exp, shard);
            if found.trials.len() < expected.len() && !self.allow_partial {
                return Err(missing_failure(
                    &file_io::display(&self.dir),
                    &exp,
                    &found.trials,
                    &expected,
                    "finish the run with `fcmsim run EXPERIMENT --resume --out DIR`, or pass --allow-partial for a report of the trials there".into(),
                ));
            }
            finish(
                disk,
                &self.dir,
                &exp,
                &info,
                &found.trials,
                expected.len(),
                !changed,
            )?;
            eprintln!(
                "{}: report of {} of {} trials -> {}",
                exp.name,
                found.trials.len(),
                expected.len(),
                file_io::display(&self.dir.join("report.md"))
            );
            Ok(OK)
        })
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
    /// Merge even when the folders do not hold every trial of the run (the report says so).
    #[arg(long)]
    allow_partial: bool,
}

/// Whether `fcmsim merge DIRS` would merge (reading the folders without their locks): the
/// refusal merge would give, if any.
pub(crate) fn merge_check(dirs: &[PathBuf]) -> Result<(), Failure> {
    let args = MergeArgs {
        dirs: dirs.to_vec(),
        out: PathBuf::new(),
        allow_partial: false,
    };
    args.collect().map(|_| ())
}

impl MergeArgs {
    pub fn run(self) -> CmdResult {
        self.run_on(&Disk::real())
    }

    pub(crate) fn run_on(self, disk: &Disk) -> CmdResult {
        let same = |a: &Path, b: &Path| {
            std::fs::canonicalize(a).is_ok_and(|a| std::fs::canonicalize(b).is_ok_and(|b| a == b))
        };
        if let Some(d) = self.dirs.iter().find(|d| same(d, &self.out)) {
            return Err(Failure::usage(format!(
                "--out {} is one of the folders to merge ({}); merge into a new folder",
                file_io::display(&self.out),
                file_io::display(d)
            )));
        }
        // Read and check every input under their shared locks first: a refused merge creates
        // nothing.
        // (Only folders that hold a run are locked: locking creates the folder.)
        let runs: Vec<PathBuf> = self
            .dirs
            .iter()
            .filter(|d| d.join("run.json").is_file())
            .cloned()
            .collect();
        let (exp, text, info, merged, expected) =
            lock::with_shared_locks(&runs, || self.collect())??;
        locked(&self.out, || {
            let write = |name: &str, text: &str| {
                let path = self.out.join(name);
                disk.write(&path, text).map_err(|e| io_failure(&path, e))
            };
            write("experiment.ron", &text)?;
            write("run.json", &run_json(&info))?;
            finish(disk, &self.out, &exp, &info, &merged, expected, true)?;
            eprintln!(
                "{}: merged {} of {} trials from {} folder{} -> {}",
                exp.name,
                merged.len(),
                expected,
                self.dirs.len(),
                if self.dirs.len() == 1 { "" } else { "s" },
                file_io::display(&self.out.join("report.md"))
            );
            Ok(OK)
        })
    }

    /// The stored experiment, its text, the merged run's settings, the merged trials and how
    /// many the run has; or why the folders do not merge.
    #[allow(clippy::type_complexity)]
    fn collect(
        &self,
    ) -> Result<
        (
            Experiment,
            String,
            RunInfo,
            BTreeMap<(String, u32), TrialResult>,
            usize,
        ),
        Failure,
    > {
        let mut merged: BTreeMap<(String, u32), (TrialResult, &Path)> = BTreeMap::new();
        let mut first: Option<(Experiment, String, RunInfo)> = None;
        // The shards the folders hold (shard -> folder) while all are shards of one count.
        let mut shards: Option<(u32, BTreeMap<u32, &Path>)> = Some((0, BTreeMap::new()));
        // NOTE: a folder that holds no run is refused; but when the others lack trials too,
        // the refusal names them, shard by shard (a shard whose task never started has no
        // folder, or one with nothing in it).
        let not_runs: Vec<&PathBuf> = self
            .dirs
            .iter()
            .filter(|d| !d.join("run.json").is_file())
            .collect();
        let not_run_failure = |d: &Path| {
            Failure::usage(format!(
                "{} is not a run folder (it has no run.json)",
                file_io::display(d)
            ))
        };
        for dir in self.dirs.iter().filter(|d| !not_runs.contains(d)) {
            let (exp, text, info) = stored_experiment(dir)?;
            shards = match (shards, info.shard()?) {
                (Some((n, mut folders)), Some(s)) if n == 0 || n == s.n => {
                    folders.entry(s.k).or_insert(dir);
                    Some((s.n, folders))
                }
                _ => None,
            };
            if let Some((_, t0, i0)) = &first {
                if *t0 != text || i0.seed != info.seed || i0.trials != info.trials {
                    return Err(Failure::usage(format!(
                        "{} is a run of another experiment (or seed, or trial count) than {}",
                        file_io::display(dir),
                        file_io::display(&self.dirs[0])
                    )));
                }
                refuse_other_provenance(
                    &format!("merge of {}", file_io::display(&self.dirs[0])),
                    &dir.join("run.json"),
                    (i0.provenance.as_ref(), i0.simulation.as_deref()),
                    (info.provenance.as_ref(), info.simulation.as_deref()),
                    false,
                )?;
            } else if info.provenance.is_none() {
                refuse_other_provenance(
                    "merge",
                    &dir.join("run.json"),
                    (None, None),
                    (None, None),
                    false,
                )?;
            }
            for w in digest_warnings(dir, &info) {
                eprintln!("{w}");
            }
            let found = read_trials(dir, &exp, info.shard()?)?;
            print_dropped(&found);
            for (k, t) in found.trials {
                match merged.get(&k) {
                    Some((other, from)) if *other != t => {
                        return Err(Failure::usage(format!(
                            "`{}` trial {} differs between {} and {}, runs of the same sources: one of them was changed",
                            k.0,
                            k.1,
                            file_io::display(from),
                            file_io::display(dir)
                        )));
                    }
                    Some(_) => {}
                    None => {
                        merged.insert(k, (t, dir));
                    }
                }
            }
            if first.is_none() {
                first = Some((exp, text, info));
            }
        }
        let Some((exp, text, mut info)) = first else {
            return Err(match not_runs.first() {
                Some(d) => not_run_failure(d),
                None => Failure::usage("nothing to merge"),
            });
        };
        let merged: BTreeMap<(String, u32), TrialResult> =
            merged.into_iter().map(|(k, (t, _))| (k, t)).collect();
        let expected = expected_trials(&exp, None);
        let incomplete = merged.len() < expected.len();
        if let (Some(d), false) = (not_runs.first(), incomplete && !self.allow_partial) {
            return Err(not_run_failure(d));
        }
        if incomplete && !self.allow_partial {
            let mut help = String::new();
            if !not_runs.is_empty() {
                help.push_str(&format!(
                    "{} hold{} no run (no run.json); ",
                    not_runs
                        .iter()
                        .map(|d| file_io::display(d))
                        .collect::<Vec<_>>()
                        .join(", "),
                    if not_runs.len() == 1 { "s" } else { "" }
                ));
            }
            help.push_str("merge every shard (and finish interrupted ones with `fcmsim run ... --resume`), or pass --allow-partial");
            return Err(missing_failure_by_shard(
                &format!(
                    "merge of {} folder{}",
                    self.dirs.len(),
                    if self.dirs.len() == 1 { "" } else { "s" }
                ),
                &exp,
                &merged,
                &expected,
                shards.as_ref().map(|(n, f)| (*n, f)),
                help,
            ));
        }
        info.shard = None;
        info.rows = None;
        Ok((exp, text, info, merged, expected.len()))
    }
}

/// A run folder's experiment (with the seed and trial count it was run with) and its finished
/// trials, read under its lock, for `fcmsim grade`. Refuses a folder that is not a run folder,
/// or one missing trials unless `allow_partial`. With `trials` false only the experiment is
/// read (an experiment with nothing to grade needs no trials).
pub(super) fn load_run(
    dir: &Path,
    allow_partial: bool,
    trials: bool,
) -> Result<(Experiment, Vec<TrialResult>), Failure> {
    if !dir.join("run.json").is_file() {
        return Err(Failure::usage(format!(
            "{} is not a run folder (it has no run.json)",
            file_io::display(dir)
        )));
    }
    locked(dir, || {
        let (exp, _, info) = stored_experiment(dir)?;
        if !trials {
            return Ok((exp, Vec::new()));
        }
        let shard = info.shard()?;
        let found = read_trials(dir, &exp, shard)?;
        print_dropped(&found);
        let expected = expected_trials(&exp, shard);
        if found.trials.len() < expected.len() && !allow_partial {
            return Err(missing_failure(
                &file_io::display(dir),
                &exp,
                &found.trials,
                &expected,
                "finish the run with `fcmsim run EXPERIMENT --resume --out DIR`, or pass --allow-partial to grade the trials there".into(),
            ));
        }
        Ok((exp, found.trials.into_values().collect()))
    })
}
