//! `fcmsim run EXPERIMENT --slurm DIR --shards N`: a SLURM job array instead of a run.
//!
//! DIR gets three plain scripts, a manifest and two folders:
//! - `array.sbatch`: task K of `--array=1-N` runs `fcmsim run EXPERIMENT --shard K/N --resume
//!   --out DIR/shards/K`, so a task that is requeued, preempted or resubmitted runs only the
//!   trials its folder is missing;
//! - `merge.sbatch`: `fcmsim merge DIR/shards/{1..N} --out OUT`;
//! - `submit.sh [TASKS] [--wait]`: submits the array (or the tasks TASKS of it), then the merge
//!   with `--dependency=afterok:` on it, and prints both job ids;
//! - `slurm.json`: what `fcmsim status DIR` reads (the experiment, the shard count, the merged
//!   folder);
//! - `logs/` (one log per task and per merge) and `shards/`.
//!
//! Every path in the scripts is absolute, and every option is checked before anything is
//! written: a refusal writes nothing.

use std::path::{Path, PathBuf};

use crate::cli::file_io;
use crate::cli::outcome::{CmdResult, FAILED, Failure, OK, USAGE};
use crate::cli::run::{self, RunArgs, RunInfo};
use crate::cli::safe_write::Disk;
use crate::experiment::runner;

/// The manifest's name inside the scripts' folder.
pub const MANIFEST: &str = "slurm.json";
/// The scripts written, by name.
const SCRIPTS: [&str; 3] = ["array.sbatch", "merge.sbatch", "submit.sh"];

/// What `fcmsim status` needs to know of a job array: stored as `DIR/slurm.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The experiment file, absolute.
    pub experiment: String,
    /// The experiment's name.
    pub name: String,
    pub seed: u64,
    /// Trials per condition.
    pub trials: u32,
    /// The conditions, in order.
    pub conditions: Vec<String>,
    /// Shards: the array's tasks 1..=shards.
    pub shards: u32,
    /// The merged run folder, absolute.
    pub out: String,
    /// The fcmsim binary the scripts run, absolute.
    pub fcmsim: String,
}

impl Manifest {
    /// The manifest of `dir`, if `dir` is a scripts' folder.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, Failure> {
        let path = dir.join(MANIFEST);
        if !path.is_file() {
            return Ok(None);
        }
        serde_json::from_str(&file_io::read(&path)?)
            .map(Some)
            .map_err(|e| {
                Failure::usage(format!(
                    "{}: not a manifest fcmsim wrote: {e}\n  help: write the scripts again with `fcmsim run EXPERIMENT --slurm {} --shards N`",
                    file_io::display(&path),
                    file_io::display(dir)
                ))
            })
    }

    /// The folder of shard `k` of the array written into `dir`.
    pub fn shard_folder(dir: &Path, k: u32) -> PathBuf {
        dir.join("shards").join(k.to_string())
    }
}

/// Everything the scripts say, resolved and checked.
#[derive(Debug, Clone, PartialEq)]
struct Plan {
    name: String,
    /// Absolute paths, as UTF-8 text.
    experiment: String,
    binary: String,
    dir: String,
    out: String,
    shards: u32,
    /// The `--trials` and `--seed` given (the scripts repeat exactly these).
    trials_arg: Option<u32>,
    seed_arg: Option<u64>,
    total: u64,
    cpus: u32,
    /// `#SBATCH` options for both scripts beyond the fixed ones.
    options: Vec<String>,
    fcmsim_version: String,
}

/// Writes the job array of `args` (whose `--slurm` is given).
pub fn write(args: &RunArgs) -> CmdResult {
    write_on(args, &Disk::real())
}

