//! `fcmsim status DIR...`: how far a run has got: trials done and due per folder (a run, or
//! the shards of one) and in all, which folders are being written, which stopped short (a
//! task that failed, was cancelled or preempted) or were left torn by a kill, and whether
//! `merge` would succeed. A folder written by `fcmsim run --slurm` stands for its shards (those
//! whose task has not started yet too) and its merged run.
//!
//! NOTE: works while the runs write. A folder is read under its shared lock when no run holds
//! it; one that a run holds (exclusively, for the whole run) is read without waiting, and
//! without the lock: every write of a run folder replaces a whole file atomically or appends
//! whole trials, so what is read is a state the folder was in, and a trial being appended at
//! that moment counts as not done yet.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use clap::Args;

use crate::cli::file_io;
use crate::cli::lock;
use crate::cli::outcome::{CmdResult, FAILED, Failure, Format, OK};
use crate::cli::run::{self, RunInfo};
use crate::cli::safe_write;
use crate::cli::slurm::{MANIFEST, Manifest};
use crate::experiment::csvio::Recovered;
use crate::experiment::runner::{self, Shard};
use crate::experiment::schema::Experiment;

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// Run folders: a run, the shard folders of one run, or a folder written by `fcmsim run
    /// --slurm` (its shards and its merged run).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output format: human or json (one object).
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// Where a folder is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
enum State {
    /// Holds every trial it is due.
    Done,
    /// A run writes it now (holds its lock).
    Running,
    /// Holds fewer trials than it is due and no run writes it: its run failed, was cancelled
    /// or preempted (or waits to be requeued); `--resume` finishes it.
    Stopped,
    /// No folder yet: the task has not started (or was cancelled before it did).
    NotStarted,
    /// Cannot be read as a run folder: `error` says why.
    Broken,
}

impl State {
    fn text(self) -> &'static str {
        match self {
            State::Done => "done",
            State::Running => "running",
            State::Stopped => "stopped",
            State::NotStarted => "not started",
            State::Broken => "broken",
        }
    }
}

/// One trial, by condition and trial index.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
struct TrialKey {
    condition: String,
    trial: u32,
}

#[derive(Debug, Clone, serde::Serialize)]
struct FolderStatus {
    path: String,
    /// `K/N` for a shard's folder.
    shard: Option<String>,
    state: State,
    done: usize,
    /// The trials the folder should hold; `None` when that cannot be known yet (a folder with
    /// no run.json, given by itself).
    due: Option<usize>,
    missing: Vec<TrialKey>,
    /// What an interrupted write left: a torn last row (which `--resume` drops) or temporary
    /// files of a killed write (which the next run removes). Empty while a run writes.
    torn: Vec<String>,
    /// Why the folder cannot be read, for `broken`.
    error: Option<String>,
    /// The newest log of the shard's array task, with its last line (`--slurm` folders).
    log: Option<String>,
    log_last_line: Option<String>,
}

#[derive(Debug, Clone, serde::Serialize)]
struct MergeStatus {
    /// Whether `fcmsim merge` of the folders would succeed now.
    ok: bool,
    /// Why not.
    message: Option<String>,
}

#[derive(Debug, Clone, serde::Serialize)]
struct Status {
    experiment: String,
    seed: u64,
    /// Trials per condition.
    trials: u32,
    /// Trials done (in any folder) and due, of the whole run.
    done: usize,
    due: usize,
    folders: Vec<FolderStatus>,
    merge: MergeStatus,
    /// The merged run of a `--slurm` folder.
    merged: Option<FolderStatus>,
    /// The command that resubmits the stopped shards of a `--slurm` folder.
    resubmit: Option<String>,
}

/// A folder to report: where, the shard it is due to hold when that is known beforehand,
/// and the scripts' folder it belongs to.
#[derive(Debug, Clone)]
struct Entry {
    path: PathBuf,
    shard: Option<Shard>,
    scripts: Option<PathBuf>,
}

