//! Seeing a run: `sim --from` re-runs one trial of a run folder bit for bit, `sim --watch`
//! re-runs on a save, `params` lists the simulator's parameters, a closed pipe ends quietly.
//! (The viewer page itself is tested in a browser: tests/browser.)

use std::io::{BufRead, BufReader, Read};
use std::process::{Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use crate::support::{command, fcmsim as run, root, scratch};

fn text(out: &Output) -> String {
    format!(
        "status {:?}\n{}{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

const FIXTURE: &str = "tests/fixtures/experiments/runner.ron";

#[test]
fn from_a_run_folder_reproduces_the_trials_rows() {
    let dir = scratch("from");
    let out_arg = dir.join("run").display().to_string();
    let out = run(&[
        "run", FIXTURE, "--trials", "3", "--jobs", "2", "-q", "--out", &out_arg,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let trials = std::fs::read_to_string(dir.join("run/trials.csv")).unwrap();
    for (condition, trial) in [
        ("prior", "1"),
        ("swarm", "2"),
        ("noise/sim.proximity_noise=0.1", "0"),
    ] {
        let page = dir.join(format!("{}-{trial}.html", condition.replace('/', "_")));
        let page_arg = page.display().to_string();
        let args = [
            "sim",
            "--from",
            &out_arg,
            "--condition",
            condition,
            "--trial",
            trial,
            "--experiment",
            FIXTURE,
            "--html",
            &page_arg,
            "--format",
            "json",
        ];
        let out = run(&args);
        let t = text(&out);
        assert_eq!(out.status.code(), Some(0), "{t}");
        assert!(t.contains("same results as trial"), "{t}");
        // The re-run's robots are the rows of trials.csv, to the last digit.
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let prefix = format!("{condition},{trial},");
        let rows: Vec<&str> = trials.lines().filter(|l| l.starts_with(&prefix)).collect();
        assert_eq!(rows.len(), v["robots"].as_array().unwrap().len(), "{t}");
        for (row, robot) in rows.iter().zip(v["robots"].as_array().unwrap()) {
            // The distance is column 12 (after it: the sanity columns).
            let distance = row.split(',').nth(11).unwrap();
            assert_eq!(
                distance,
                format!("{:.3}", robot["distance"].as_f64().unwrap()),
                "{row}"
            );
        }
        assert!(page.is_file());
    }
    // Without --experiment, the definition is looked for as experiments/NAME.ron: not there.
    let out = run(&[
        "sim",
        "--from",
        &out_arg,
        "--condition",
        "prior",
        "--trial",
        "0",
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    assert!(t.contains("give that file with --experiment FILE"), "{t}");
    let out = run(&[
        "sim",
        "--from",
        &out_arg,
        "--condition",
        "prio",
        "--trial",
        "0",
        "--experiment",
        FIXTURE,
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    assert!(t.contains("did you mean `prior`?"), "{t}");
}

/// Lines of a child's stream, delivered as they come.
fn lines(stream: impl Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Waits for a line containing `needle`, returning everything read so far.
fn wait_for(rx: &mpsc::Receiver<String>, needle: &str, seen: &mut String) {
    loop {
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(l) => {
                seen.push_str(&l);
                seen.push('\n');
                if l.contains(needle) {
                    return;
                }
            }
            Err(_) => panic!("no `{needle}` within 60 s:\n{seen}"),
        }
    }
}

#[test]
fn watch_reruns_when_a_watched_file_is_saved() {
    let dir = scratch("watch");
    for f in ["semantic_search.fcm", "behaviours.fcm"] {
        std::fs::copy(root().join("graphs").join(f), dir.join(f)).unwrap();
    }
    let graph = dir.join("semantic_search.fcm");
    let graph_arg = graph.display().to_string();
    let mut child = command(&[
        "sim",
        &graph_arg,
        "worlds/four_rooms.world",
        "--graph",
        "semantic_search",
        "--knowledge",
        "one_to_one",
        "--robots",
        "2",
        "--max-time",
        "30",
        "--watch",
    ])
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let out = lines(child.stdout.take().unwrap());
    let err = lines(child.stderr.take().unwrap());
    let (mut so, mut se) = (String::new(), String::new());
    wait_for(&out, "robot  search time", &mut so);
    wait_for(&err, "waiting for a change to 3 files", &mut se);
    // An edit in an import: the run stops on the error, and says so.
    let import = dir.join("behaviours.fcm");
    let original = std::fs::read_to_string(&import).unwrap();
    std::fs::write(&import, format!("{original}\nconcept broken = \n")).unwrap();
    wait_for(&err, "[watch] run 2", &mut se);
    wait_for(&err, "waiting for a change", &mut se);
    assert!(se.contains("error"), "{se}");
    // Fixed, with another weight in the graph: a new table.
    std::fs::write(&import, &original).unwrap();
    let text = std::fs::read_to_string(&graph).unwrap();
    std::fs::write(
        &graph,
        text.replace(
            "obstacle_avoidance(w = -0.5 m/s)",
            "obstacle_avoidance(w = -0.3 m/s)",
        ),
    )
    .unwrap();
    wait_for(&err, "[watch] run 3", &mut se);
    wait_for(&out, "robot  search time", &mut so);
    child.kill().unwrap();
    let _ = child.wait();
    assert_eq!(so.matches("robot  search time").count(), 2, "{so}");
}

#[test]
fn params_lists_every_parameter_and_set_suggests_names() {
    let out = run(&["params"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    insta::assert_snapshot!("params", String::from_utf8_lossy(&out.stdout));
    let out = run(&["params", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let noise = v
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "proximity_noise")
        .unwrap();
    assert_eq!(
        noise["default"], 0.05,
        "the study's IR noise is the default"
    );
    let out = run(&[
        "sim",
        "graphs/semantic_search.fcm",
        "worlds/four_rooms.world",
        "--graph",
        "semantic_search",
        "--set",
        "sim.proximty_noise=0",
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(t.contains("did you mean `sim.proximity_noise`?"), "{t}");
}

#[test]
fn hmm_prior_without_knowledge_defaults_to_the_one_fitting_table() {
    let out = run(&[
        "sim",
        "graphs/semantic_search.fcm",
        "worlds/four_rooms.world",
        "--graph",
        "semantic_search",
        "--max-time",
        "5",
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(0), "{t}");
    assert!(
        t.contains("has an hmm(prior) node and no --knowledge was given: using `one_to_one`"),
        "{t}"
    );
}

#[test]
fn a_closed_pipe_ends_quietly() {
    for args in [
        &["lints"][..],
        &[
            "sim",
            "graphs/semantic_search.fcm",
            "worlds/four_rooms.world",
            "--graph",
            "semantic_search",
            "--max-time",
            "2",
        ],
    ] {
        let mut child = command(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before anything is written (as `head` does once it has its
        // lines), so the first write meets a closed pipe.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// The trace's text columns say in words what each robot sent, heard and holds.
#[test]
fn the_trace_decodes_messages_and_knowledge() {
    let dir = scratch("texts");
    let trace = dir.join("sharing.csv");
    let out = run(&[
        "sim",
        "graphs/room_sharing.fcm",
        "worlds/four_rooms.world",
        "--knowledge",
        "one_to_one",
        "--robots",
        "6",
        "--seed",
        "2",
        "--max-time",
        "30",
        "--trace",
        &trace.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let mut rd = csv::Reader::from_path(&trace).unwrap();
    let head = rd.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let (sent, heard, sent_text, heard_text) = (
        col("sent"),
        col("heard"),
        col("sent_message"),
        col("heard_messages"),
    );
    let (mut estimates, mut relayed) = (0, 0);
    for rec in rd.records() {
        let rec = rec.unwrap();
        // A message is described exactly when one was sent, and every heard one is listed.
        assert_eq!(&rec[sent] == "1", !rec[sent_text].is_empty(), "{rec:?}");
        let n: usize = rec[heard].parse().unwrap();
        let listed = if rec[heard_text].is_empty() {
            0
        } else {
            rec[heard_text].split(" | ").count()
        };
        assert_eq!(n, listed, "{rec:?}");
        let estimate = |s: &str| {
            s.strip_prefix("estimate R")
                .is_some_and(|r| r.len() == 8 && r.ends_with(')'))
        };
        if estimate(&rec[sent_text]) {
            estimates += 1;
        }
        for m in rec[heard_text].split(" | ").filter(|m| !m.is_empty()) {
            let (from, msg) = m.split_once(": ").unwrap();
            assert!(from.starts_with("robot "), "{m}");
            assert!(estimate(msg), "{m}");
            relayed += 1;
        }
    }
    assert!(estimates > 0 && relayed > 0, "{estimates} {relayed}");

    let trace = dir.join("landmarks.csv");
    let out = run(&[
        "sim",
        "graphs/landmarks.fcm",
        "worlds/landmarks.world",
        "--robots",
        "2",
        "--max-time",
        "5",
        "--trace",
        &trace.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let mut rd = csv::Reader::from_path(&trace).unwrap();
    let k = rd.headers().unwrap().iter().position(|h| h == "knowledge");
    let first = rd.records().next().unwrap().unwrap();
    assert!(
        first[k.unwrap()].starts_with("no description, hop 0"),
        "{first:?}"
    );
}

/// The frames of a GIF as RGBA images: (width, height, pixels per frame).
fn gif_frames(path: &std::path::Path) -> (u32, u32, Vec<Vec<u8>>) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (d.width() as u32, d.height() as u32);
    let mut frames = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width as u32, f.height as u32), (w, h), "whole frames");
        frames.push(f.buffer.to_vec());
    }
    (w, h, frames)
}

#[test]
fn render_a_gif_of_a_run_folders_trial_with_its_labels() {
    let dir = scratch("render-from");
    let run_dir = dir.join("run").display().to_string();
    let out = run(&[
        "run", FIXTURE, "--trials", "1", "--jobs", "2", "-q", "--out", &run_dir,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let gif = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        let p = path.display().to_string();
        let mut args = vec![
            "render",
            "--from",
            &run_dir,
            "--condition",
            "swarm",
            "--trial",
            "0",
            "--experiment",
            FIXTURE,
            "--gif",
            &p,
            "--start",
            "5",
            "--end",
            "25",
            "--width",
            "320",
        ];
        args.extend_from_slice(extra);
        (run(&args), path)
    };
    let (out, labelled) = gif("swarm.gif", &[]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(0), "{t}");
    // Re-run from its seed and checked against the run's row, quietly (no results table).
    assert!(t.contains("same results as trial 0 of `swarm`"), "{t}");
    assert!(out.stdout.is_empty(), "{t}");
    // 5 s to 25 s at 10 trial seconds a second, 10 frames a second.
    assert!(t.contains("21 frames"), "{t}");
    let (w, h, frames) = gif_frames(&labelled);
    assert_eq!((w, frames.len()), (320, 21));
    // Without text the image ends under the arena: the labels are the difference.
    let (out, bare) = gif("bare.gif", &["--no-labels"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let (bw, bh, bare_frames) = gif_frames(&bare);
    assert_eq!((bw, bare_frames.len()), (320, 21));
    assert!(
        h > bh + 30,
        "a time line and a legend under the arena: {h} vs {bh}"
    );
    let dark = |px: &[u8], y0: u32, y1: u32, x0: u32, x1: u32| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| ((y * w + x) * 4) as usize))
            .filter(|&i| px[i] < 60 && px[i + 1] < 60 && px[i + 2] < 60)
            .count()
    };
    // The time line changes from the first frame to the last; the legend does not.
    let time_row = bh - 6;
    let (first, last) = (&frames[0], &frames[20]);
    assert!(
        dark(first, time_row, time_row + 9, 12, 200) > 20,
        "the time is written"
    );
    let strip = |px: &[u8]| -> Vec<u8> {
        px[(time_row * w * 4) as usize..((time_row + 9) * w * 4) as usize].to_vec()
    };
    assert!(strip(first) != strip(last), "the time moves");
    // (The progress bar, the last 4 rows, moves too.)
    let legend =
        |px: &[u8]| px[((time_row + 14) * w * 4) as usize..((h - 4) * w * 4) as usize].to_vec();
    assert!(legend(first) == legend(last), "the legend stays");
    assert!(
        dark(first, time_row + 14, h - 6, 12, w - 12) > 100,
        "the legend is written"
    );
    // Room names: four_rooms's R2 is centred at the top of the top-right room (no robot
    // there yet: they start in R1).
    let grey = |px: &[u8], y0: u32, y1: u32, x0: u32, x1: u32| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| ((y * w + x) * 4) as usize))
            .filter(|&i| (px[i], px[i + 1], px[i + 2]) == (0x66, 0x66, 0x66))
            .count()
    };
    let mid = 12 + 3 * (w - 24) / 4;
    assert!(
        grey(first, 16, 30, mid - 12, mid + 12) > 10,
        "R2 is labelled"
    );
    assert_eq!(grey(&bare_frames[0], 16, 30, mid - 12, mid + 12), 0);
    // The same trial through a trace draws the same animation.
    let csv = dir.join("swarm.csv").display().to_string();
    let out = run(&[
        "sim",
        "--from",
        &run_dir,
        "--condition",
        "swarm",
        "--trial",
        "0",
        "--experiment",
        FIXTURE,
        "--trace",
        &csv,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let traced = dir.join("traced.gif").display().to_string();
    let out = run(&[
        "render", "--trace", &csv, "--gif", &traced, "--start", "5", "--end", "25", "--width",
        "320",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let (tw, th, traced_frames) = gif_frames(std::path::Path::new(&traced));
    assert_eq!((tw, th, traced_frames.len()), (w, h, 21));
    // Bad input: clear errors, nothing written.
    for (args, says) in [
        (
            vec!["--condition", "swam", "--trial", "0"],
            "did you mean `swarm`?",
        ),
        (
            vec![
                "--condition",
                "swarm",
                "--trial",
                "0",
                "--start",
                "9",
                "--end",
                "3",
            ],
            "--end 3 is before --start 9",
        ),
    ] {
        let p = dir.join("bad.gif").display().to_string();
        let mut a = vec![
            "render",
            "--from",
            &run_dir,
            "--experiment",
            FIXTURE,
            "--gif",
            &p,
        ];
        a.extend(args);
        let out = run(&a);
        let t = text(&out);
        assert_eq!(out.status.code(), Some(2), "{t}");
        assert!(t.contains(says), "{t}");
        assert!(!dir.join("bad.gif").exists());
    }
    let not_a_run = dir.display().to_string();
    let out = run(&[
        "render",
        "--from",
        &not_a_run,
        "--condition",
        "swarm",
        "--trial",
        "0",
        "--gif",
        "x.gif",
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    assert!(t.contains("is not a run folder"), "{t}");
    let out = run(&["render", "--from", &run_dir, "--gif", "x.gif"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
}
