//! `fcmsim run --slurm`, `fcmsim status` and `merge` of incomplete shard sets, through the
//! shipped binary on the tiny fixture, without a SLURM: the scripts are run by bash as SLURM
//! would run them (task by task with `SLURM_ARRAY_TASK_ID`), and every bad input is refused
//! with nothing written. (The same under a real SLURM: `tests/slurm/run.sh`, run by ./test.)

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::support::{describe, fcmsim, path_arg as p, root, scratch};

const TINY: &str = "tests/fixtures/experiments/tiny.ron";
const OTHER_VERSION: &str = "tests/fixtures/experiments/tiny2.ron";

#[track_caller]
fn assert_code(out: &Output, code: i32, needles: &[&str]) {
    let text = describe(out, None);
    assert_eq!(out.status.code(), Some(code), "{text}");
    for n in needles {
        assert!(text.contains(n), "`{n}` not in:\n{text}");
    }
}

/// Every file under `dir` (relative path -> bytes), lock files aside.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let e = e.unwrap();
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
            } else if e.file_name() != ".fcmsim.lock" {
                let name = path.strip_prefix(dir).unwrap().display().to_string();
                out.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    out
}

/// Runs `script` with bash as SLURM would, with `env` set.
fn bash(script: &Path, env: &[(&str, &str)]) -> Output {
    let mut c = Command::new("bash");
    c.arg(script).current_dir(root());
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("bash runs")
}

fn status_json(dirs: &[&Path]) -> serde_json::Value {
    let mut args = vec!["status".to_string(), "--format".into(), "json".into()];
    args.extend(dirs.iter().map(|d| p(d)));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = fcmsim(&args);
    assert_code(&out, 0, &[]);
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}\n{}", describe(&out, None)))
}