/// What one folder holds, read at one moment.
struct Read {
    exp: Experiment,
    text: String,
    info: RunInfo,
    found: Recovered,
}

/// A folder as probed: running or not, and what it holds (`None`: no run.json yet).
struct Probe {
    running: bool,
    read: Result<Option<Read>, Failure>,
    temporary: Vec<String>,
}

fn read(dir: &Path) -> Result<Option<Read>, Failure> {
    if !dir.join("run.json").is_file() {
        return Ok(None);
    }
    let (exp, text, info) = run::stored_experiment(dir)?;
    let found = run::read_trials(dir, &exp, info.shard()?)?;
    Ok(Some(Read {
        exp,
        text,
        info,
        found,
    }))
}

fn probe(dir: &Path) -> Result<Probe, Failure> {
    let locked = lock::try_shared(dir, || read(dir))?;
    let running = locked.is_none();
    let read = locked.unwrap_or_else(|| read(dir));
    let temporary = if running {
        Vec::new()
    } else {
        std::fs::read_dir(dir)
            .map(|entries| {
                let mut names: Vec<String> = entries
                    .flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.ends_with(safe_write::TMP_SUFFIX))
                    .collect();
                names.sort();
                names
            })
            .unwrap_or_default()
    };
    Ok(Probe {
        running,
        read,
        temporary,
    })
}

/// A scripts' folder of `fcmsim run --slurm` and its manifest.
type Scripts = (PathBuf, Manifest);

/// The folders `dirs` stand for, and the scripts' folders among them.
fn expand(dirs: &[PathBuf]) -> Result<(Vec<Entry>, Vec<Scripts>), Failure> {
    let mut entries = Vec::new();
    let mut manifests = Vec::new();
    for d in dirs {
        if let Some(m) = Manifest::read(d)? {
            for k in 1..=m.shards {
                entries.push(Entry {
                    path: Manifest::shard_folder(d, k),
                    shard: Some(Shard { k, n: m.shards }),
                    scripts: Some(d.clone()),
                });
            }
            manifests.push((d.clone(), m));
        } else if d.join("run.json").is_file() || d.join(lock::LOCK_FILE).is_file() {
            entries.push(Entry {
                path: d.clone(),
                shard: None,
                scripts: None,
            });
        } else if d.is_dir() {
            return Err(Failure::usage(format!(
                "{} is neither a run folder (it has no run.json) nor a folder of `fcmsim run --slurm` (it has no {MANIFEST})",
                file_io::display(d)
            )));
        } else {
            return Err(Failure::usage(format!(
                "{}: no such folder",
                file_io::display(d)
            )));
        }
    }
    Ok((entries, manifests))
}

/// The newest log of array task `k` in `scripts/logs`, and its last line.
fn task_log(scripts: &Path, k: u32) -> Option<(String, Option<String>)> {
    let logs = scripts.join("logs");
    let suffix = format!("_{k}.out");
    let newest = std::fs::read_dir(&logs)
        .ok()?
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with("array-") && n.ends_with(&suffix)
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())?;
    let path = newest.path();
    let last = std::fs::read(&path).ok().and_then(|bytes| {
        String::from_utf8_lossy(&bytes)
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .map(|l| l.trim().to_string())
    });
    Some((file_io::display(&path), last))
}

fn keys(trials: &[(String, u32)]) -> Vec<TrialKey> {
    trials
        .iter()
        .map(|(c, t)| TrialKey {
            condition: c.clone(),
            trial: *t,
        })
        .collect()
}

/// The trials of shard `shard` (or all) of a run of `conditions` x `trials`, in canonical
/// order, named: what [`runner::plan_jobs`] deals, without the experiment.
fn dealt(conditions: &[String], trials: u32, shard: Option<Shard>) -> Vec<(String, u32)> {
    runner::dealt(conditions.len(), trials, shard)
        .map(|(c, t)| (conditions[c].clone(), t))
        .collect()
}