pub(crate) fn write_on(args: &RunArgs, disk: &Disk) -> CmdResult {
    let s = &args.slurm;
    let Some(dir) = &s.slurm else {
        return Err(Failure::usage("--shards needs --slurm DIR"));
    };
    run::check_trials(args.trials)?;
    let shards = s.shards.unwrap_or(0);
    if shards == 0 {
        return Err(Failure::usage(
            "--shards 0: a job array needs at least 1 shard",
        ));
    }
    if s.cpus_per_task == 0 {
        return Err(Failure::usage("--cpus-per-task must be at least 1"));
    }
    let mut options = Vec::new();
    if let Some(p) = &s.partition {
        options.push(format!("--partition={}", check_partition(p)?));
    }
    if let Some(t) = &s.time {
        options.push(format!("--time={}", check_time(t)?));
    }
    if let Some(m) = &s.mem {
        options.push(format!("--mem={}", check_mem(m)?));
    }
    for e in &s.extra {
        options.push(check_extra(e)?);
    }
    let binary = binary(s.binary.as_deref())?;
    if s.submit && find_on_path("sbatch").is_none() {
        return Err(Failure::usage(
            "--submit: sbatch is not on PATH, so this machine cannot submit to SLURM; nothing was written\n  help: write the scripts without --submit, then run DIR/submit.sh where SLURM's client is (a login node of the cluster)",
        ));
    }

    let Some((load, exp)) = run::load_checked(&args.experiment, "written")? else {
        return Ok(FAILED);
    };
    let seed = args.seed.unwrap_or(exp.seed);
    let trials = args.trials.unwrap_or(exp.trials);
    let total = exp.conditions.len() as u64 * u64::from(trials);
    if u64::from(shards) > total {
        return Err(Failure::usage(format!(
            "--shards {shards}: `{}` has only {total} trials ({} condition{} x {trials}), so a shard beyond the {total}th would have none\n  help: at most --shards {total}",
            exp.name,
            exp.conditions.len(),
            if exp.conditions.len() == 1 { "" } else { "s" },
        )));
    }

    let dir = absolute(dir);
    let out = absolute(
        &args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&exp.name)),
    );
    let experiment = absolute(&args.experiment);
    let text = |p: &Path, what: &str| {
        p.to_str().map(str::to_string).ok_or_else(|| {
            Failure::usage(format!(
                "{what} {} is not UTF-8 text, which a script cannot name",
                file_io::display(p)
            ))
        })
    };
    let plan = Plan {
        name: exp.name.clone(),
        experiment: text(&experiment, "the experiment")?,
        binary: text(&binary, "the binary")?,
        dir: text(&dir, "--slurm")?,
        out: text(&out, "--out")?,
        shards,
        trials_arg: args.trials,
        seed_arg: args.seed,
        total,
        cpus: s.cpus_per_task,
        options,
        fcmsim_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    // `#SBATCH --output=` cannot quote: the folder's name must need no quoting.
    if let Some(c) = plan
        .dir
        .chars()
        .find(|c| c.is_whitespace() || c.is_control() || "%'\"\\".contains(*c))
    {
        return Err(Failure::usage(format!(
            "--slurm {}: an `#SBATCH --output=` line cannot name a folder with {c:?} in its path\n  help: choose a folder whose path has no spaces, quotes, `%` or `\\`",
            plan.dir
        )));
    }
    let manifest = Manifest {
        experiment: plan.experiment.clone(),
        name: exp.name.clone(),
        seed,
        trials,
        conditions: exp.conditions.iter().map(|c| c.name.clone()).collect(),
        shards,
        out: plan.out.clone(),
        fcmsim: plan.binary.clone(),
    };

    // Nothing of another run may be in the way.
    refuse_other_scripts(&dir, &manifest)?;
    let own_binary = s.binary.is_none();
    let provenance = own_binary.then(|| run::provenance_of(&args.experiment, &load));
    let holds = |folder: &Path, shard: Option<String>, what: &str| {
        refuse_other_run(
            folder,
            what,
            &load.text,
            seed,
            trials,
            shard,
            provenance.as_ref(),
        )
    };
    holds(&out, None, "--out")?;
    for k in 1..=shards {
        holds(
            &Manifest::shard_folder(&dir, k),
            Some(format!("{k}/{shards}")),
            "the shard folder",
        )?;
    }

    let [array, merge, submit] = scripts(&plan);
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        disk.write(&path, text)
            .map_err(|e| Failure::usage(format!("cannot write {}: {e}", file_io::display(&path))))
    };
    for sub in ["logs", "shards"] {
        let path = dir.join(sub);
        std::fs::create_dir_all(&path).map_err(|e| {
            Failure::usage(format!("cannot create {}: {e}", file_io::display(&path)))
        })?;
    }
    write(SCRIPTS[0], &array)?;
    write(SCRIPTS[1], &merge)?;
    write(SCRIPTS[2], &submit)?;
    write(
        MANIFEST,
        &(serde_json::to_string_pretty(&manifest).unwrap_or_default() + "\n"),
    )?;
    let submit_path = dir.join(SCRIPTS[2]);
    make_executable(&submit_path)?;
    if !args.quiet {
        let per = runner::shard_size(total, 1, shards);
        eprintln!(
            "{}: a SLURM job array of {shards} shard{} ({total} trials, {}{per} per shard) in {}:\n  array.sbatch   {shards} task{}, {} CPU{} each (--jobs)\n  merge.sbatch   merges the shards into {}\n  submit.sh      submits the array, then the merge after it",
            exp.name,
            if shards == 1 { "" } else { "s" },
            if total.is_multiple_of(u64::from(shards)) {
                ""
            } else {
                "up to "
            },
            plan.dir,
            if shards == 1 { "" } else { "s" },
            plan.cpus,
            if plan.cpus == 1 { "" } else { "s" },
            plan.out,
        );
        if !s.submit {
            eprintln!(
                "next: {}; progress: {} status {}",
                file_io::display(&submit_path),
                plan.binary,
                plan.dir
            );
        }
    }
    if !s.submit {
        return Ok(OK);
    }
    let status = std::process::Command::new(&submit_path)
        .status()
        .map_err(|e| {
            Failure::usage(format!(
                "cannot run {}: {e}",
                file_io::display(&submit_path)
            ))
        })?;
    Ok(match status.code() {
        Some(0) => OK,
        Some(c) => u8::try_from(c).unwrap_or(FAILED),
        None => USAGE,
    })
}