#[test]
fn the_scripts_run_the_shards_and_merge_them_into_the_unsharded_run() {
    let dir = scratch("scripts");
    let jobs = dir.join("job");
    let merged = dir.join("merged");
    let binary = env!("CARGO_BIN_EXE_fcmsim");
    let out = fcmsim(&[
        "run",
        TINY,
        "--trials",
        "2",
        "--slurm",
        &p(&jobs),
        "--shards",
        "3",
        "--out",
        &p(&merged),
        "--partition",
        "short",
        "--time",
        "0:10:00",
        "--mem",
        "1G",
        "--cpus-per-task",
        "2",
        "--sbatch=--account=fcm",
        "--fcmsim",
        binary,
    ]);
    assert_code(&out, 0, &["3 shards", "submit.sh"]);
    let array = std::fs::read_to_string(jobs.join("array.sbatch")).unwrap();
    let experiment = p(&root().join(TINY));
    for needle in [
        "#SBATCH --array=1-3\n",
        "#SBATCH --cpus-per-task=2\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --time=0:10:00\n",
        "#SBATCH --mem=1G\n",
        "#SBATCH --account=fcm\n",
        "#SBATCH --requeue\n",
        &format!("#SBATCH --output={}/logs/array-%A_%a.out\n", p(&jobs)),
        &format!("exec {binary} run {experiment} --trials 2 \\\n"),
        "--shard \"$shard/3\" --resume --jobs \"${SLURM_CPUS_PER_TASK:-2}\"",
        &format!("--out {}/shards/\"$shard\"\n", p(&jobs)),
    ] {
        assert!(array.contains(needle), "`{needle}` not in:\n{array}");
    }
    let merge = std::fs::read_to_string(jobs.join("merge.sbatch")).unwrap();
    assert!(
        merge.contains(&format!(
            "exec {binary} merge {}/shards/{{1..3}} --out {}\n",
            p(&jobs),
            p(&merged)
        )),
        "{merge}"
    );
    assert!(
        merge.contains("#SBATCH --kill-on-invalid-dep=yes\n"),
        "{merge}"
    );
    let submit = std::fs::read_to_string(jobs.join("submit.sh")).unwrap();
    assert!(
        submit.contains("--dependency=\"afterok:$array\""),
        "{submit}"
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(jobs.join("submit.sh"))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(mode & 0o111, 0o111, "submit.sh is executable");
    }

    // Before any task: three shards not started.
    let s = status_json(&[&jobs]);
    assert_eq!(s["done"], 0);
    assert_eq!(s["due"], 4);
    let states: Vec<&str> = s["folders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["state"].as_str().unwrap())
        .collect();
    assert_eq!(states, ["not-started"; 3]);
    assert_eq!(s["merge"]["ok"], false);

    // The tasks, as SLURM runs them; a task run twice (requeued) only resumes.
    for k in ["1", "2", "3", "2"] {
        let out = bash(
            &jobs.join("array.sbatch"),
            &[("SLURM_ARRAY_TASK_ID", k), ("SLURM_CPUS_PER_TASK", "2")],
        );
        assert_code(&out, 0, &[]);
    }
    let out = bash(&jobs.join("array.sbatch"), &[]);
    assert_code(
        &out,
        1,
        &["SLURM_ARRAY_TASK_ID", "submit this script with sbatch"],
    );
    let s = status_json(&[&jobs]);
    assert_eq!(s["done"], 4, "{s}");
    assert_eq!(s["merge"]["ok"], true, "{s}");
    assert_eq!(s["merged"]["state"], "not-started", "{s}");
    assert_code(
        &bash(&jobs.join("merge.sbatch"), &[]),
        0,
        &["merged 4 of 4"],
    );
    let s = status_json(&[&jobs]);
    assert_eq!(s["merged"]["state"], "done", "{s}");

    let whole = dir.join("whole");
    assert_code(
        &fcmsim(&[
            "run",
            TINY,
            "--trials",
            "2",
            "-q",
            "-j",
            "1",
            "--out",
            &p(&whole),
        ]),
        0,
        &[],
    );
    for f in ["trials.csv", "meetings.csv", "summary.json"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{f} of the merged array differs from the unsharded run's"
        );
    }

    // Writing the scripts again for the same run is fine: the folders hold its trials.
    let again = fcmsim(&[
        "run",
        TINY,
        "--trials",
        "2",
        "--slurm",
        &p(&jobs),
        "--shards",
        "3",
        "--out",
        &p(&merged),
        "-q",
    ]);
    assert_code(&again, 0, &[]);
}

