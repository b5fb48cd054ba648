//! Run folders you can trust, through the shipped binary on the tiny fixture: the folder lock
//! (a second run, a resume and a `report` while a run writes), provenance (`--resume` and
//! `merge` refuse edited sources, naming the file), `merge` of incomplete, duplicated and
//! mixed shards, a torn last line, and every kind of corrupted row. Each ends in the files of
//! an uninterrupted run or in a refusal that names the problem, never in exit 0 with less.
//! (Faults at every write, rename and append: `src/cli/fault_tests.rs`.)

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::support::{
    assert_same_files, command, describe, fcmsim, files_of, path_arg as p, root, scratch,
};

const TINY: &str = "tests/fixtures/experiments/tiny.ron";
/// Trials per condition of the runs here, conditions and robots per trial of the fixture.
const TRIALS: usize = 2;
const CONDITIONS: usize = 2;
const ROBOTS: usize = 6;

/// Runs the tiny fixture (or `exp`) into `dir` with `extra` arguments.
fn run_args(exp: &str, dir: &Path, extra: &[&str]) -> Output {
    let out = p(dir);
    let trials = TRIALS.to_string();
    let mut args = vec!["run", exp, "--trials", &trials, "-q", "--out", &out];
    args.extend(extra);
    fcmsim(&args)
}

#[track_caller]
fn assert_code(out: &Output, code: i32, needles: &[&str]) {
    let text = describe(out, None);
    assert_eq!(out.status.code(), Some(code), "{text}");
    for n in needles {
        assert!(text.contains(n), "`{n}` not in:\n{text}");
    }
}

/// The uninterrupted run of the tiny fixture.
fn baseline() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("baseline");
        assert_code(&run_args(TINY, &dir, &["-j", "1"]), 0, &[]);
        dir
    })
}

/// A copy of the baseline folder, to damage.
fn copy_of_baseline(name: &str) -> PathBuf {
    let dir = scratch(name);
    for (n, bytes) in files_of(baseline()) {
        std::fs::write(dir.join(n), bytes).unwrap();
    }
    dir
}

#[test]
fn the_folder_records_its_provenance_and_the_report_states_it() {
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(baseline().join("run.json")).unwrap())
            .unwrap();
    let prov = &info["provenance"];
    assert_eq!(prov["fcmsim"], env!("CARGO_PKG_VERSION"));
    assert_eq!(prov["experiment"]["path"], "tiny.ron");
    let paths: Vec<&str> = prov["sources"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["path"].as_str().unwrap())
        .collect();
    // The imported behaviours library is a source too.
    assert_eq!(
        paths,
        [
            "../../../graphs/behaviours.fcm",
            "../../../graphs/landmarks.fcm",
            "../../../worlds/landmarks.world"
        ]
    );
    let report = std::fs::read_to_string(baseline().join("report.md")).unwrap();
    assert!(report.contains("## Provenance"), "{report}");
    assert!(report.contains("4 of 4 trials."), "{report}");
    for s in prov["sources"].as_array().unwrap() {
        assert!(report.contains(s["sha256"].as_str().unwrap()), "{report}");
    }
    // The condition with a comma and quotes in its name is quoted, and reads back.
    let csv = std::fs::read_to_string(baseline().join("trials.csv")).unwrap();
    assert!(csv.contains("\n\"near, \"\"crowded\"\"\",0,"), "{csv}");
}