impl StatusArgs {
    pub fn run(self) -> CmdResult {
        let status = self.status()?;
        match self.format {
            Format::Json => println!(
                "{}",
                serde_json::to_string_pretty(&status).unwrap_or_default()
            ),
            Format::Human => print!("{}", human(&status)),
        }
        let broken = status
            .folders
            .iter()
            .chain(&status.merged)
            .any(|f| f.state == State::Broken);
        Ok(if broken { FAILED } else { OK })
    }

    fn status(&self) -> Result<Status, Failure> {
        let (entries, manifests) = expand(&self.dirs)?;
        let probes: Vec<Option<Probe>> = entries
            .iter()
            .map(|e| e.path.exists().then(|| probe(&e.path)).transpose())
            .collect::<Result<_, _>>()?;

        // The run they all belong to: the first folder read, else the first manifest.
        let first =
            probes
                .iter()
                .zip(&entries)
                .find_map(|(p, e)| match p.as_ref().map(|p| &p.read) {
                    Some(Ok(Some(r))) => Some((r, e)),
                    _ => None,
                });
        let (name, seed, trials, conditions) = match (&first, manifests.first()) {
            (Some((r, _)), _) => (
                r.exp.name.clone(),
                r.info.seed,
                r.info.trials,
                r.exp.conditions.iter().map(|c| c.name.clone()).collect(),
            ),
            (None, Some((_, m))) => (m.name.clone(), m.seed, m.trials, m.conditions.clone()),
            (None, None) => {
                return Err(Failure::usage(format!(
                    "{}: no run.json yet, so there is no run to report",
                    file_io::display(&entries[0].path)
                )));
            }
        };
        for (p, e) in probes.iter().zip(&entries) {
            if let (Some(Ok(Some(r))), Some((r0, e0))) = (p.as_ref().map(|p| &p.read), &first)
                && (r.text != r0.text
                    || (r.info.seed, r.info.trials) != (r0.info.seed, r0.info.trials))
            {
                return Err(Failure::usage(format!(
                    "{} is a run of another experiment (or seed, or trial count) than {}: `fcmsim status` reports the folders of one run",
                    file_io::display(&e.path),
                    file_io::display(&e0.path)
                )));
            }
        }
        for (d, m) in &manifests {
            if (&m.name, m.seed, m.trials, &m.conditions) != (&name, seed, trials, &conditions) {
                return Err(Failure::usage(format!(
                    "{}: its {MANIFEST} names a run (`{}`, seed {}, {} trials per condition) other than the one its folders hold (`{name}`, seed {seed}, {trials} trials)",
                    file_io::display(d),
                    m.name,
                    m.seed,
                    m.trials
                )));
            }
        }

        let mut held: BTreeSet<(String, u32)> = BTreeSet::new();
        let mut folders = Vec::new();
        for (p, e) in probes.iter().zip(&entries) {
            let f = folder_status(e, p.as_ref(), &conditions, trials, &mut held);
            folders.push(f);
        }
        // Shard folders given one by one: the shards of their count that none of them is.
        if manifests.is_empty() {
            let counts: BTreeSet<Option<u32>> = folders
                .iter()
                .map(|f| {
                    f.shard
                        .as_deref()
                        .and_then(|s| Shard::parse(s).ok())
                        .map(|s| s.n)
                })
                .collect();
            if let [Some(n)] = counts.into_iter().collect::<Vec<_>>()[..] {
                let present: BTreeSet<String> =
                    folders.iter().filter_map(|f| f.shard.clone()).collect();
                for k in 1..=n {
                    let s = format!("{k}/{n}");
                    if !present.contains(&s) {
                        let due = dealt(&conditions, trials, Some(Shard { k, n }));
                        folders.push(FolderStatus {
                            path: String::new(),
                            shard: Some(s),
                            state: State::NotStarted,
                            done: 0,
                            due: Some(due.len()),
                            missing: keys(&due),
                            torn: Vec::new(),
                            error: None,
                            log: None,
                            log_last_line: None,
                        });
                    }
                }
                folders.sort_by_key(|f| {
                    f.shard
                        .as_deref()
                        .and_then(|s| Shard::parse(s).ok())
                        .map_or(0, |s| s.k)
                });
            }
        }

        let all = dealt(&conditions, trials, None);
        let done = all.iter().filter(|k| held.contains(*k)).count();

        let merge = if let Some(f) = folders.iter().find(|f| f.state == State::Running) {
            MergeStatus {
                ok: false,
                message: Some(format!(
                    "not yet: {} is being written",
                    f.shard
                        .as_deref()
                        .map_or(f.path.clone(), |s| format!("shard {s} ({})", f.path))
                )),
            }
        } else {
            let dirs: Vec<PathBuf> = entries.iter().map(|e| e.path.clone()).collect();
            match run::merge_check(&dirs) {
                Ok(()) => MergeStatus {
                    ok: true,
                    message: None,
                },
                Err(f) => MergeStatus {
                    ok: false,
                    message: Some(f.message),
                },
            }
        };

        let merged = match manifests.first() {
            Some((_, m)) => {
                let out = PathBuf::from(&m.out);
                let entry = Entry {
                    path: out.clone(),
                    shard: None,
                    scripts: None,
                };
                let p = out.exists().then(|| probe(&out)).transpose()?;
                let mut ignored = BTreeSet::new();
                let mut f = folder_status(&entry, p.as_ref(), &conditions, trials, &mut ignored);
                // Before the merge, the merged run is due every trial.
                if f.state == State::NotStarted {
                    f.due = Some(all.len());
                    f.missing = keys(&all);
                }
                Some(f)
            }
            None => None,
        };
        let resubmit = manifests.first().and_then(|(d, _)| {
            let stopped: Vec<String> = folders
                .iter()
                .filter(|f| f.state == State::Stopped)
                .filter_map(|f| f.shard.as_deref().and_then(|s| s.split('/').next()))
                .map(str::to_string)
                .collect();
            (!stopped.is_empty()).then(|| {
                format!(
                    "{} {}",
                    file_io::display(&d.join("submit.sh")),
                    stopped.join(",")
                )
            })
        });
        Ok(Status {
            experiment: name,
            seed,
            trials,
            done,
            due: all.len(),
            folders,
            merge,
            merged,
            resubmit,
        })
    }
}