/// Refuses a scripts' folder that holds the scripts of another run, or scripts fcmsim did
/// not write.
fn refuse_other_scripts(dir: &Path, now: &Manifest) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::usage(format!(
            "--slurm {}: exists and is not a folder",
            file_io::display(dir)
        )));
    }
    match Manifest::read(dir)? {
        Some(before) => {
            let same = (&before.experiment, &before.name, before.seed, before.trials)
                == (&now.experiment, &now.name, now.seed, now.trials);
            if !same {
                return Err(Failure::usage(format!(
                    "--slurm {}: holds the job array of another run (`{}` from {}, seed {}, {} trials per condition); nothing was written\n  help: choose another --slurm folder, or remove that one",
                    file_io::display(dir),
                    before.name,
                    before.experiment,
                    before.seed,
                    before.trials
                )));
            }
            Ok(())
        }
        None => match SCRIPTS.iter().find(|s| dir.join(s).exists()) {
            Some(s) => Err(Failure::usage(format!(
                "--slurm {}: holds a {s} that fcmsim did not write (there is no {MANIFEST}); nothing was written\n  help: choose another --slurm folder",
                file_io::display(dir)
            ))),
            None => Ok(()),
        },
    }
}

/// Refuses `folder` when it holds the results of another run than this one (another
/// experiment, seed, trial count or shard; or, when `provenance` is given, other sources).
fn refuse_other_run(
    folder: &Path,
    what: &str,
    text: &str,
    seed: u64,
    trials: u32,
    shard: Option<String>,
    provenance: Option<&crate::experiment::provenance::Provenance>,
) -> Result<(), Failure> {
    if !folder.exists() {
        return Ok(());
    }
    let name = file_io::display(folder);
    let help = "\n  help: choose another folder (--out for the merged run, --slurm for the shards), or remove that one";
    if !folder.is_dir() {
        return Err(Failure::usage(format!(
            "{what} {name} exists and is not a folder; nothing was written{help}"
        )));
    }
    let info_path = folder.join("run.json");
    if !info_path.is_file() {
        return match ["trials.csv", "experiment.ron"]
            .iter()
            .find(|f| folder.join(f).exists())
        {
            Some(f) => Err(Failure::usage(format!(
                "{what} {name} holds a {f} but no run.json, so its run cannot be told apart from this one; nothing was written{help}"
            ))),
            None => Ok(()),
        };
    }
    let before: RunInfo = serde_json::from_str(&file_io::read(&info_path)?).map_err(|e| {
        Failure::usage(format!(
            "{}: {e}; nothing was written{help}",
            file_io::display(&info_path)
        ))
    })?;
    let stored = folder.join("experiment.ron");
    let stored_text = if stored.is_file() {
        file_io::read(&stored)?
    } else {
        String::new()
    };
    if stored_text != text {
        let theirs = run::stored_experiment(folder)
            .map(|(e, _, _)| format!("`{}`", e.name))
            .unwrap_or_else(|_| "a run".into());
        return Err(Failure::usage(format!(
            "{what} {name} holds the results of {theirs}, another experiment (or another version of this one) than this; nothing was written{help}"
        )));
    }
    if (before.seed, before.trials, &before.shard) != (seed, trials, &shard) {
        let describe = |seed: u64, trials: u32, shard: &Option<String>| {
            format!(
                "seed {seed}, {trials} trials per condition, {}",
                shard
                    .as_deref()
                    .map_or("unsharded".to_string(), |s| format!("shard {s}"))
            )
        };
        return Err(Failure::usage(format!(
            "{what} {name} holds a run of this experiment with {}, not {}; nothing was written{help}",
            describe(before.seed, before.trials, &before.shard),
            describe(seed, trials, &shard)
        )));
    }
    if let Some(now) = provenance {
        run::refuse_other_provenance(
            "--slurm",
            &info_path,
            (before.provenance.as_ref(), before.simulation.as_deref()),
            (Some(now), Some(crate::experiment::provenance::SIMULATION)),
            false,
        )
        .map_err(|f| Failure::usage(format!("{}; nothing was written", f.message)))?;
    }
    Ok(())
}

