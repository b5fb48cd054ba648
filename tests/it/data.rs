//! The data a run folder gives its readers (issue 27, items 1-5 and 12): tidy tables, exact
//! seeds, a data dictionary that lists exactly the columns written, the README's pandas, R and
//! standard-library lines, a digest of the rows that tells hand edits, and resumes across
//! builds.

use std::path::Path;
use std::process::{Command, Output};

use crate::support::{fcmsim, root, scratch};

fn text(o: &Output) -> String {
    format!(
        "status {:?}\n{}{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn p(path: &Path) -> String {
    path.display().to_string()
}

/// A run of the tiny fixture (one trial per condition) into `dir`.
fn tiny_run(dir: &Path) {
    let o = fcmsim(&[
        "run",
        "tests/fixtures/experiments/tiny.ron",
        "--trials",
        "1",
        "-j",
        "1",
        "-q",
        "--out",
        &p(dir),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_committed_run_of_the_former_format_reads_and_rewrites_with_the_same_results() {
    let committed = root().join("tests/fixtures/former-format/results/e1-prior-knowledge");
    let dir = scratch("legacy");
    for f in ["experiment.ron", "run.json", "trials.csv"] {
        std::fs::copy(committed.join(f), dir.join(f)).unwrap();
    }
    let old = read(&committed.join("trials.csv"));
    assert!(old.starts_with("condition,trial,seed,"));
    assert!(old.lines().next().unwrap().ends_with(",behaviour_time"));
    let o = fcmsim(&["report", &p(&dir)]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("in the format before behaviour_time.csv"),
        "{out}"
    );
    // The same results, from the rewritten files.
    assert_eq!(
        read(&dir.join("summary.json")),
        read(&committed.join("summary.json"))
    );
    // Each packed cell is now the robot's rows of behaviour_time.csv; each decimal seed is
    // the same seed in hex.
    let new = read(&dir.join("trials.csv"));
    let behaviours = read(&dir.join("behaviour_time.csv"));
    let mut packed: std::collections::BTreeMap<(String, String, String), Vec<String>> =
        Default::default();
    for l in behaviours.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        packed
            .entry((f[0].into(), f[1].into(), f[2].into()))
            .or_default()
            .push(format!("{}={}", f[3], f[4]));
    }
    let (old_rows, new_rows): (Vec<&str>, Vec<&str>) =
        (old.lines().skip(1).collect(), new.lines().skip(1).collect());
    assert_eq!(old_rows.len(), new_rows.len());
    for (o, n) in old_rows.iter().zip(&new_rows) {
        let (of, nf): (Vec<&str>, Vec<&str>) = (o.split(',').collect(), n.split(',').collect());
        assert_eq!(of.len(), nf.len() + 1, "{o}\n{n}");
        let seed: u64 = of[2].parse().unwrap();
        assert_eq!(nf[2], format!("x{seed:016x}"));
        assert_eq!(of[..2], nf[..2]);
        assert_eq!(of[3..of.len() - 1], nf[3..]);
        let key = (nf[0].to_string(), nf[1].to_string(), nf[3].to_string());
        assert_eq!(packed[&key].join(";"), of[of.len() - 1], "{o}");
    }
    // The rewritten folder reads again, to the same files.
    let before = (new.clone(), behaviours.clone());
    let o = fcmsim(&["report", &p(&dir)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!text(&o).contains("warning"), "{}", text(&o));
    assert_eq!(
        (
            read(&dir.join("trials.csv")),
            read(&dir.join("behaviour_time.csv"))
        ),
        before
    );
}

#[test]
fn a_seed_as_trials_csv_writes_it_replays_the_trial() {
    let common = [
        "sim",
        "graphs/semantic_search.fcm",
        "worlds/four_rooms.world",
        "--graph",
        "semantic_search",
        "--layout",
        "one_to_one",
        "--max-time",
        "30",
    ];
    let run = |seed: &str| {
        let mut args = common.to_vec();
        args.extend(["--seed", seed]);
        let o = fcmsim(&args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let decimal = run("4046869278471170826");
    assert_eq!(run("x38295e2ae3b72b0a"), decimal);
    assert_eq!(run("0x38295E2AE3B72B0A"), decimal);
    let mut args = common.to_vec();
    args.extend(["--seed", "x38295e2ae3b72b0g"]);
    let o = fcmsim(&args);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("is not a seed"), "{}", text(&o));
}

#[test]
fn every_written_column_has_its_dictionary_entry_and_no_entry_lacks_its_column() {
    let dir = scratch("datapackage");
    tiny_run(&dir);
    let package: serde_json::Value =
        serde_json::from_str(&read(&dir.join("datapackage.json"))).unwrap();
    assert_eq!(package["profile"], "tabular-data-package");
    let resources = package["resources"].as_array().unwrap();
    let mut tables = Vec::new();
    for r in resources {
        let path = r["path"].as_str().unwrap();
        assert!(dir.join(path).is_file(), "{path} is listed but not written");
        let Some(fields) = r["schema"]["fields"].as_array() else {
            continue;
        };
        let header = read(&dir.join(path)).lines().next().unwrap().to_string();
        let names: Vec<&str> = fields.iter().map(|f| f["name"].as_str().unwrap()).collect();
        assert_eq!(names.join(","), header, "{path}");
        for f in fields {
            assert!(
                f["type"].is_string() && !f["description"].as_str().unwrap().is_empty(),
                "{path}: {f}"
            );
        }
        tables.push(path.to_string());
    }
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".csv") {
            assert!(
                tables.contains(&name),
                "{name} has no entry in datapackage.json"
            );
        }
    }
    assert!(tables.contains(&"meetings.csv".to_string()), "{tables:?}");
}

/// The fenced blocks of `lang` in the README's "Read a run" paragraph.
fn readme_blocks(lang: &str) -> Vec<String> {
    let readme = read(&root().join("README.md"));
    let start = readme
        .find("**Read a run**")
        .expect("the README reads a run");
    let section = &readme[start..];
    let end = section.find("\n**Sweeps").unwrap_or(section.len());
    let mut out = Vec::new();
    let mut rest = &section[..end];
    let fence = format!("```{lang}\n");
    while let Some(i) = rest.find(&fence) {
        let body = &rest[i + fence.len()..];
        let j = body.find("```").unwrap();
        out.push(body[..j].to_string());
        rest = &body[j..];
        rest = &rest[3..];
    }
    out
}

fn run_script(program: &str, args: &[&str], cwd: &Path) -> Option<String> {
    let o = Command::new(program)
        .args(args)
        .current_dir(cwd)
        .output()
        .ok()?;
    assert!(
        o.status.success(),
        "{program} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some(String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn the_readme_reads_a_run_in_pandas_r_and_the_standard_library() {
    let work = scratch("readme");
    let run = work.join("out/e5");
    tiny_run(&run);
    let seed = read(&run.join("trials.csv"))
        .lines()
        .nth(1)
        .unwrap()
        .rsplit("\",")
        .next()
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .to_string();
    assert!(seed.starts_with('x') && seed.len() == 17, "{seed}");
    let python = readme_blocks("python");
    assert_eq!(
        python.len(),
        2,
        "a pandas block and a standard-library block"
    );
    let (pandas, stdlib) = (&python[0], &python[1]);
    assert!(pandas.contains("import pandas") && !stdlib.contains("pandas"));
    let out = run_script("python3", &["-c", stdlib], &work).expect("python3 runs");
    assert!(out.contains("walk") && out.contains(&seed), "{out}");
    // pandas where some Python has it (Debian's python3-pandas is /usr/bin/python3's).
    let with_pandas = ["python3", "/usr/bin/python3"].into_iter().find(|py| {
        Command::new(py)
            .args(["-c", "import pandas"])
            .output()
            .is_ok_and(|o| o.status.success())
    });
    match with_pandas {
        Some(py) => {
            let out = run_script(py, &["-c", pandas], &work).unwrap();
            assert!(out.contains("walk") && out.contains(&seed), "{out}");
        }
        None => eprintln!("note: no Python here has pandas; its block was not run"),
    }
    let r = readme_blocks("r");
    assert_eq!(r.len(), 1);
    match run_script("Rscript", &["-e", &r[0]], &work) {
        Some(out) => {
            assert!(out.contains(&format!("\"{seed}\"")), "{out}");
            assert!(out.contains("walk"), "{out}");
        }
        None => eprintln!(
            "note: Rscript is not installed (apt-get install r-base-core); the R block was not run"
        ),
    }
}

#[test]
fn a_hand_edit_is_warned_by_report_and_merge_naming_the_file() {
    let dir = scratch("digest");
    let run = dir.join("run");
    tiny_run(&run);
    let run_json: serde_json::Value = serde_json::from_str(&read(&run.join("run.json"))).unwrap();
    for f in ["trials.csv", "behaviour_time.csv", "meetings.csv"] {
        assert!(run_json["rows"][f]["sha256"].is_string(), "{run_json}");
    }
    let o = fcmsim(&["report", &p(&run)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!text(&o).contains("warning"), "{}", text(&o));
    // A distance +0.001: a valid row, another value.
    let csv = read(&run.join("trials.csv"));
    let row = csv.lines().nth(1).unwrap();
    let mut f: Vec<String> = row.rsplitn(4, ',').map(str::to_string).collect();
    let d: f64 = f[2].parse().unwrap();
    f[2] = format!("{:.3}", d + 0.001);
    f.reverse();
    std::fs::write(run.join("trials.csv"), csv.replacen(row, &f.join(","), 1)).unwrap();
    for _ in 0..2 {
        let o = fcmsim(&["report", &p(&run)]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        assert!(
            text(&o).contains(&format!(
                "warning: {} is not what fcmsim wrote",
                p(&run.join("trials.csv"))
            )),
            "{}",
            text(&o)
        );
    }
    let o = fcmsim(&["merge", &p(&run), "--out", &p(&dir.join("merged"))]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains("trials.csv is not what fcmsim wrote"),
        "{}",
        text(&o)
    );
}

#[test]
fn resume_passes_another_build_of_the_same_simulation_and_records_an_override() {
    let dir = scratch("resume-build");
    tiny_run(&dir);
    let path = dir.join("run.json");
    let mut info: serde_json::Value = serde_json::from_str(&read(&path)).unwrap();
    assert_eq!(
        info["simulation"],
        fcmsim::experiment::provenance::SIMULATION
    );
    let resume = |extra: &[&str]| {
        let out = p(&dir);
        let mut args = vec![
            "run",
            "tests/fixtures/experiments/tiny.ron",
            "--trials",
            "1",
            "-q",
            "--resume",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        fcmsim(&args)
    };
    // Another commit of the same simulation version: the trials would be the same.
    info["provenance"]["commit"] = "0123456789abcdef0123456789abcdef01234567".into();
    std::fs::write(&path, serde_json::to_string_pretty(&info).unwrap()).unwrap();
    let o = resume(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // Another simulation version: refused, unless overridden, and the override is recorded.
    let mut info: serde_json::Value = serde_json::from_str(&read(&path)).unwrap();
    info["provenance"]["commit"] = "0123456789abcdef0123456789abcdef01234567".into();
    info["simulation"] = "0000000000000000-0000000000000000".into();
    std::fs::write(&path, serde_json::to_string_pretty(&info).unwrap()).unwrap();
    let o = resume(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--allow-other-build"), "{}", text(&o));
    let o = resume(&["--allow-other-build"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let info: serde_json::Value = serde_json::from_str(&read(&path)).unwrap();
    let overridden = info["overridden"][0].as_str().unwrap_or_default();
    assert!(overridden.contains("0000000000000000"), "{info}");
    assert!(read(&dir.join("report.md")).contains("Resumed past a refusal"));
    // Other sources are never let past.
    let mut info = info;
    info["provenance"]["sim_params"] = "0".repeat(64).into();
    std::fs::write(&path, serde_json::to_string_pretty(&info).unwrap()).unwrap();
    let o = resume(&["--allow-other-build"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("other sources"), "{}", text(&o));
}
