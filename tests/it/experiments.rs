//! Experiment files and the batch runner: the validated form of each shipped experiment, a
//! diagnostic for each kind of bad input, and the runner's identities (jobs, shards and merge,
//! interrupt and resume, no silent overwrite, report rebuild) on a small fixture, plus reduced
//! runs of every shipped experiment.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use fcmsim::diag::FileId;
use fcmsim::experiment::schema::parse_experiment;

use crate::support::{
    assert_same_files, command, describe, fcmsim, files_of, ok, path_arg, root, scratch,
};

/// The runner fixture, relative to the repository root.
const FIXTURE: &str = "tests/fixtures/experiments/runner.ron";

/// Trials of the fixture per condition (its file says 8); the fixture has 5 conditions.
const TRIALS: usize = 8;
const CONDITIONS: usize = 5;

/// The uninterrupted reference run of the fixture: one job, every trial.
fn baseline() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("baseline");
        ok(&[
            "run",
            FIXTURE,
            "--jobs",
            "1",
            "-q",
            "--out",
            &path_arg(&dir),
        ]);
        dir
    })
}

/// Pretty `Debug` text without its `span: Span { .. }` fields: byte offsets move whenever a
/// comment of the file changes, and the snapshot is about the validated values.
fn without_spans(debug: &str) -> String {
    let mut out = String::new();
    let mut skip_until: Option<String> = None;
    for line in debug.lines() {
        if let Some(end) = &skip_until {
            if line == end {
                skip_until = None;
            }
            continue;
        }
        let trimmed = line.trim_start();
        if trimmed.starts_with("span: Span {") {
            let indent = &line[..line.len() - trimmed.len()];
            skip_until = Some(format!("{indent}}},"));
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// The (condition, trial) keys of the complete rows of a trials.csv.
fn finished_trials(csv: &str) -> BTreeSet<(String, String)> {
    let complete = match csv.rfind('\n') {
        Some(i) => &csv[..i],
        None => "",
    };
    complete
        .lines()
        .skip(1)
        .filter_map(|l| {
            let mut f = l.split(',');
            Some((f.next()?.to_string(), f.next()?.to_string()))
        })
        .collect()
}

/// `base`'s `behaviour_time.csv` cut to the trials finished in `trials_csv`, as a run
/// interrupted there leaves it.
fn behaviours_for(base: &Path, trials_csv: &str) -> String {
    let kept = finished_trials(trials_csv);
    let text = std::fs::read_to_string(base.join("behaviour_time.csv")).unwrap();
    let mut lines = text.split_inclusive('\n');
    let mut out = lines.next().unwrap_or("").to_string();
    for l in lines {
        let mut f = l.split(',');
        let key = (
            f.next().unwrap_or("").to_string(),
            f.next().unwrap_or("").to_string(),
        );
        if kept.contains(&key) {
            out.push_str(l);
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Experiment files

#[test]
fn shipped_experiments_validate() {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("experiments"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 6, "{paths:?}");
    for path in paths {
        let text = std::fs::read_to_string(&path).unwrap();
        let (exp, diags) = parse_experiment(FileId(0), &text);
        assert!(diags.is_empty(), "{}: {diags:#?}", path.display());
        let exp = exp.expect("a valid experiment");
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        assert_eq!(exp.name, stem, "an experiment is named after its file");
        insta::assert_snapshot!(format!("spec_{stem}"), without_spans(&format!("{exp:#?}")));
    }
}

#[test]
fn runner_fixture_validates() {
    let text = std::fs::read_to_string(root().join(FIXTURE)).unwrap();
    let (exp, diags) = parse_experiment(FileId(0), &text);
    assert!(diags.is_empty(), "{diags:#?}");
    let exp = exp.unwrap();
    assert_eq!(exp.trials as usize, TRIALS);
    assert_eq!(exp.conditions.len(), CONDITIONS);
    let out = ok(&["check", FIXTURE]);
    assert!(describe(&out, None).contains("0 errors, 0 warnings"));
}

#[test]
fn bad_experiments_are_diagnostics_with_spans() {
    insta::glob!("../fixtures/experiments/bad", "*.ron", |abs| {
        let rel = abs.strip_prefix(root()).unwrap();
        let rel_s = rel.to_string_lossy().replace('\\', "/");
        let human = fcmsim(&["check", &rel_s]);
        assert_eq!(human.status.code(), Some(1), "{}", describe(&human, None));

        // Each has an error located in the experiment file itself, on the offending text.
        let json = fcmsim(&["check", "--format", "json", &rel_s]);
        let stdout = String::from_utf8(json.stdout).unwrap();
        let src = std::fs::read_to_string(abs).unwrap();
        let located: Vec<&str> = stdout
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|v| v["severity"] == "error" && v["file"] == rel_s.as_str())
            .map(|v| {
                let (a, b) = (v["start"].as_u64().unwrap(), v["end"].as_u64().unwrap());
                &src[a as usize..b as usize]
            })
            .collect();
        let stem = abs.file_stem().unwrap().to_string_lossy();
        let expected = match stem.as_ref() {
            "missing-file" => "\"../../../../worlds/four_room.world\"",
            "swarm-of-zero" => "robots",
            "unknown-condition" => "\"nnoe\"",
            "unknown-field" => "colour",
            "unknown-knowledge" => "\"one_to_none\"",
            "unknown-override" => "\"sim.proximty_noise\"",
            "wrong-type" => "\"two\"",
            "zero-trials" => "trials",
            // Issue 11: set-ups that cannot finish or compare nothing, ranges, limits, and
            // errors at the .ron key.
            "drop-probability" => "\"sim.rab_drop\"",
            "f32-overflow" => "\"avoid.w\"",
            "layout-of-another-world" => "\"centre_2\"",
            "noise-percentage" => "\"sim.proximity_noise\"",
            "override-in-defaults" => "\"avoid.ww\"",
            "robots-limit" => "robots",
            "samples-limit" => "samples",
            "self-comparison" => "\"prior\"",
            "stop-unreachable" => "stop",
            "trials-limit" => "trials",
            "wheel-speed-limit" => "\"sim.max_wheel_speed\"",
            "wheel-speed-override" => "\"walk.speed\"",
            // A bad override value does not hide the errors of the sources and conditions.
            "override-and-graph" => "\"sim.proximity_noise\"",
            other => panic!("no expected span for the new fixture {other}"),
        };
        assert_eq!(located.first(), Some(&expected), "{rel_s}: {stdout}");
        if stem == "override-and-graph" {
            assert_eq!(
                located.get(1),
                Some(&"\"no_knowlege\""),
                "{rel_s}: {stdout}"
            );
        }
        insta::assert_snapshot!(describe(&human, None));
    });
}

/// Every lint reported on experiment files has a bad fixture that produces it, and an error
/// in `defaults` is reported once however many conditions inherit it.
#[test]
fn every_experiment_lint_has_a_bad_fixture() {
    use fcmsim::check::lints::experiment as lints;
    let mut codes = BTreeMap::<String, Vec<String>>::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("tests/fixtures/experiments/bad"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for p in &paths {
        let rel = p
            .strip_prefix(root())
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let out = fcmsim(&["check", "--format", "json", &rel]);
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        let diags: Vec<serde_json::Value> = String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        if stem == "override-in-defaults" {
            assert_eq!(diags.len(), 1, "once, not once per condition: {diags:#?}");
            let files: Vec<&str> = diags[0]["labels"]
                .as_array()
                .unwrap()
                .iter()
                .map(|l| l["file"].as_str().unwrap())
                .collect();
            assert_eq!(
                files,
                [
                    rel.as_str(),
                    "graphs/semantic_search.fcm",
                    "graphs/semantic_search.fcm"
                ],
                "the key, then both graphs the override applies to"
            );
        }
        for d in diags {
            codes
                .entry(d["code"].as_str().unwrap().to_string())
                .or_default()
                .push(stem.clone());
        }
    }
    for lint in [
        &lints::EXPERIMENT_SYNTAX,
        &lints::EXPERIMENT_INVALID,
        &lints::BAD_OVERRIDE,
        &lints::PARAMETER_RANGE,
        &lints::STOP_UNREACHABLE,
        &lints::SELF_COMPARISON,
        &lints::RESOURCE_LIMIT,
    ] {
        assert!(
            codes.contains_key(lint.code),
            "no fixture in tests/fixtures/experiments/bad produces `{}`: {codes:?}",
            lint.code
        );
    }
}

/// The reference in experiments/README.md is the code's (`reference_markdown`: the schema's
/// keys, held to the serde types by unit tests, and `sim::params::PARAMS`).
#[test]
fn readme_reference_is_generated_from_the_code() {
    let path = root().join("experiments/README.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let begin = text
        .find("<!-- reference: begin")
        .expect("experiments/README.md has a reference: begin marker");
    let body = text[begin..].find("-->").unwrap() + begin + 3;
    let end = text
        .find("<!-- reference: end -->")
        .expect("experiments/README.md has a reference: end marker");
    let want = format!("\n{}", fcmsim::experiment::schema::reference_markdown());
    if text[body..end] != want {
        if std::env::var_os("FCMSIM_BLESS").is_some() {
            let new = format!("{}{want}{}", &text[..body], &text[end..]);
            std::fs::write(&path, new).unwrap();
        } else {
            panic!(
                "experiments/README.md's reference is not the code's: run `FCMSIM_BLESS=1 cargo test --test it experiments::readme_reference` and review the diff"
            );
        }
    }
    // Its example checks clean against the shipped sources, as if it were in experiments/.
    let dir = scratch("reference-example");
    let example =
        fcmsim::experiment::schema::EXAMPLE.replace("\"../", &format!("\"{}/", root().display()));
    let file = dir.join("example.ron");
    std::fs::write(&file, example).unwrap();
    let out = fcmsim(&["check", &path_arg(&file)]);
    assert!(
        describe(&out, None).contains("0 errors, 0 warnings"),
        "{}",
        describe(&out, None)
    );
}

/// experiments/README.md's table of the study's published findings is `fcmsim grade` on the
/// committed results (with the findings of the experiment files), not typed.
#[test]
fn readme_grades_are_generated_from_the_committed_results() {
    let path = root().join("experiments/README.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let begin = text
        .find("<!-- grades: begin")
        .expect("experiments/README.md has a grades: begin marker");
    let body = text[begin..].find("-->").unwrap() + begin + 3;
    let end = text
        .find("<!-- grades: end -->")
        .expect("experiments/README.md has a grades: end marker");
    let mut runs: Vec<String> = std::fs::read_dir(root().join("experiments/results"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("run.json").is_file())
        .map(|p| {
            format!(
                "experiments/results/{}",
                p.file_name().unwrap().to_string_lossy()
            )
        })
        .collect();
    runs.sort();
    let mut files: Vec<String> = std::fs::read_dir(root().join("experiments"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .map(|p| format!("experiments/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    files.sort();
    let mut args: Vec<&str> = vec!["grade"];
    args.extend(runs.iter().map(String::as_str));
    args.push("--findings");
    args.extend(files.iter().map(String::as_str));
    let out = command(&args).current_dir(root()).output().unwrap();
    assert!(out.status.success(), "{}", describe(&out, None));
    let want = format!("\n{}", String::from_utf8(out.stdout).unwrap());
    if text[body..end] != want {
        if std::env::var_os("FCMSIM_BLESS").is_some() {
            let new = format!("{}{want}{}", &text[..body], &text[end..]);
            std::fs::write(&path, new).unwrap();
        } else {
            panic!(
                "experiments/README.md's grades are not `fcmsim grade` on the committed results: run `FCMSIM_BLESS=1 cargo test --test it experiments::readme_grades` and review the diff"
            );
        }
    }
}

/// The command line's settings meet the same checks as an experiment's (issue 11).
#[test]
fn command_line_settings_are_checked_like_overrides() {
    let sim = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            "graphs/semantic_search.fcm",
            "worlds/four_rooms.world",
            "--graph",
            "semantic_search",
            "--max-time",
            "1",
        ];
        args.extend_from_slice(extra);
        let out = fcmsim(&args);
        assert_ne!(out.status.code(), Some(0), "{}", describe(&out, None));
        String::from_utf8(out.stderr).unwrap()
    };
    for (extra, code, text) in [
        (
            &["--set", "sim.proximity_noise=5"][..],
            "parameter-range",
            "write 0.05 for 5%",
        ),
        (&["--set", "sim.rab_drop=1.5"], "parameter-range", "0..1"),
        (
            &["--set", "sim.max_wheel_speed=0.5"],
            "parameter-range",
            "<= 0.2",
        ),
        (
            &["--set", "sim.camera_range=2 s"],
            "bad-override",
            "is in m, not s",
        ),
        (
            &["--set", "avoid.w=1e39"],
            "bad-override",
            "not a finite 32-bit number",
        ),
        (
            &["--robots", "2", "--stop", "aggregated", "--aggregate", "5"],
            "stop-unreachable",
            "5 robots",
        ),
        (&["--robots", "4294967295"], "", "beyond the limit of 10000"),
    ] {
        let err = sim(extra);
        assert!(err.contains(code) && err.contains(text), "{extra:?}: {err}");
    }
    let out = fcmsim(&[
        "run",
        FIXTURE,
        "--trials",
        "4294967295",
        "--out",
        &path_arg(&scratch("too-many-trials")),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out, None));
    assert!(describe(&out, None).contains("beyond the limit of 100000"));
}

#[test]
fn run_refuses_a_bad_experiment() {
    let dir = scratch("refuse");
    let out = fcmsim(&[
        "run",
        "tests/fixtures/experiments/bad/zero-trials.ron",
        "--out",
        &path_arg(&dir),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out, None));
    assert!(!dir.join("trials.csv").exists(), "nothing was run");
}

// ---------------------------------------------------------------------------------------------
// Runner identities

#[test]
fn baseline_has_every_trial() {
    let dir = baseline();
    let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    assert_eq!(finished_trials(&csv).len(), TRIALS * CONDITIONS);
    for name in ["experiment.ron", "run.json", "summary.json", "report.md"] {
        assert!(dir.join(name).is_file(), "{name}");
    }
    let svgs = files_of(dir).keys().filter(|n| n.ends_with(".svg")).count();
    // Two plots and the robustness sweep's.
    assert_eq!(svgs, 3);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    // prior/none at the first rank; swarm against prior at the first and the last rank.
    assert_eq!(summary["comparisons"].as_array().unwrap().len(), 3);
    // One correlation per rank of the swarm of 3.
    assert_eq!(summary["correlations"].as_array().unwrap().len(), 3);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for svg in files_of(dir).keys().filter(|n| n.ends_with(".svg")) {
        assert!(report.contains(&format!("({svg})")), "report links {svg}");
    }
    // The provenance section names the commit and hashes every source: it is checked in
    // tests/run_folders.rs, not frozen here.
    let (body, provenance) = report
        .split_once("\n## Provenance\n")
        .expect("a provenance section");
    assert!(provenance.contains("40 of 40 trials."), "{provenance}");
    insta::assert_snapshot!("runner_fixture_report", body);
}

#[test]
fn jobs_do_not_change_results() {
    let two = scratch("jobs2");
    ok(&[
        "run",
        FIXTURE,
        "--jobs",
        "2",
        "-q",
        "--out",
        &path_arg(&two),
    ]);
    assert_same_files(baseline(), &two, Some(&["trials.csv", "summary.json"]));
    assert_same_files(baseline(), &two, None);
}

#[test]
fn shards_merge_into_the_whole_run() {
    let parent = scratch("shards");
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let dir = parent.join(format!("shard-{k}"));
        let shard = format!("{k}/3");
        ok(&[
            "run",
            FIXTURE,
            "--jobs",
            "1",
            "-q",
            "--shard",
            &shard,
            "--out",
            &path_arg(&dir),
        ]);
        let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
        let n = finished_trials(&csv).len();
        assert!(n > 0 && n < TRIALS * CONDITIONS, "shard {k} has {n} trials");
        dirs.push(dir);
    }
    // The shards are disjoint and cover every trial.
    let mut all = BTreeSet::new();
    let mut total = 0;
    for d in &dirs {
        let keys = finished_trials(&std::fs::read_to_string(d.join("trials.csv")).unwrap());
        total += keys.len();
        all.extend(keys);
    }
    assert_eq!(
        (total, all.len()),
        (TRIALS * CONDITIONS, TRIALS * CONDITIONS)
    );

    let merged = parent.join("merged");
    let mut args = vec!["merge".to_string()];
    args.extend(dirs.iter().map(|d| path_arg(d)));
    args.extend(["--out".to_string(), path_arg(&merged)]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = ok(&args);
    let text = describe(&out, Some(&parent));
    assert!(
        text.contains("merged 40 of 40 trials from 3 folders"),
        "{text}"
    );
    assert_same_files(
        baseline(),
        &merged,
        Some(&["trials.csv", "summary.json", "report.md"]),
    );
    assert_same_files(baseline(), &merged, None);

    // Two of the three shards merge into a partial run when asked to, and say so.
    let partial = parent.join("partial");
    let out = ok(&[
        "merge",
        &path_arg(&dirs[0]),
        &path_arg(&dirs[2]),
        "--allow-partial",
        "--out",
        &path_arg(&partial),
    ]);
    let text = describe(&out, Some(&parent));
    let n = finished_trials(&std::fs::read_to_string(partial.join("trials.csv")).unwrap()).len();
    assert!(
        text.contains(&format!("merged {n} of 40 trials from 2 folders")),
        "{text}"
    );
    assert!(n < 40, "{text}");

    // A shard folder resumes only as the same shard.
    let out = fcmsim(&[
        "run",
        FIXTURE,
        "-q",
        "--resume",
        "--shard",
        "2/3",
        "--out",
        &path_arg(&dirs[0]),
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        describe(&out, Some(&parent))
    );
}

#[test]
fn merge_refuses_runs_of_different_seeds() {
    let parent = scratch("merge-seeds");
    let a = parent.join("a");
    let b = parent.join("b");
    ok(&[
        "run",
        FIXTURE,
        "--trials",
        "1",
        "--seed",
        "1",
        "-q",
        "--out",
        &path_arg(&a),
    ]);
    ok(&[
        "run",
        FIXTURE,
        "--trials",
        "1",
        "--seed",
        "2",
        "-q",
        "--out",
        &path_arg(&b),
    ]);
    let merged = parent.join("merged");
    let out = fcmsim(&[
        "merge",
        &path_arg(&a),
        &path_arg(&b),
        "--out",
        &path_arg(&merged),
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        describe(&out, Some(&parent))
    );
    assert!(!merged.exists());
}

#[test]
fn interrupted_run_resumes_to_the_same_files() {
    let dir = scratch("resume");
    let out_arg = path_arg(&dir);
    let mut child = command(&["run", FIXTURE, "--jobs", "1", "-q", "--out", &out_arg])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let csv = dir.join("trials.csv");
    let t0 = Instant::now();
    loop {
        let done = std::fs::read_to_string(&csv).map_or(0, |t| finished_trials(&t).len());
        if done >= 3 {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run wrote no trials"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be interrupted"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), None, "the run was killed, it did not finish");
    let partial = finished_trials(&std::fs::read_to_string(&csv).unwrap()).len();
    assert!(
        (3..TRIALS * CONDITIONS).contains(&partial),
        "{partial} trials before the kill"
    );
    assert!(!dir.join("summary.json").exists());

    let out = fcmsim(&["run", FIXTURE, "--jobs", "1", "--resume", "--out", &out_arg]);
    let text = describe(&out, Some(&dir));
    assert_eq!(out.status.code(), Some(0), "{text}");
    // Only the missing trials ran (at least those finished before the kill were kept).
    let header = text
        .lines()
        .find(|l| l.contains("trials to run"))
        .unwrap_or_else(|| panic!("{text}"));
    let (to_run, already) = parse_progress_header(header);
    assert!(
        already >= partial && to_run + already == TRIALS * CONDITIONS,
        "{text}"
    );
    assert_same_files(baseline(), &dir, None);
}

#[test]
fn resume_drops_torn_rows_and_partial_trials() {
    let csv = std::fs::read_to_string(baseline().join("trials.csv")).unwrap();
    let lines: Vec<&str> = csv.split_inclusive('\n').collect();
    // The first swarm trial: three rows, one per robot.
    let swarm = lines
        .iter()
        .position(|l| l.starts_with("swarm,"))
        .expect("a swarm row");
    let cuts = [
        // A row cut in the middle (the kill came during a write).
        (
            "torn",
            lines[..swarm - 2].concat() + &lines[swarm - 2][..10],
        ),
        // A swarm trial with only its first robot's row.
        ("partial", lines[..=swarm].concat()),
    ];
    for (name, text) in cuts {
        let dir = scratch(&format!("cut-{name}"));
        for f in ["experiment.ron", "run.json"] {
            std::fs::copy(baseline().join(f), dir.join(f)).unwrap();
        }
        std::fs::write(dir.join("trials.csv"), &text).unwrap();
        std::fs::write(
            dir.join("behaviour_time.csv"),
            behaviours_for(baseline(), &text),
        )
        .unwrap();
        let kept = finished_trials(&text).len();
        let out = ok(&[
            "run",
            FIXTURE,
            "--jobs",
            "2",
            "--resume",
            "--out",
            &path_arg(&dir),
        ]);
        let text = describe(&out, Some(&dir));
        let header = text.lines().find(|l| l.contains("trials to run")).unwrap();
        let (to_run, already) = parse_progress_header(header);
        assert_eq!(to_run + already, TRIALS * CONDITIONS, "{name}: {text}");
        if name == "partial" {
            // The incomplete swarm trial is run again.
            assert_eq!(already, kept - 1, "{name}: {text}");
        } else {
            assert_eq!(already, kept, "{name}: {text}");
        }
        assert_same_files(baseline(), &dir, None);
    }
}

/// `NAME: N trials to run (K already done)` -> (N, K).
fn parse_progress_header(line: &str) -> (usize, usize) {
    let nums: Vec<usize> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let n = nums.len();
    assert!(n >= 2, "{line}");
    (nums[n - 2], nums[n - 1])
}

#[test]
fn rerun_without_resume_keeps_the_trials() {
    let dir = scratch("rerun");
    for (name, bytes) in files_of(baseline()) {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let before = std::fs::read(dir.join("trials.csv")).unwrap();
    let out = fcmsim(&["run", FIXTURE, "-q", "--out", &path_arg(&dir)]);
    let text = describe(&out, Some(&dir));
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("--resume"), "{text}");
    assert_eq!(std::fs::read(dir.join("trials.csv")).unwrap(), before);
    assert_same_files(baseline(), &dir, None);

    // Resuming with other settings is refused too.
    let out = fcmsim(&[
        "run",
        FIXTURE,
        "-q",
        "--resume",
        "--seed",
        "99",
        "--out",
        &path_arg(&dir),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out, Some(&dir)));
    assert_same_files(baseline(), &dir, None);

    // Resuming a finished run runs nothing and rewrites the same files.
    let out = ok(&["run", FIXTURE, "--resume", "--out", &path_arg(&dir)]);
    let text = describe(&out, Some(&dir));
    assert!(text.contains("0 trials to run (40 already done)"), "{text}");
    assert_same_files(baseline(), &dir, None);
}

#[test]
fn resume_refuses_another_definition() {
    let dir = scratch("other-definition");
    for (name, bytes) in files_of(baseline()) {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    // The folder holds a run of the fixture with another time cap.
    let stored = std::fs::read_to_string(dir.join("experiment.ron")).unwrap();
    let other = stored.replace("max_time: 1500,", "max_time: 1000,");
    assert_ne!(stored, other);
    std::fs::write(dir.join("experiment.ron"), &other).unwrap();
    let out = fcmsim(&["run", FIXTURE, "-q", "--resume", "--out", &path_arg(&dir)]);
    let text = describe(&out, Some(&dir));
    assert_eq!(out.status.code(), Some(2), "{text}");
    insta::assert_snapshot!("resume_other_definition", text);
    assert_eq!(
        std::fs::read_to_string(dir.join("experiment.ron")).unwrap(),
        other,
        "the stored definition is kept"
    );
    assert_same_files(
        baseline(),
        &dir,
        Some(&["trials.csv", "summary.json", "report.md"]),
    );
}

#[test]
fn report_rebuilds_identical_files() {
    let dir = scratch("report");
    for (name, bytes) in files_of(baseline()) {
        // Keep only what the run stores before its report.
        if [
            "experiment.ron",
            "run.json",
            "trials.csv",
            "behaviour_time.csv",
        ]
        .contains(&name.as_str())
        {
            std::fs::write(dir.join(name), bytes).unwrap();
        }
    }
    ok(&["report", &path_arg(&dir)]);
    assert_same_files(baseline(), &dir, None);
    // And again over its own output.
    ok(&["report", &path_arg(&dir)]);
    assert_same_files(baseline(), &dir, None);
}

#[test]
fn report_of_a_folder_without_a_run_fails() {
    let dir = scratch("no-run");
    let out = fcmsim(&["report", &path_arg(&dir)]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out, Some(&dir)));
}

// ---------------------------------------------------------------------------------------------
// Reduced runs of the shipped experiments

/// The time cap of the reduced runs, seconds.
const REDUCED_MAX_TIME: &str = "600";

/// `text` with every `max_time: N` set to `cap` and every source path starting
/// `"../` made absolute (from `base`); panics if there is neither.
fn reduced_definition_with(text: &str, base: &Path, cap: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let mut caps = 0;
    while let Some(i) = rest.find("max_time:") {
        let after = &rest[i + "max_time:".len()..];
        let value = after.trim_start();
        let len = value
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(value.len());
        out.push_str(&rest[..i]);
        out.push_str("max_time: ");
        out.push_str(cap);
        rest = &value[len..];
        caps += 1;
    }
    out.push_str(rest);
    assert!(caps > 0, "no max_time to reduce");
    let sources = out.matches("\"../").count();
    assert!(sources > 0, "no relative sources");
    out.replace("\"../", &format!("\"{}/", base.display()))
}

/// Runs `experiments/NAME.ron` with 3 trials, seed 1 and the time cap cut to
/// [`REDUCED_MAX_TIME`], and snapshots its summary.json.
/// NOTE: `fcmsim run` has no flag to shorten `max_time` and the shipped files must stay as
/// they are, so the run uses a copy of the definition with a lower cap (and absolute source
/// paths, since the copy lives elsewhere); the shipped caps (3000 s) with swarms of 40 take
/// minutes in the debug profile.
fn reduced_run(name: &str) {
    reduced_run_with(name, "3", REDUCED_MAX_TIME);
}

/// [`reduced_run`] with `trials` trials and time cap `cap` (seconds); the run is made with
/// `--jobs 1` and again with `--jobs 2`, whose files must be identical.
fn reduced_run_with(name: &str, trials: &str, cap: &str) {
    let dir = scratch(&format!("shipped-{name}"));
    let text = std::fs::read_to_string(root().join(format!("experiments/{name}.ron"))).unwrap();
    let def = dir.join(format!("{name}.ron"));
    std::fs::write(&def, reduced_definition_with(&text, root(), cap)).unwrap();
    let run = |jobs: &str, out: &Path| {
        ok(&[
            "run",
            &path_arg(&def),
            "--trials",
            trials,
            "--seed",
            "1",
            "--jobs",
            jobs,
            "-q",
            "--out",
            &path_arg(out),
        ])
    };
    let (one, two) = (dir.join("out"), dir.join("out-jobs-2"));
    run("1", &one);
    run("2", &two);
    // Only the landmark experiments record NEAR/FAR meetings.
    let landmarks = name.starts_with("e7-");
    assert_eq!(one.join("meetings.csv").exists(), landmarks, "{name}");
    for file in ["trials.csv", "summary.json", "report.md", "meetings.csv"] {
        if file == "meetings.csv" && !landmarks {
            continue;
        }
        let a = std::fs::read(one.join(file)).unwrap();
        let b = std::fs::read(two.join(file)).unwrap();
        assert!(
            a == b,
            "{name}: {file} differs between --jobs 1 and --jobs 2"
        );
    }
    let summary = std::fs::read_to_string(one.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(v["experiment"], name);
    assert_eq!(v["seed"], 1);
    let cap: f64 = cap.parse().unwrap();
    let trials: u64 = trials.parse().unwrap();
    for c in v["conditions"].as_array().unwrap() {
        assert_eq!(c["trials"], trials, "{c}");
        assert_eq!(c["time_cap"], cap, "{c}");
    }
    insta::assert_snapshot!(format!("summary_{name}"), summary);
    // The report grades the study's published findings on these trials.
    let report = std::fs::read_to_string(one.join("report.md")).unwrap();
    if let Some(at) = report.find("## The study's published findings") {
        let rest = &report[at..];
        let stop = rest[3..].find("\n## ").map_or(rest.len(), |i| i + 3);
        insta::assert_snapshot!(format!("graded_{name}"), &rest[..stop]);
    }
}

#[test]
fn shipped_e1_reduced() {
    reduced_run("e1-prior-knowledge");
}

#[test]
fn shipped_e2_reduced() {
    reduced_run("e2-general-objects");
}

#[test]
fn shipped_e3_reduced() {
    reduced_run("e3-specific-reliance");
}

#[test]
fn shipped_e4_reduced() {
    reduced_run("e4-learning-swarms");
}

#[test]
fn shipped_e5_reduced() {
    reduced_run("e5-room-sharing");
}

#[test]
fn shipped_e6_reduced() {
    reduced_run("e6-prior-vs-learned");
}

// The landmark experiments: one trial per condition and a 200 s cap keep these fast in the
// debug profile (e7-lhs alone has 21 conditions of up to 40 robots).

#[test]
fn shipped_e7_landmarks_reduced() {
    reduced_run_with("e7-landmarks", "1", "200");
}

#[test]
fn shipped_e7_scaling_reduced() {
    reduced_run_with("e7-scaling", "1", "200");
}

#[test]
fn shipped_e7_thresholds_reduced() {
    reduced_run_with("e7-thresholds", "1", "200");
}

#[test]
fn shipped_e7_distributions_reduced() {
    reduced_run_with("e7-distributions", "1", "200");
}

#[test]
fn shipped_e7_odometry_reduced() {
    reduced_run_with("e7-odometry", "1", "200");
}

#[test]
fn shipped_e7_dominance_reduced() {
    reduced_run_with("e7-dominance", "1", "200");
}

#[test]
fn shipped_e7_lhs_reduced() {
    reduced_run_with("e7-lhs", "1", "200");
}

/// The landmark fixture: a controller with a landmark node, so its runs have a meetings.csv.
const LANDMARK_FIXTURE: &str = "tests/fixtures/experiments/landmarks.ron";
const MEETING_FILES: &[&str] = &["trials.csv", "meetings.csv", "summary.json", "report.md"];

fn landmark_run(dir: &Path, extra: &[&str]) {
    let mut args = vec!["run", LANDMARK_FIXTURE, "-q"];
    args.extend_from_slice(extra);
    let out = path_arg(dir);
    args.extend_from_slice(&["--out", &out]);
    ok(&args);
}

#[test]
fn experiments_without_a_landmark_node_write_no_meetings() {
    assert!(baseline().join("trials.csv").exists());
    assert!(!baseline().join("meetings.csv").exists());
    let summary = std::fs::read_to_string(baseline().join("summary.json")).unwrap();
    assert!(!summary.contains("meetings"), "{summary}");
}

#[test]
fn meetings_are_deterministic_across_jobs_shards_and_resume() {
    let parent = scratch("meetings");
    let base = parent.join("base");
    landmark_run(&base, &["--jobs", "1"]);
    let meetings = std::fs::read_to_string(base.join("meetings.csv")).unwrap();
    let rows: Vec<&str> = meetings.lines().skip(1).collect();
    let trials_with: BTreeSet<(&str, &str)> = rows
        .iter()
        .map(|r| {
            let f: Vec<&str> = r.split(',').collect();
            (f[0], f[1])
        })
        .collect();
    assert!(
        trials_with.len() >= 2,
        "meetings in too few trials:\n{meetings}"
    );
    // The random walk sends descriptions, but only near ones (far ones come from far
    // landmarks, which it does not recognise), so it never meets.
    assert!(!rows.iter().any(|r| r.starts_with("walk,")), "{meetings}");
    // Every row: a kind, two different robots, distances inside the 8 m arena.
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        assert!(["robot", "target"].contains(&f[3]), "{r}");
        assert_ne!(f[4], f[5], "{r}");
        for d in &f[7..9] {
            let d: f64 = d.parse().unwrap();
            assert!((0.0..8.0 * 2f64.sqrt()).contains(&d), "{r}");
        }
    }
    let report = std::fs::read_to_string(base.join("report.md")).unwrap();
    assert!(report.contains("## NEAR/FAR meetings"), "{report}");
    assert!(
        base.join("meetings-robot-far-distance.svg").exists()
            || base.join("meetings-target-far-distance.svg").exists()
    );

    let two = parent.join("jobs-2");
    landmark_run(&two, &["--jobs", "2"]);
    assert_same_files(&base, &two, Some(MEETING_FILES));

    let shards: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let dir = parent.join(format!("shard-{k}"));
            landmark_run(&dir, &["--jobs", "1", "--shard", &format!("{k}/2")]);
            dir
        })
        .collect();
    let merged = parent.join("merged");
    let mut args = vec!["merge".to_string()];
    args.extend(shards.iter().map(|d| path_arg(d)));
    args.extend(["--out".to_string(), path_arg(&merged)]);
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_same_files(&base, &merged, Some(MEETING_FILES));

    // An interrupted run: the first trials finished; the next trial's meetings were written
    // (meetings go first) but not its trials.csv rows, the last one torn mid-row.
    let trials = std::fs::read_to_string(base.join("trials.csv")).unwrap();
    let (cond, trial) = trials_with.iter().next_back().unwrap();
    let first_of = |text: &str, at: &str| {
        text.split_inclusive('\n')
            .position(|l| l.starts_with(at))
            .unwrap()
    };
    let at = format!("{cond},{trial},");
    let t_lines: Vec<&str> = trials.split_inclusive('\n').collect();
    let m_lines: Vec<&str> = meetings.split_inclusive('\n').collect();
    let (ti, mi) = (first_of(&trials, &at), first_of(&meetings, &at));
    let m_end = m_lines.iter().rposition(|l| l.starts_with(&at)).unwrap();
    let cut = parent.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    for f in ["experiment.ron", "run.json"] {
        std::fs::copy(base.join(f), cut.join(f)).unwrap();
    }
    std::fs::write(cut.join("trials.csv"), t_lines[..ti].concat()).unwrap();
    std::fs::write(
        cut.join("behaviour_time.csv"),
        behaviours_for(&base, &t_lines[..ti].concat()),
    )
    .unwrap();
    let torn = m_lines[..=m_end].concat();
    std::fs::write(cut.join("meetings.csv"), &torn[..torn.len() - 4]).unwrap();
    assert!(mi <= m_end);
    landmark_run(&cut, &["--jobs", "1", "--resume"]);
    assert_same_files(&base, &cut, Some(MEETING_FILES));
}

#[test]
fn bad_world_overrides_are_spanned_at_the_ron_key_with_the_world_as_a_label() {
    let dir = scratch("bad-world-override");
    let text = std::fs::read_to_string(root().join(LANDMARK_FIXTURE)).unwrap();
    let bad = text.replace(
        "(name: \"near\"),",
        "(name: \"near\", overrides: {\"landmark_count\": 2.5}),\n        (name: \"tiny\", overrides: {\"arena_side\": \"3 m\"}),",
    );
    assert_ne!(bad, text);
    let def = dir.join("bad.ron");
    let bad = bad.replace("\"../../../", &format!("\"{}/", root().display()));
    std::fs::write(&def, &bad).unwrap();
    let out = fcmsim(&["check", "--format", "json", &path_arg(&def)]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out, None));
    let world = std::fs::read_to_string(root().join("worlds/landmarks.world")).unwrap();
    // (code, text at the primary span in the .ron, text at the first related label in the
    // world, help)
    let found: Vec<(String, String, String, String)> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["severity"] == "error")
        .map(|v| {
            assert!(v["file"].as_str().unwrap().ends_with("bad.ron"), "{v}");
            let (a, b) = (v["start"].as_u64().unwrap(), v["end"].as_u64().unwrap());
            let label = &v["labels"][1];
            assert!(
                label["file"]
                    .as_str()
                    .unwrap()
                    .ends_with("worlds/landmarks.world"),
                "{v}"
            );
            let (la, lb) = (
                label["start"].as_u64().unwrap(),
                label["end"].as_u64().unwrap(),
            );
            (
                v["code"].as_str().unwrap().to_string(),
                bad[a as usize..b as usize].to_string(),
                world[la as usize..lb as usize].to_string(),
                v["help"].to_string(),
            )
        })
        .collect();
    assert!(
        found
            .iter()
            .any(|(code, key, text, help)| code == "bad-value"
                && key == "\"landmark_count\""
                && text == "landmark_count"
                && help
                    .contains("condition `near` overrides arena_side = 8 m, landmark_count = 2.5")),
        "{found:?}"
    );
    assert!(
        found
            .iter()
            .any(|(code, key, text, help)| code == "object-outside-room"
                && key == "\"arena_side\""
                && text.starts_with("landmarks landmark_count in")
                && help.contains("condition `tiny` overrides arena_side = 3 m")),
        "{found:?}"
    );
}

/// `fcmsim grade` over two runs of one experiment with other seeds: one row per claim, each
/// run's verdict, and whether they agree.
#[test]
fn grade_compares_runs_of_other_seeds() {
    let dir = scratch("grade-seeds");
    let text = std::fs::read_to_string(root().join("experiments/e1-prior-knowledge.ron")).unwrap();
    let def = dir.join("e1.ron");
    std::fs::write(&def, reduced_definition_with(&text, root(), "2000")).unwrap();
    let outs: Vec<PathBuf> = ["5", "6"]
        .iter()
        .map(|seed| {
            let out = dir.join(format!("seed-{seed}"));
            ok(&[
                "run",
                &path_arg(&def),
                "--trials",
                "6",
                "--seed",
                seed,
                "-q",
                "--out",
                &path_arg(&out),
            ]);
            out
        })
        .collect();
    let out = ok(&["grade", &path_arg(&outs[0]), &path_arg(&outs[1])]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("| run 2 | stable |"), "{text}");
    assert!(text.contains("(seed 6) |"), "{text}");
    insta::assert_snapshot!("grade_two_seeds", text);
    let json = ok(&["grade", &path_arg(&outs[0]), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v[0]["seed"], 5);
    assert_eq!(v[0]["grades"][0]["claim"], "knowledge faster than none");
    // A folder that is not a run is refused.
    let bad = fcmsim(&["grade", &path_arg(&dir)]);
    assert!(!bad.status.success());
    assert!(describe(&bad, None).contains("is not a run folder"));
}