/// The binary the scripts run: `named` (made absolute; a bare name is looked up on PATH), or
/// this one.
fn binary(named: Option<&Path>) -> Result<PathBuf, Failure> {
    let Some(p) = named else {
        return std::env::current_exe().map_err(|e| {
            Failure::usage(format!(
                "cannot tell where this fcmsim binary is ({e})\n  help: name the binary the scripts run with --fcmsim PATH"
            ))
        });
    };
    let found = if p.components().count() == 1 && !p.exists() {
        find_on_path(&p.to_string_lossy())
    } else {
        Some(absolute(p))
    };
    match found {
        Some(f) if f.is_file() => Ok(f),
        _ => Err(Failure::usage(format!(
            "--fcmsim {}: no such file{}; nothing was written",
            file_io::display(p),
            if p.components().count() == 1 {
                " here or on PATH"
            } else {
                ""
            }
        ))),
    }
}

/// The first file named `name` in a folder of PATH.
fn find_on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
        .map(|p| absolute(&p))
}

/// `p` absolute and without `.` and `..`.
fn absolute(p: &Path) -> PathBuf {
    crate::check::session::normalise(&std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()))
}

#[cfg(unix)]
fn make_executable(path: &Path) -> Result<(), Failure> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(|e| {
        Failure::usage(format!(
            "cannot make {} executable: {e}",
            file_io::display(path)
        ))
    })
}

