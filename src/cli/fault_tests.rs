//! Fault injection, SQLite-style: `fcmsim run` on the tiny fixture with a fault at every
//! temporary-file write, every rename and every append it makes (ENOSPC before anything is
//! written, a short write followed by ENOSPC, a kill mid-write), each followed by
//! `run --resume`. Every faulty run must fail (never exit 0 with less), leave whole trials and
//! no temporary file behind (but for a kill, whose temporary file the next run removes), and
//! the resumed folder must be byte-identical to an uninterrupted run's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use clap::Parser;

use crate::cli::safe_write::{Disk, Fault, Faults, Op, TMP_SUFFIX};
use crate::cli::{Cli, CmdResult, Command, OK};
use crate::experiment::csvio;

fn fixture() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/experiments/tiny.ron")
        .display()
        .to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fcmsim-faults-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs `fcmsim ARGS` in this process on `disk`.
fn fcmsim(args: &[&str], disk: &Disk) -> CmdResult {
    let cli = Cli::try_parse_from(std::iter::once("fcmsim").chain(args.iter().copied()))
        .unwrap_or_else(|e| panic!("{e}"));
    match cli.command {
        Command::Run(a) => a.run_on(disk),
        Command::Report(a) => a.run_on(disk),
        Command::Merge(a) => a.run_on(disk),
        other => panic!("not a run-folder command: {other:?}"),
    }
}

fn run(dir: &Path, resume: bool, disk: &Disk) -> CmdResult {
    let out = dir.display().to_string();
    let fixture = fixture();
    let mut args = vec![
        "run", &fixture, "--trials", "2", "-j", "1", "-q", "--out", &out,
    ];
    if resume {
        args.push("--resume");
    }
    fcmsim(&args, disk)
}

fn files_of(dir: &Path) -> Files {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

/// A run folder's files by name.
type Files = BTreeMap<String, Vec<u8>>;

/// The uninterrupted run, and how many operations of each kind it made.
fn baseline() -> &'static (PathBuf, Files, [usize; 3]) {
    static BASE: OnceLock<(PathBuf, Files, [usize; 3])> = OnceLock::new();
    BASE.get_or_init(|| {
        let dir = scratch("baseline");
        let faults = Faults::new(Vec::new());
        let code = run(&dir, false, &Disk::with_faults(faults.clone())).unwrap();
        assert_eq!(code, OK);
        let counts = [Op::Write, Op::Rename, Op::Append].map(|op| faults.count(op));
        (dir.clone(), files_of(&dir), counts)
    })
}

/// Appends of one trial of the fixture: its behaviour times, then its rows (nobody meets, and
/// an empty append makes no write).
const APPENDS_PER_TRIAL: usize = 2;

/// Every fault at every occurrence of `op`, each followed by a resume.
fn every_fault_at(op: Op) {
    let (_, want, counts) = baseline();
    let n = counts[[Op::Write, Op::Rename, Op::Append]
        .iter()
        .position(|&o| o == op)
        .unwrap()];
    assert!(n >= 2, "the run made {n} {op:?} operations");
    for at in 0..n {
        for fault in [Fault::NoSpace, Fault::Short(20), Fault::Kill(20)] {
            let what = format!("{fault:?} at {op:?} {at}");
            let dir = scratch(&format!("{op:?}-{at}-{fault:?}"));
            let disk = Disk::with_faults(Faults::new(vec![(op, at, fault)]));
            let outcome = std::panic::catch_unwind(|| run(&dir, false, &disk));
            match (fault, &outcome) {
                (Fault::Kill(_), Err(_)) => {}
                (Fault::Kill(_), Ok(r)) => panic!("{what}: the kill did not happen: {r:?}"),
                (_, Ok(Err(f))) => assert!(
                    f.message.contains("No space left on device"),
                    "{what}: {}",
                    f.message
                ),
                (_, other) => panic!("{what}: the run did not fail: {other:?}"),
            }
            if !matches!(fault, Fault::Kill(_)) && dir.exists() {
                let left: Vec<String> = files_of(&dir)
                    .into_keys()
                    .filter(|n| n.ends_with(TMP_SUFFIX))
                    .collect();
                assert!(left.is_empty(), "{what}: left {left:?}");
                // A failed append was cut back: whole trials only, and exactly those before it.
                if op == Op::Append {
                    let text = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
                    assert!(text.ends_with('\n'), "{what}: {text}");
                    let trials = text.lines().skip(1).count() / 6;
                    assert_eq!(trials, at / APPENDS_PER_TRIAL, "{what}: {text}");
                }
            }
            assert_eq!(run(&dir, true, &Disk::real()).unwrap(), OK, "{what}");
            let got = files_of(&dir);
            assert_eq!(
                got.keys().collect::<Vec<_>>(),
                want.keys().collect::<Vec<_>>(),
                "{what}"
            );
            for (name, bytes) in want {
                assert!(got[name] == *bytes, "{what}: {name} differs");
            }
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}

#[test]
fn a_fault_at_every_write_ends_in_the_uninterrupted_files() {
    every_fault_at(Op::Write);
}

#[test]
fn a_fault_at_every_rename_ends_in_the_uninterrupted_files() {
    every_fault_at(Op::Rename);
}

#[test]
fn a_fault_at_every_append_ends_in_the_uninterrupted_files() {
    every_fault_at(Op::Append);
}

#[test]
fn a_kill_mid_append_leaves_a_torn_line_that_resume_reports_and_drops() {
    let (_, want, _) = baseline();
    let dir = scratch("torn");
    // The second trial's rows of trials.csv (after its behaviour times).
    let disk = Disk::with_faults(Faults::new(vec![(
        Op::Append,
        2 * APPENDS_PER_TRIAL - 1,
        Fault::Kill(30),
    )]));
    assert!(std::panic::catch_unwind(|| run(&dir, false, &disk)).is_err());
    let text = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    assert!(!text.ends_with('\n'), "{text}");
    let exp = crate::cli::load::experiment(Path::new(&fixture()), &mut Default::default())
        .unwrap()
        .experiment
        .unwrap();
    let found = csvio::read_trials(
        &text,
        "trials.csv",
        csvio::Expect {
            experiment: &exp,
            shard: None,
        },
    )
    .unwrap();
    assert_eq!(found.trials.len(), 1);
    assert_eq!(found.dropped.len(), 1, "{:?}", found.dropped);
    assert!(
        found.dropped[0].contains("torn last line (line 8, 30 bytes"),
        "{:?}",
        found.dropped
    );
    assert_eq!(run(&dir, true, &Disk::real()).unwrap(), OK);
    assert_eq!(&files_of(&dir), want);
    std::fs::remove_dir_all(&dir).unwrap();
}
