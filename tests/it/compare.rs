//! `fcmsim compare OLD NEW` (issue 29): old results against new ones per condition, on small
//! real runs (one robot, a 1000 s cap, 12 trials: about a second each in the debug profile),
//! on the committed results in their older trials.csv format, and on bad input.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

use crate::support::{command, describe, path_arg, root, scratch};

/// The small experiment: two conditions of the no-knowledge walker, one robot.
fn definition(seed: u64, moved: &str, extra: &str) -> String {
    let r = root().display();
    format!(
        r#"Experiment(
    name: "small",
    description: "A small run for fcmsim compare's tests.",
    seed: {seed},
    trials: 12,
    max_time: 1000,
    stop: AllFound,
    sources: ["{r}/graphs/semantic_search.fcm", "{r}/worlds/four_rooms.world"],
    defaults: (overrides: {{"sim.proximity_noise": 0.05}}, world: "four_rooms", layout: "one_to_one", robots: 1),
    conditions: [
        (name: "near", graph: "no_knowledge", knowledge: None),
        (name: "moved", graph: "no_knowledge", knowledge: None{moved}),{extra}
    ],
)
"#
    )
}

/// The runs every test shares, made once: `old`, `same` (the same definition run again),
/// `capped` (`moved`'s time cap halved: every one of its trials ends at 500 s), `other`
/// (another root seed and an extra condition).
fn runs() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("runs");
        for (name, def) in [
            ("old", definition(7, "", "")),
            ("same", definition(7, "", "")),
            ("capped", definition(7, ", max_time: 500", "")),
            (
                "other",
                definition(
                    8,
                    "",
                    "\n        (name: \"extra\", graph: \"no_knowledge\", knowledge: None),",
                ),
            ),
        ] {
            let file = dir.join(format!("{name}.ron"));
            std::fs::write(&file, def).unwrap();
            let out = command(&[
                "run",
                &path_arg(&file),
                "-q",
                "--jobs",
                "1",
                "--out",
                &path_arg(&dir.join(name)),
            ])
            .output()
            .unwrap();
            assert!(out.status.success(), "{}", describe(&out, Some(&dir)));
        }
        dir
    })
}

/// `fcmsim compare ARGS` run in `dir`.
fn compare_in(dir: &Path, args: &[&str]) -> Output {
    let mut all = vec!["compare"];
    all.extend_from_slice(args);
    command(&all).current_dir(dir).output().unwrap()
}

#[test]
fn a_run_again_is_equivalent_everywhere() {
    let out = compare_in(runs(), &["old", "same"]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, None));
    let text = String::from_utf8(out.stdout).unwrap();
    // Same files and seeds give the same trials: p = 1 and A = 0.5 in every row.
    for line in text.lines().filter(|l| l.starts_with("| small")) {
        assert!(line.ends_with("| 1.000 | 0.500 | equivalent |"), "{line}");
    }
    // No warnings. (stderr may say it waited for a run folder's lock: the tests compare the
    // same folders at once, and reading a run folder locks it as `grade` does.)
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("warning"), "{stderr}");
    assert!(!text.contains("Warnings:"), "{text}");
    insta::assert_snapshot!("identical", text);
}

#[test]
fn a_halved_cap_is_not_equivalent() {
    let out = compare_in(runs(), &["old", "capped"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out, None));
    let stderr = String::from_utf8(out.stderr.clone()).unwrap();
    assert!(
        stderr.contains("condition `moved`: time cap 1000 s in old/experiment.ron, 500 s in capped/experiment.ron"),
        "{stderr}"
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let row = |cond: &str| {
        text.lines()
            .find(|l| l.starts_with(&format!("| small | {cond} | search time")))
            .unwrap_or_else(|| panic!("no outcome row of {cond}:\n{text}"))
            .to_string()
    };
    assert!(row("near").ends_with("| equivalent |"), "{text}");
    assert!(row("moved").ends_with("| **not equivalent** |"), "{text}");
    insta::assert_snapshot!("capped", text);
    // The thresholds are options: `moved` fails on A12 = 1 whatever --alpha, and passes
    // nothing else when the margin admits every A below 1.
    let out = compare_in(runs(), &["old", "capped", "--alpha", "0"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out, None));
    let out = compare_in(
        runs(),
        &["old", "same", "--a-margin", "0.01", "--alpha", "0.99"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, None));
}

#[test]
fn other_seeds_and_conditions_are_warned_and_fail() {
    let out = compare_in(runs(), &["old", "other"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out, None));
    let stderr = String::from_utf8(out.stderr.clone()).unwrap();
    for want in [
        "warning: root seeds differ: 7 in old/experiment.ron, 8 in other/experiment.ron",
        "warning: condition `near`: 12 trials have other seeds in other/trials.csv than in old/trials.csv",
        "warning: condition `extra` is in other/experiment.ron but not in old/experiment.ron",
    ] {
        assert!(stderr.contains(want), "{want}\n{}", describe(&out, None));
    }
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("| small | extra | search time (s) | 0 | 0 | – | – | 0 | 0 | 0 | 0 | – | – | **not compared**: only in other |"),
        "{text}"
    );
    assert!(
        text.contains("\nWarnings:\n\n- root seeds differ"),
        "{text}"
    );
}