/// The status of one folder (`probe`: `None` when it does not exist); adds the trials it
/// holds to `held`.
fn folder_status(
    e: &Entry,
    probe: Option<&Probe>,
    conditions: &[String],
    trials: u32,
    held: &mut BTreeSet<(String, u32)>,
) -> FolderStatus {
    let log = match (&e.scripts, e.shard) {
        (Some(d), Some(s)) => task_log(d, s.k),
        _ => None,
    };
    let (log, log_last_line) = match log {
        Some((l, last)) => (Some(l), last),
        None => (None, None),
    };
    let mut f = FolderStatus {
        path: file_io::display(&e.path),
        shard: e.shard.map(|s| format!("{}/{}", s.k, s.n)),
        state: State::NotStarted,
        done: 0,
        due: e.shard.map(|s| dealt(conditions, trials, Some(s)).len()),
        missing: e
            .shard
            .map(|s| keys(&dealt(conditions, trials, Some(s))))
            .unwrap_or_default(),
        torn: Vec::new(),
        error: None,
        log,
        log_last_line,
    };
    let Some(p) = probe else {
        return f;
    };
    match &p.read {
        Err(failure) => {
            f.state = if p.running {
                State::Running
            } else {
                State::Broken
            };
            f.error = Some(failure.message.clone());
        }
        Ok(None) => {
            f.state = if p.running {
                State::Running
            } else {
                State::Stopped
            };
            if e.shard.is_none() {
                f.due = None;
            }
        }
        Ok(Some(r)) => {
            let shard = r.info.shard().ok().flatten();
            if let (Some(want), got) = (e.shard, shard)
                && got != Some(want)
            {
                f.state = State::Broken;
                f.error = Some(format!(
                    "holds {}, not shard {}/{}",
                    r.info
                        .shard
                        .as_deref()
                        .map_or("an unsharded run".to_string(), |s| format!("shard {s}")),
                    want.k,
                    want.n
                ));
                return f;
            }
            f.shard = r.info.shard.clone();
            let expected = run::expected_trials(&r.exp, shard);
            let missing: Vec<(String, u32)> = expected
                .iter()
                .filter(|k| !r.found.trials.contains_key(*k))
                .cloned()
                .collect();
            held.extend(r.found.trials.keys().cloned());
            f.done = expected.len() - missing.len();
            f.due = Some(expected.len());
            f.missing = keys(&missing);
            f.state = if p.running {
                State::Running
            } else if missing.is_empty() {
                State::Done
            } else {
                State::Stopped
            };
            if !p.running {
                f.torn = r.found.dropped.clone();
            }
        }
    }
    if !p.running {
        f.torn.extend(p.temporary.iter().map(|t| {
            format!(
                "{t}: a temporary file a killed write left (the next run in the folder removes it)"
            )
        }));
    }
    f
}