#[cfg(not(unix))]
fn make_executable(_: &Path) -> Result<(), Failure> {
    Ok(())
}

fn check_partition(p: &str) -> Result<&str, Failure> {
    if !p.is_empty()
        && p.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_.,-".contains(c))
    {
        return Ok(p);
    }
    Err(Failure::usage(format!(
        "--partition `{p}`: a partition name has letters, digits and `_.-` (several: a,b)"
    )))
}

/// Checks a time limit as `sbatch --time` takes it: MINUTES, MINUTES:SECONDS,
/// HOURS:MINUTES:SECONDS, DAYS-HOURS, DAYS-HOURS:MINUTES, DAYS-HOURS:MINUTES:SECONDS, or
/// UNLIMITED / INFINITE.
fn check_time(t: &str) -> Result<&str, Failure> {
    let number = |s: &str| !s.is_empty() && s.len() <= 9 && s.bytes().all(|b| b.is_ascii_digit());
    let ok = if matches!(t, "UNLIMITED" | "INFINITE") {
        true
    } else {
        let (days, rest) = match t.split_once('-') {
            Some((d, r)) => (Some(d), r),
            None => (None, t),
        };
        let parts: Vec<&str> = rest.split(':').collect();
        days.is_none_or(number) && parts.iter().all(|p| number(p)) && parts.len() <= 3 && t != "0"
    };
    if ok {
        return Ok(t);
    }
    Err(Failure::usage(format!(
        "--time `{t}`: not a SLURM time limit\n  help: write MINUTES, HH:MM:SS or DAYS-HH:MM:SS, e.g. --time 90, --time 2:00:00, --time 1-12:00:00"
    )))
}

fn check_mem(m: &str) -> Result<&str, Failure> {
    let digits = m.trim_end_matches(|c: char| "KMGTkmgt".contains(c));
    let ok = !digits.is_empty()
        && m.len() - digits.len() <= 1
        && digits.bytes().all(|b| b.is_ascii_digit())
        && digits.bytes().any(|b| b != b'0');
    if ok {
        return Ok(m);
    }
    Err(Failure::usage(format!(
        "--mem `{m}`: not a SLURM memory size\n  help: a number of megabytes, or with a unit K, M, G or T: --mem 500M, --mem 4G"
    )))
}

/// An extra `#SBATCH` option: `--name=value` or `-x value`, on one line (a leading
/// `#SBATCH ` is dropped).
fn check_extra(e: &str) -> Result<String, Failure> {
    let option = e.trim().trim_start_matches("#SBATCH").trim();
    if option.starts_with('-') && option.len() > 1 && !option.chars().any(|c| c.is_control()) {
        return Ok(option.to_string());
    }
    Err(Failure::usage(format!(
        "--sbatch `{}`: an #SBATCH option starts with `-` and is one line, e.g. --sbatch=--account=myproject",
        e.escape_debug()
    )))
}