#[test]
fn folders_of_runs_pair_by_name() {
    let dir = scratch("parents");
    for (parent, runs_there) in [("a", ["old", "capped"]), ("b", ["same", "other"])] {
        std::fs::create_dir_all(dir.join(parent)).unwrap();
        for (i, run) in runs_there.iter().enumerate() {
            let name = if i == 0 { "small" } else { run };
            copy_dir(&runs().join(run), &dir.join(parent).join(name));
        }
    }
    let out = compare_in(&dir, &["a", "b", "--format", "csv"]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, None));
    let stderr = String::from_utf8(out.stderr.clone()).unwrap();
    assert!(
        stderr.contains("warning: not compared, no partner: a/capped (no b/capped)"),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: not compared, no partner: b/other (no a/other)"),
        "{stderr}"
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    assert_eq!(
        rows.iter().filter(|r| &r[0] == "outcome").count(),
        2,
        "{text}"
    );
    assert!(
        rows.iter()
            .all(|r| &r[12] == "1" && &r[13] == "0.5" && &r[14] == "equivalent"),
        "{text}"
    );
}

/// The former committed results (a fixture) are in the trials.csv format before
/// behaviour_time.csv (seeds in decimal, behaviour times in the last column); `fcmsim report`
/// rewrites a copy in the current format, and the two read as the same trials.
#[test]
fn committed_results_compare_with_their_current_format() {
    let dir = scratch("committed");
    let copy = dir.join("e1-prior-knowledge");
    copy_dir(
        &root().join("tests/fixtures/former-format/results/e1-prior-knowledge"),
        &copy,
    );
    let out = command(&["report", &path_arg(&copy)]).output().unwrap();
    assert!(out.status.success(), "{}", describe(&out, Some(&dir)));
    let old_head = std::fs::read_to_string(
        root().join("tests/fixtures/former-format/results/e1-prior-knowledge/trials.csv"),
    )
    .unwrap();
    let new_head = std::fs::read_to_string(copy.join("trials.csv")).unwrap();
    assert_ne!(
        old_head.lines().next(),
        new_head.lines().next(),
        "the copy is in the current format"
    );
    let out = compare_in(
        root(),
        &[
            "tests/fixtures/former-format/results/e1-prior-knowledge",
            &path_arg(&copy),
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, Some(&dir)));
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("| e1-prior-knowledge"))
        .collect();
    assert!(rows.len() >= 2, "{text}");
    for line in rows {
        assert!(line.contains("| 200 | 200 |"), "{line}");
        assert!(line.ends_with("| 1.000 | 0.500 | equivalent |"), "{line}");
    }
}

#[test]
fn bad_input_is_named_and_exits_2() {
    let dir = scratch("bad");
    copy_dir(&runs().join("old"), &dir.join("old"));
    copy_dir(&runs().join("old"), &dir.join("broken"));
    let csv = dir.join("broken/trials.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    cells[9] = "abc".into();
    lines[2] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    copy_dir(&runs().join("old"), &dir.join("bad-experiment"));
    std::fs::write(dir.join("bad-experiment/experiment.ron"), "garbage(\n").unwrap();
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    std::fs::create_dir_all(dir.join("parent/other-name")).unwrap();
    copy_dir(&runs().join("old"), &dir.join("parent/other-name"));
    std::fs::create_dir_all(dir.join("parent2")).unwrap();
    copy_dir(&runs().join("old"), &dir.join("parent2/small"));
    for (args, want) in [
        (&["old", "nope"][..], "error: nope: no such folder"),
        (
            &["old", "broken"],
            "error: broken/trials.csv: line 3: `abc` is not a trial time",
        ),
        (&["old", "bad-experiment"], "bad-experiment/experiment.ron"),
        (
            &["old", "parent"],
            "error: old is a run folder but parent is not (it has no run.json)",
        ),
        (
            &["empty", "parent"],
            "error: empty is neither a run folder (it has no run.json) nor holds any",
        ),
        (
            &["parent", "parent2"],
            "error: no run folder of parent has a partner of the same name in parent2: parent/other-name (no parent2/other-name), parent2/small (no parent/small)",
        ),
        (
            &["old", "old", "--alpha", "2"],
            "error: --alpha 2: expected a number in [0, 1)",
        ),
        (
            &["old", "old", "--a-margin", "0"],
            "error: --a-margin 0: expected a number in (0, 0.5]",
        ),
        (&["old"], "required"),
    ] {
        let out = compare_in(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}\n{}",
            describe(&out, None)
        );
        assert!(
            stderr.contains(want),
            "{args:?}: wanted {want}\n{}",
            describe(&out, None)
        );
        assert!(!stderr.contains("panicked"), "{}", describe(&out, None));
        assert!(out.stdout.is_empty(), "{args:?}\n{}", describe(&out, None));
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}