#[test]
fn bad_input_is_refused_and_nothing_is_written() {
    let dir = scratch("bad");
    let jobs = dir.join("job");
    let jobs_s = p(&jobs);
    let write = |extra: &[&str]| {
        let mut args = vec!["run", TINY, "--trials", "2", "--slurm", &jobs_s];
        args.extend(extra);
        fcmsim(&args)
    };
    let cases: &[(&[&str], &[&str])] = &[
        (&["--shards", "0"], &["--shards 0", "at least 1 shard"]),
        (
            &["--shards", "5"],
            &[
                "--shards 5",
                "only 4 trials (2 conditions x 2)",
                "at most --shards 4",
            ],
        ),
        (
            &["--shards", "2", "--time", "2h"],
            &["--time `2h`", "HH:MM:SS"],
        ),
        (&["--shards", "2", "--mem", "4GB"], &["--mem `4GB`"]),
        (
            &["--shards", "2", "--partition", "a b"],
            &["--partition `a b`"],
        ),
        (
            &["--shards", "2", "--sbatch", "account=x"],
            &["--sbatch `account=x`"],
        ),
        (
            &["--shards", "2", "--cpus-per-task", "0"],
            &["--cpus-per-task"],
        ),
        (
            &["--shards", "2", "--fcmsim", "/no/such/fcmsim"],
            &["--fcmsim /no/such/fcmsim: no such file"],
        ),
    ];
    for (extra, needles) in cases {
        assert_code(&write(extra), 2, needles);
        assert!(!jobs.exists(), "{extra:?} wrote {}", jobs.display());
    }
    assert_code(&write(&[]), 2, &["--shards"]);
    assert_code(&fcmsim(&["run", TINY, "--shards", "2"]), 2, &["--slurm"]);
    assert_code(
        &write(&["--shards", "2", "--shard", "1/2"]),
        2,
        &["cannot be used with"],
    );
    assert!(!jobs.exists());

    // No SLURM on the machine: --submit refuses before writing.
    let empty = dir.join("empty-path");
    std::fs::create_dir_all(&empty).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fcmsim"))
        .args([
            "run", TINY, "--trials", "2", "--slurm", &jobs_s, "--shards", "2", "--submit",
        ])
        .current_dir(root())
        .env("PATH", &empty)
        .output()
        .unwrap();
    assert_code(&out, 2, &["sbatch is not on PATH", "nothing was written"]);
    assert!(!jobs.exists());

    // An --out that holds another run: of other settings, or of another experiment.
    let other = dir.join("other");
    assert_code(
        &fcmsim(&["run", TINY, "--trials", "1", "-q", "--out", &p(&other)]),
        0,
        &[],
    );
    let before = tree(&other);
    assert_code(
        &write(&["--shards", "2", "--out", &p(&other)]),
        2,
        &[
            "holds a run of this experiment with seed 3, 1 trials per condition, unsharded, not seed 3, 2 trials",
        ],
    );
    std::fs::copy(root().join(OTHER_VERSION), other.join("experiment.ron")).unwrap();
    let before_other = tree(&other);
    assert_code(
        &write(&["--shards", "2", "--out", &p(&other)]),
        2,
        &[
            "holds the results of `tiny-fixture`, another experiment",
            "nothing was written",
        ],
    );
    assert!(!jobs.exists());
    assert_eq!(tree(&other), before_other);
    assert_ne!(before, before_other);

    // A shard folder of another shard count, and a scripts' folder of another run.
    assert_code(&write(&["--shards", "2", "-q"]), 0, &[]);
    assert_code(
        &fcmsim(&[
            "run",
            TINY,
            "--trials",
            "2",
            "-q",
            "--shard",
            "1/2",
            "--out",
            &format!("{jobs_s}/shards/1"),
        ]),
        0,
        &[],
    );
    let written = tree(&jobs);
    assert_code(
        &write(&["--shards", "3"]),
        2,
        &[
            "holds a run of this experiment with seed 3, 2 trials per condition, shard 1/2, not seed 3, 2 trials per condition, shard 1/3",
        ],
    );
    assert_code(
        &fcmsim(&[
            "run", TINY, "--trials", "1", "--slurm", &jobs_s, "--shards", "2",
        ]),
        2,
        &["holds the job array of another run", "nothing was written"],
    );
    assert_eq!(tree(&jobs), written);
}