fn trial_list(keys: &[TrialKey]) -> String {
    let shown: Vec<String> = keys
        .iter()
        .take(5)
        .map(|k| format!("`{}` trial {}", k.condition, k.trial))
        .collect();
    format!(
        "{}{}",
        shown.join(", "),
        if keys.len() > shown.len() {
            format!(" and {} more", keys.len() - shown.len())
        } else {
            String::new()
        }
    )
}

/// The human form: a headline, one line per folder (with what is missing and why when it
/// stopped), the merge's verdict.
fn human(s: &Status) -> String {
    let mut out = format!(
        "{} (seed {}, {} trials per condition): {} of {} trials done{}\n",
        s.experiment,
        s.seed,
        s.trials,
        s.done,
        s.due,
        if s.done < s.due {
            format!(", {} to go", s.due - s.done)
        } else {
            String::new()
        }
    );
    let line = |f: &FolderStatus, label: &str| {
        let mut o = format!(
            "  {label:<11} {:<12} {:>12}  {}\n",
            f.state.text(),
            match f.due {
                Some(d) => format!("{} of {d}", f.done),
                None => format!("{}", f.done),
            },
            if f.path.is_empty() {
                "(no folder given)"
            } else {
                &f.path
            }
        );
        let pad = " ".repeat(14);
        if f.state == State::Stopped && !f.missing.is_empty() {
            o.push_str(&format!("{pad}missing: {}\n", trial_list(&f.missing)));
        }
        if let Some(e) = &f.error {
            o.push_str(&format!(
                "{pad}error: {}\n",
                e.replace('\n', &format!("\n{pad}"))
            ));
        }
        for t in &f.torn {
            o.push_str(&format!("{pad}torn: {t}\n"));
        }
        if matches!(f.state, State::Stopped | State::Broken)
            && let (Some(l), Some(last)) = (&f.log, &f.log_last_line)
        {
            o.push_str(&format!("{pad}log {l}: {last}\n"));
        }
        o
    };
    for f in &s.folders {
        let label = f
            .shard
            .as_deref()
            .map_or("run".to_string(), |k| format!("shard {k}"));
        out.push_str(&line(f, &label));
    }
    match (&s.merge.ok, &s.merge.message) {
        (true, _) => out.push_str("merge: would succeed\n"),
        (false, Some(m)) => out.push_str(&format!(
            "merge: would refuse: {}\n",
            m.replace('\n', "\n  ")
        )),
        (false, None) => out.push_str("merge: would refuse\n"),
    }
    if let Some(r) = &s.resubmit {
        out.push_str(&format!(
            "resubmit the stopped shards (each resumes its folder): {r}\n"
        ));
    }
    if let Some(m) = &s.merged {
        out.push_str(&line(m, "merged"));
    }
    out
}