/// `s` as one word of a shell command line: as it is when it needs no quoting, else in single
/// quotes.
fn sh(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_./:=@%+,-".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// `s` inside a double-quoted shell word.
fn dq(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if "\\\"$`".contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// A job name from the experiment's name.
fn job_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "_.-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The texts of array.sbatch, merge.sbatch and submit.sh.
fn scripts(p: &Plan) -> [String; 3] {
    let n = p.shards;
    let shards_dir = format!("{}/shards", p.dir);
    let options: String = p.options.iter().map(|o| format!("#SBATCH {o}\n")).collect();
    let written = format!(
        "# Written by fcmsim {} (`fcmsim run --slurm`); plain text: edit it as you need.\n",
        p.fcmsim_version
    );
    let mut settings = String::new();
    if let Some(t) = p.trials_arg {
        settings.push_str(&format!(" --trials {t}"));
    }
    if let Some(s) = p.seed_arg {
        settings.push_str(&format!(" --seed {s}"));
    }
    let status = format!("{} status {}", sh(&p.binary), sh(&p.dir));
    let array = format!(
        "#!/bin/bash\n\
# The SLURM job array of `{name}`: {total} trials in {n} shard{s}, one array task each.\n\
{written}\
# Task K runs shard K/{n} into {shards_dir}/K with --resume: a task that is requeued,\n\
# preempted or resubmitted runs only the trials its folder is missing.\n\
# Submit it with {submit} (the array, then the merge); progress: {status}\n\
#SBATCH --job-name=fcmsim-{job}\n\
#SBATCH --array=1-{n}\n\
#SBATCH --cpus-per-task={cpus}\n\
#SBATCH --output={dir}/logs/array-%A_%a.out\n\
#SBATCH --open-mode=append\n\
#SBATCH --requeue\n\
{options}\
set -euo pipefail\n\
shard=${{SLURM_ARRAY_TASK_ID:?is not set: submit this script with sbatch, as submit.sh does}}\n\
exec {bin} run {exp}{settings} \\\n    --shard \"$shard/{n}\" --resume --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" \\\n    --out {shards}/\"$shard\"\n",
        name = p.name,
        total = p.total,
        s = if n == 1 { "" } else { "s" },
        submit = sh(&format!("{}/submit.sh", p.dir)),
        job = job_name(&p.name),
        cpus = p.cpus,
        dir = p.dir,
        bin = sh(&p.binary),
        exp = sh(&p.experiment),
        shards = sh(&shards_dir),
    );
    let merge = format!(
        "#!/bin/bash\n\
# The merge of the job array of `{name}`: its {n} shard folder{s} into {out}.\n\
{written}\
# submit.sh submits it with --dependency=afterok on the array, so it starts once every task\n\
# has succeeded; when a task fails or is cancelled, SLURM cancels it (--kill-on-invalid-dep):\n\
# resubmit that task with `submit.sh K`, which resumes it and submits the merge again.\n\
#SBATCH --job-name=fcmsim-{job}-merge\n\
#SBATCH --cpus-per-task=1\n\
#SBATCH --output={dir}/logs/merge-%j.out\n\
#SBATCH --kill-on-invalid-dep=yes\n\
{options}\
set -euo pipefail\n\
exec {bin} merge {shards}/{range} --out {out_q}\n",
        name = p.name,
        out = p.out,
        s = if n == 1 { "" } else { "s" },
        job = job_name(&p.name),
        dir = p.dir,
        bin = sh(&p.binary),
        shards = sh(&shards_dir),
        range = if n == 1 {
            "1".to_string()
        } else {
            format!("{{1..{n}}}")
        },
        out_q = sh(&p.out),
    );
    let submit = format!(
        "#!/bin/bash\n\
# Submits the job array of `{name}` ({n} shard{s}), then its merge, which starts once every\n\
# task has succeeded (--dependency=afterok), and prints both job ids.\n\
{written}\
#\n\
#   submit.sh          every shard, then the merge into {out}\n\
#   submit.sh 2,4      only shards 2 and 4 (after a failure or a cancel: each resumes its\n\
#                      folder and keeps the trials it had), then the merge of all {n}\n\
#   submit.sh --wait   and wait for the merge: exit with its exit code\n\
#\n\
# Progress: {status}\n\
set -euo pipefail\n\
tasks=1-{n}\n\
wait=\n\
for arg in \"$@\"; do\n\
\x20   case $arg in\n\
\x20       --wait) wait=--wait ;;\n\
\x20       -*) echo \"submit.sh: unknown option $arg (the top of $0 lists them)\" >&2; exit 2 ;;\n\
\x20       *) tasks=$arg ;;\n\
\x20   esac\n\
done\n\
if ! command -v sbatch >/dev/null; then\n\
\x20   echo \"submit.sh: sbatch is not on PATH: run this where SLURM's client is (a login node of the cluster)\" >&2\n\
\x20   exit 1\n\
fi\n\
array=$(sbatch --parsable --array=\"$tasks\" {array_q})\n\
array=${{array%%;*}}\n\
echo \"array job $array: shards $tasks of {n} -> {shards_e}/\"\n\
if [ -z \"$wait\" ]; then\n\
\x20   merge=$(sbatch --parsable --dependency=\"afterok:$array\" {merge_q})\n\
\x20   echo \"merge job ${{merge%%;*}}: after array job $array -> {out_e}\"\n\
\x20   echo \"progress: {status_e}\"\n\
else\n\
\x20   echo \"merge job: after array job $array -> {out_e}; waiting for it to end\"\n\
\x20   # sbatch --wait returns once the merge has ended, with its exit code.\n\
\x20   sbatch --wait --dependency=\"afterok:$array\" {merge_q}\n\
fi\n",
        name = p.name,
        n = n,
        s = if n == 1 { "" } else { "s" },
        out = p.out,
        status = status,
        status_e = dq(&status),
        out_e = dq(&p.out),
        shards_e = dq(&shards_dir),
        array_q = sh(&format!("{}/array.sbatch", p.dir)),
        merge_q = sh(&format!("{}/merge.sbatch", p.dir)),
    );
    [array, merge, submit]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        Plan {
            name: "e1-prior-knowledge".into(),
            experiment: "/home/u/study/experiments/e1-prior-knowledge.ron".into(),
            binary: "/home/u/bin/fcmsim".into(),
            dir: "/scratch/u/e1".into(),
            out: "/home/u/study/out/e1 final".into(),
            shards: 4,
            trials_arg: Some(6),
            seed_arg: None,
            total: 12,
            cpus: 2,
            options: vec!["--partition=short".into(), "--time=1:00:00".into()],
            fcmsim_version: "0.0.0".into(),
        }
    }

    #[test]
    fn the_scripts_are_plain_and_name_everything_absolutely() {
        let [array, merge, submit] = scripts(&plan());
        insta::assert_snapshot!("array.sbatch", array);
        insta::assert_snapshot!("merge.sbatch", merge);
        insta::assert_snapshot!("submit.sh", submit);
    }

    #[test]
    fn options_are_checked() {
        for t in [
            "90",
            "1:30",
            "2:00:00",
            "1-12",
            "1-12:00",
            "1-12:00:00",
            "UNLIMITED",
        ] {
            assert!(check_time(t).is_ok(), "{t}");
        }
        for t in ["", "0", "1h", "1:2:3:4", "-5", "1-", "2:00:00\n#SBATCH x"] {
            assert!(check_time(t).is_err(), "{t:?}");
        }
        for m in ["500", "500M", "4G", "1t"] {
            assert!(check_mem(m).is_ok(), "{m}");
        }
        for m in ["", "G", "4GB", "0", "-4G", "4 G"] {
            assert!(check_mem(m).is_err(), "{m:?}");
        }
        assert!(check_partition("short,long").is_ok());
        assert!(check_partition("a b").is_err());
        assert!(check_partition("").is_err());
        assert_eq!(check_extra("#SBATCH --account=p").unwrap(), "--account=p");
        assert_eq!(check_extra("--qos=low").unwrap(), "--qos=low");
        assert!(check_extra("account=p").is_err());
        assert!(check_extra("--a\n--b").is_err());
    }

    #[test]
    fn shell_words_are_quoted_only_when_needed() {
        assert_eq!(sh("/a/b-c_d.ron"), "/a/b-c_d.ron");
        assert_eq!(sh("/a b/c"), "'/a b/c'");
        assert_eq!(sh("it's"), r"'it'\''s'");
        assert_eq!(sh("$HOME"), "'$HOME'");
        assert_eq!(sh(""), "''");
    }
}