#[test]
fn status_and_merge_name_the_missing_shards_and_see_running_and_torn_folders() {
    let dir = scratch("status");
    let shard = |k: u32| dir.join(format!("s{k}"));
    for k in [1, 3] {
        let s = format!("{k}/3");
        assert_code(
            &fcmsim(&[
                "run",
                TINY,
                "--trials",
                "2",
                "-q",
                "--shard",
                &s,
                "--out",
                &p(&shard(k)),
            ]),
            0,
            &[],
        );
    }
    // Shard 2 of 3 is nowhere: status names it, and so does merge, which creates nothing.
    let s = status_json(&[&shard(1), &shard(3)]);
    assert_eq!(s["done"], 3, "{s}");
    assert_eq!(s["due"], 4, "{s}");
    let folders = s["folders"].as_array().unwrap();
    assert_eq!(folders.len(), 3, "{s}");
    assert_eq!(folders[1]["shard"], "2/3");
    assert_eq!(folders[1]["state"], "not-started");
    assert_eq!(folders[1]["missing"][0]["condition"], "near, \"crowded\"");
    assert_eq!(folders[1]["missing"][0]["trial"], 1);
    assert_eq!(s["merge"]["ok"], false);
    let out = fcmsim(&["status", &p(&shard(1)), &p(&shard(3))]);
    assert_code(
        &out,
        0,
        &[
            "3 of 4 trials done, 1 to go",
            "shard 2/3",
            "not started",
            "(no folder given)",
        ],
    );
    let merged = dir.join("merged");
    let merge = |dirs: &[PathBuf]| {
        let mut args = vec!["merge".to_string()];
        args.extend(dirs.iter().map(|d| p(d)));
        args.extend(["--out".to_string(), p(&merged)]);
        fcmsim(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert_code(
        &merge(&[shard(1), shard(3)]),
        1,
        &[
            "3 of the 4 trials",
            "shard 2/3: no folder of it was given",
            "`near, \"crowded\"` trial 1",
        ],
    );
    assert_code(
        &merge(&[shard(1), shard(2), shard(3)]),
        1,
        &[
            "shard 2/3: no folder of it was given",
            "s2 holds no run (no run.json)",
        ],
    );
    assert!(!merged.exists() && !shard(2).exists());

    // A run writes shard 1 (holds its lock): status does not wait, and says so.
    {
        let lock = std::fs::OpenOptions::new()
            .write(true)
            .open(shard(1).join(".fcmsim.lock"))
            .unwrap();
        let mut lock = fd_lock::RwLock::new(lock);
        let _held = lock.write().unwrap();
        let s = status_json(&[&shard(1), &shard(3)]);
        assert_eq!(s["folders"][0]["state"], "running", "{s}");
        assert_eq!(s["folders"][0]["done"], 2, "{s}");
        assert!(
            s["merge"]["message"]
                .as_str()
                .unwrap()
                .contains("shard 1/3"),
            "{s}"
        );
    }

    // A kill's torn last row, and a temporary file, are reported; the run's trials still are.
    let csv = shard(3).join("trials.csv");
    let mut text = std::fs::read(&csv).unwrap();
    text.extend_from_slice(b"walk,1,123");
    std::fs::write(&csv, &text).unwrap();
    std::fs::write(shard(3).join(".summary.json.1-0.tmp~"), "x").unwrap();
    let s = status_json(&[&shard(1), &shard(3)]);
    let torn = s["folders"][2]["torn"].as_array().unwrap();
    assert_eq!(torn.len(), 2, "{s}");
    assert_eq!(s["folders"][2]["state"], "done", "{s}");

    // A folder that cannot be read is broken: exit 1, and the rest is still reported.
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::copy(shard(1).join("run.json"), broken.join("run.json")).unwrap();
    std::fs::copy(
        shard(1).join("experiment.ron"),
        broken.join("experiment.ron"),
    )
    .unwrap();
    std::fs::write(broken.join("trials.csv"), "not,a,header\n").unwrap();
    let out = fcmsim(&["status", &p(&shard(3)), &p(&broken)]);
    assert_code(&out, 1, &["broken", "trials.csv"]);

    // Not a run folder at all, or nothing there.
    assert_code(
        &fcmsim(&["status", &p(&dir)]),
        2,
        &["neither a run folder", "slurm.json"],
    );
    assert_code(
        &fcmsim(&["status", &p(&dir.join("nothing"))]),
        2,
        &["no such folder"],
    );

    // With shard 2 run, merge would succeed, and does.
    assert_code(
        &fcmsim(&[
            "run",
            TINY,
            "--trials",
            "2",
            "-q",
            "--shard",
            "2/3",
            "--out",
            &p(&shard(2)),
        ]),
        0,
        &[],
    );
    let s = status_json(&[&shard(1), &shard(2), &shard(3)]);
    assert_eq!(s["merge"]["ok"], true, "{s}");
    assert_eq!(s["done"], 4, "{s}");
    assert_code(
        &merge(&[shard(1), shard(2), shard(3)]),
        0,
        &["merged 4 of 4"],
    );
}