#[test]
fn a_second_process_waits_for_the_lock_and_then_finds_a_whole_run() {
    let dir = scratch("lock");
    let long = "40";
    let mut first = command(&[
        "run",
        TINY,
        "--trials",
        long,
        "-j",
        "1",
        "-q",
        "--out",
        &p(&dir),
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    let csv = dir.join("trials.csv");
    let t0 = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 1 + ROBOTS {
        assert!(t0.elapsed() < Duration::from_secs(120), "no trial written");
        assert!(
            first.try_wait().unwrap().is_none(),
            "the run ended too soon"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // A report, a resume and a second run of the same folder, all while the first run writes.
    let spawn = |args: &[&str]| {
        command(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let report = spawn(&["report", &p(&dir)]);
    let resume = spawn(&[
        "run",
        TINY,
        "--trials",
        long,
        "-j",
        "1",
        "--resume",
        "--out",
        &p(&dir),
    ]);
    let again = spawn(&["run", TINY, "--trials", long, "-q", "--out", &p(&dir)]);
    assert!(first.wait().unwrap().success());
    let report = report.wait_with_output().unwrap();
    let resume = resume.wait_with_output().unwrap();
    let again = again.wait_with_output().unwrap();
    let total = (40 * CONDITIONS).to_string();
    assert_code(
        &report,
        0,
        &[
            "Blocking: waiting for",
            &format!("report of {total} of {total} trials"),
        ],
    );
    assert_code(
        &resume,
        0,
        &[
            "Blocking",
            &format!("0 trials to run ({total} already done)"),
        ],
    );
    assert_code(&again, 2, &["Blocking", "exists: add --resume"]);

    // The same files as one uninterrupted run.
    let whole = scratch("lock-whole");
    assert_code(
        &fcmsim(&["run", TINY, "--trials", long, "-q", "--out", &p(&whole)]),
        0,
        &[],
    );
    assert_same_files(&whole, &dir, None);
}

/// A copy of the tiny fixture and its sources in `dir`, to edit: (experiment file, sources).
fn editable_fixture(dir: &Path) -> (PathBuf, PathBuf) {
    let src = dir.join("src");
    for f in [
        "graphs/landmarks.fcm",
        "graphs/behaviours.fcm",
        "worlds/landmarks.world",
    ] {
        std::fs::create_dir_all(src.join(f).parent().unwrap()).unwrap();
        std::fs::copy(root().join(f), src.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(root().join(TINY))
        .unwrap()
        .replace("../../../", "src/");
    let exp = dir.join("tiny.ron");
    std::fs::write(&exp, text).unwrap();
    (exp, src)
}

#[test]
fn resume_and_merge_refuse_edited_sources_naming_the_file() {
    let dir = scratch("provenance");
    let (exp, src) = editable_fixture(&dir);
    let exp = p(&exp);
    let (a, b) = (dir.join("a"), dir.join("b"));
    assert_code(&run_args(&exp, &a, &["--shard", "1/2"]), 0, &[]);
    // An edit of a file the graph imports, that changes no behaviour.
    let lib = src.join("graphs/behaviours.fcm");
    let text = std::fs::read_to_string(&lib).unwrap();
    std::fs::write(&lib, format!("{text}\n# edited after the run\n")).unwrap();
    let before = files_of(&a);
    let out = run_args(&exp, &a, &["--shard", "1/2", "--resume"]);
    assert_code(
        &out,
        2,
        &[
            "--resume:",
            "the source `src/graphs/behaviours.fcm` changed",
        ],
    );
    assert_eq!(files_of(&a), before, "a refused resume changes nothing");
    // The other shard, run after the edit, does not merge with the first.
    assert_code(&run_args(&exp, &b, &["--shard", "2/2"]), 0, &[]);
    let merged = dir.join("merged");
    let out = fcmsim(&["merge", &p(&a), &p(&b), "--out", &p(&merged)]);
    assert_code(&out, 2, &["the source `src/graphs/behaviours.fcm` changed"]);
    assert!(!merged.join("trials.csv").exists());
    // Restored, the sources are the run's again.
    std::fs::write(&lib, text).unwrap();
    assert_code(&run_args(&exp, &a, &["--shard", "1/2", "--resume"]), 0, &[]);
}

#[test]
fn merge_refuses_missing_trials_and_takes_duplicated_shards() {
    let dir = scratch("merge");
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = dir.join(format!("shard-{k}"));
            assert_code(&run_args(TINY, &d, &["--shard", &format!("{k}/3")]), 0, &[]);
            d
        })
        .collect();
    let total = TRIALS * CONDITIONS;
    // One shard of three: refused, unless a partial merge is asked for (and then says so).
    let one = dir.join("one");
    let out = fcmsim(&["merge", &p(&shards[0]), "--out", &p(&one)]);
    assert_code(
        &out,
        1,
        &[
            &format!("of the {total} trials of `tiny-fixture` are there"),
            "--allow-partial",
        ],
    );
    assert!(!one.join("trials.csv").exists());
    let out = fcmsim(&[
        "merge",
        &p(&shards[0]),
        "--allow-partial",
        "--out",
        &p(&one),
    ]);
    assert_code(&out, 0, &[&format!("of {total} trials")]);
    let report = std::fs::read_to_string(one.join("report.md")).unwrap();
    assert!(report.contains("(a partial report)"), "{report}");
    // Every shard, one of them twice: the whole run.
    let all = dir.join("all");
    let out = fcmsim(&[
        "merge",
        &p(&shards[0]),
        &p(&shards[1]),
        &p(&shards[1]),
        &p(&shards[2]),
        "--out",
        &p(&all),
    ]);
    assert_code(&out, 0, &[&format!("merged {total} of {total} trials")]);
    for f in ["trials.csv", "summary.json", "meetings.csv"] {
        assert_eq!(
            std::fs::read(all.join(f)).unwrap(),
            std::fs::read(baseline().join(f)).unwrap(),
            "{f}"
        );
    }
    // A shard whose trial was changed does not merge with an honest copy of itself.
    let forged = dir.join("forged");
    std::fs::create_dir_all(&forged).unwrap();
    for (n, bytes) in files_of(&shards[1]) {
        std::fs::write(forged.join(n), bytes).unwrap();
    }
    let csv = std::fs::read_to_string(forged.join("trials.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    // The distance of the first row changed: the fourth field from the end (the condition's
    // name holds a quoted comma, so fields are counted from the right).
    let mut fields: Vec<&str> = lines[1].rsplitn(5, ',').collect();
    fields[3] = "0.123";
    fields.reverse();
    lines[1] = fields.join(",");
    std::fs::write(forged.join("trials.csv"), lines.join("\n") + "\n").unwrap();
    let out = fcmsim(&[
        "merge",
        &p(&shards[1]),
        &p(&forged),
        "--allow-partial",
        "--out",
        &p(&dir.join("x")),
    ]);
    assert_code(&out, 2, &["differs between"]);
    // Merging into one of the inputs is refused.
    let out = fcmsim(&[
        "merge",
        &p(&shards[0]),
        &p(&shards[1]),
        "--out",
        &p(&shards[0]),
    ]);
    assert_code(&out, 2, &["is one of the folders to merge"]);
}

#[test]
fn a_torn_last_line_is_reported_by_report_and_recovered_by_resume() {
    let dir = copy_of_baseline("torn");
    let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    // The run was killed in the middle of the last trial's rows.
    let torn = &csv[..csv.len() - 2 * ROBOTS - 40];
    std::fs::write(dir.join("trials.csv"), torn).unwrap();
    let out = fcmsim(&["report", &p(&dir)]);
    assert_code(
        &out,
        1,
        &[
            "dropped a torn last line",
            "dropped `walk` trial 1",
            "3 of the 4 trials of `tiny-fixture` are there",
            "--resume",
        ],
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("trials.csv")).unwrap(),
        torn,
        "a refused report writes nothing"
    );
    let out = run_args(TINY, &dir, &["--resume"]);
    assert_code(&out, 0, &["--resume: ", "dropped a torn last line"]);
    assert_same_files(baseline(), &dir, None);
}

#[test]
fn every_corruption_is_refused_with_its_line() {
    let csv = std::fs::read_to_string(baseline().join("trials.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let field = |line: usize, i: usize, value: &str| {
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        // The first field is the quoted condition name of the first condition's rows.
        let (name, rest) = match out[line].strip_prefix('"') {
            Some(_) => {
                let end = out[line].find("\",").unwrap() + 1;
                (
                    out[line][..end].to_string(),
                    out[line][end + 1..].to_string(),
                )
            }
            None => {
                let (a, b) = out[line].split_once(',').unwrap();
                (a.to_string(), b.to_string())
            }
        };
        let mut f: Vec<String> = std::iter::once(name)
            .chain(rest.split(',').map(str::to_string))
            .collect();
        f[i] = value.to_string();
        out[line] = f.join(",");
        out.join("\n") + "\n"
    };
    let walk = lines.iter().position(|l| l.starts_with("walk,")).unwrap();
    let flipped = if lines[walk].split(',').nth(7) == Some("1") {
        "0"
    } else {
        "1"
    };
    let dup = csv.clone() + &lines[1..=ROBOTS].join("\n") + "\n";
    let cases: Vec<(&str, String, String)> = vec![
        ("empty", String::new(), "the file is empty".to_string()),
        (
            "header only",
            lines[0].to_string() + "\n",
            "0 of the 4 trials of `tiny-fixture` are there".to_string(),
        ),
        (
            "no header",
            lines[1..].join("\n") + "\n",
            "line 1: the file does not start with the header".to_string(),
        ),
        (
            "unknown condition",
            field(walk, 0, "wlak"),
            format!("line {}: condition `wlak` is not one", walk + 1),
        ),
        (
            "quote",
            field(walk, 0, "\"walk"),
            format!("line {}", walk + 1),
        ),
        (
            "trial beyond the run",
            field(walk, 1, "7"),
            "the run has 2 trials per condition".to_string(),
        ),
        (
            "trial overflow",
            field(walk, 1, "4294967296"),
            format!("line {}: `4294967296` is not a valid trial index", walk + 1),
        ),
        (
            "wrong seed",
            field(2, 2, "12345"),
            "line 3: seed 12345 is not the seed of `near, \"crowded\"` trial 0".to_string(),
        ),
        (
            "robot beyond the swarm",
            field(3, 3, "6"),
            "line 4: robot 6 is not in the swarm".to_string(),
        ),
        (
            "robot twice",
            field(3, 3, "1"),
            "line 4: robot 1 of `near, \"crowded\"` trial 0 appears twice".to_string(),
        ),
        (
            "robot sign",
            field(2, 3, "+1"),
            "line 3: `+1` is not a valid robot id".to_string(),
        ),
        (
            "wrong rank",
            field(walk, 4, "7"),
            "not its rank by search time".to_string(),
        ),
        (
            "NaN distance",
            field(walk, 11, "NaN"),
            format!("line {}: `NaN` is not a distance", walk + 1),
        ),
        (
            "negative distance",
            field(walk, 11, "-1.000"),
            "is not a distance".to_string(),
        ),
        (
            "distance digits",
            field(walk, 11, "1.5"),
            "`1.5` is not a distance".to_string(),
        ),
        (
            "tick overflow",
            field(walk, 9, "99999999999999999999.0"),
            "is not a trial time".to_string(),
        ),
        (
            "time beyond the cap",
            field(walk, 9, "61.0"),
            "beyond the condition's cap of 60.0 s".to_string(),
        ),
        (
            "found flag",
            field(walk, 7, flipped),
            "but the search time".to_string(),
        ),
        (
            "bad flag",
            field(walk, 8, "2"),
            "`2` is not a flag".to_string(),
        ),
        (
            "duplicated trial",
            dup,
            "appears twice (first at line 2)".to_string(),
        ),
        (
            "too few fields",
            csv.replacen(",8.", ";8.", 1),
            "expected 15 fields, found 14".to_string(),
        ),
        (
            "incomplete trial inside",
            lines[..ROBOTS].join("\n") + "\n" + &lines[ROBOTS + 1..].join("\n") + "\n",
            "has 5 of its 6 robots' rows".to_string(),
        ),
    ];
    for (name, text, needle) in cases {
        let dir = copy_of_baseline(&format!("corrupt-{}", name.replace(' ', "-")));
        std::fs::write(dir.join("trials.csv"), &text).unwrap();
        let out = fcmsim(&["report", &p(&dir)]);
        assert_ne!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            describe(&out, None)
        );
        assert!(
            describe(&out, None).contains(&needle),
            "{name}: `{needle}` not in {}",
            describe(&out, None)
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("trials.csv")).unwrap(),
            text,
            "{name}: the file was changed"
        );
        // A resume refuses the same folder (or, for a folder without trials, starts over).
        let out = run_args(TINY, &dir, &["--resume"]);
        if name == "header only" {
            assert_code(&out, 0, &[]);
            assert_same_files(baseline(), &dir, None);
        } else {
            assert_code(&out, 2, &[&needle]);
        }
    }
}

#[test]
fn a_run_json_without_provenance_is_reported_but_not_resumed() {
    let dir = copy_of_baseline("old-run-json");
    std::fs::write(
        dir.join("run.json"),
        "{\"seed\": 3, \"trials\": 2, \"shard\": null}\n",
    )
    .unwrap();
    let out = fcmsim(&["report", &p(&dir)]);
    assert_code(&out, 0, &[]);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("Not recorded"), "{report}");
    let out = run_args(TINY, &dir, &["--resume"]);
    assert_code(&out, 2, &["records no provenance"]);
}

#[test]
fn a_condition_name_that_cannot_be_one_csv_field_is_an_error_before_any_trial() {
    let dir = scratch("bad-name");
    let text = std::fs::read_to_string(root().join(TINY))
        .unwrap()
        .replace("(name: \"walk\"", "(name: \"wa\\nlk\"")
        .replace("../../../", &format!("{}/", root().display()));
    let exp = dir.join("bad.ron");
    std::fs::write(&exp, text).unwrap();
    let out = fcmsim(&["check", &p(&exp)]);
    assert_code(&out, 1, &["experiment-invalid", "control character"]);
    let out = run_args(&p(&exp), &dir.join("out"), &[]);
    assert_code(&out, 1, &["nothing was run"]);
    assert!(!dir.join("out/trials.csv").exists());
}
