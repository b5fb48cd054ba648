//! The command line end to end: each test runs the `fcmsim` binary and snapshots its exit
//! status, stdout and stderr together (jj style), with temporary paths made path-independent.

use std::path::Path;
use std::process::Output;

use crate::support::{command, describe, root, scratch};

fn fcmsim_output(cwd: &Path, args: &[&str]) -> Output {
    command(args)
        .current_dir(cwd)
        .output()
        .expect("the fcmsim binary runs")
}

/// Runs `fcmsim ARGS` in `cwd` and describes the outcome.
fn fcmsim(cwd: &Path, args: &[&str]) -> (i32, String) {
    let out = fcmsim_output(cwd, args);
    (out.status.code().unwrap_or(-1), describe(&out, None))
}

// ---------------------------------------------------------------------------------------------
// check

#[test]
fn check_bad_folder_renders_every_diagnostic() {
    let (code, text) = fcmsim(root(), &["check", "tests/fixtures/cli/bad"]);
    assert_eq!(code, 1, "{text}");
    // One diagnostic from each bad file.
    for file in ["errors.fcm", "warning.fcm", "bad.world"] {
        assert!(
            text.contains(&format!("tests/fixtures/cli/bad/{file}:")),
            "{text}"
        );
    }
    insta::assert_snapshot!("check_bad_folder", text);
}

#[test]
fn check_json_is_one_object_per_line() {
    let (code, text) = fcmsim(
        root(),
        &["check", "--format", "json", "tests/fixtures/cli/bad"],
    );
    assert_eq!(code, 1, "{text}");
    let out = fcmsim_output(
        root(),
        &["check", "--format", "json", "tests/fixtures/cli/bad"],
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let mut lines = 0;
    for line in stdout.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("each line is JSON");
        let o = v.as_object().expect("each line is an object");
        for key in ["code", "severity", "message", "file"] {
            assert!(o[key].is_string(), "{key} in {line}");
        }
        for key in ["line", "column", "start", "end"] {
            assert!(o[key].is_u64(), "{key} in {line}");
        }
        assert!(o.contains_key("help"), "help in {line}");
        assert!(o["start"].as_u64() <= o["end"].as_u64(), "{line}");
        assert!(
            ["error", "warning"].contains(&o["severity"].as_str().unwrap()),
            "{line}"
        );
        lines += 1;
    }
    // The same diagnostics as the human form: 5 errors and 3 warnings.
    assert_eq!(lines, 8, "{stdout}");
    insta::assert_snapshot!("check_json", text);
}

#[test]
fn deny_warnings_fails_on_a_warning() {
    let file = "tests/fixtures/cli/warn/warning-only.fcm";
    let (code, allowed) = fcmsim(root(), &["check", file]);
    assert_eq!(code, 0, "{allowed}");
    assert!(allowed.contains("1 warning"), "{allowed}");
    let (code, denied) = fcmsim(root(), &["check", "--deny", "warnings", file]);
    assert_eq!(code, 1, "{denied}");
    insta::assert_snapshot!("check_warning_allowed", allowed);
    insta::assert_snapshot!("check_warning_denied", denied);
}

#[test]
fn check_draws_100_diagnostics_per_file_then_counts_the_rest() {
    let dir = scratch("many-errors");
    let mut text = String::from("graph g {\n");
    for i in 0..75 {
        text.push_str(&format!("    a{i} -> b{i} : 1\n"));
    }
    text.push_str("}\n");
    std::fs::write(dir.join("many.fcm"), text).unwrap();
    let out = fcmsim_output(&dir, &["check", "many.fcm"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(stderr.matches("unknown-name").count(), 100, "{stderr}");
    assert!(
        stderr.contains("many.fcm: and 50 more errors, not shown"),
        "{stderr}"
    );
    assert!(
        stderr.ends_with("checked 1 file: 150 errors, 0 warnings\n"),
        "{stderr}"
    );
    // JSON lists every diagnostic.
    let out = fcmsim_output(&dir, &["check", "--format", "json", "many.fcm"]);
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 150);
}

#[test]
fn check_and_fmt_report_a_file_that_is_not_utf8() {
    let dir = scratch("not-utf8");
    std::fs::write(dir.join("latin1.fcm"), b"graph g {\n    # caf\xe9\n}\n").unwrap();
    let (code, text) = fcmsim(&dir, &["check", "latin1.fcm"]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("not-utf8"), "{text}");
    assert!(
        text.contains("byte 0xe9 at byte offset 19 (line 2, column 10)"),
        "{text}"
    );
    assert!(text.contains("latin1.fcm:2:10"), "{text}");
    assert!(!text.contains("import-not-found"), "{text}");
    let (code, text) = fcmsim(&dir, &["fmt", "latin1.fcm"]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("not UTF-8 text: byte 0xe9 at byte offset 19"),
        "{text}"
    );
}

#[test]
fn check_missing_path_is_a_usage_error() {
    let (code, text) = fcmsim(root(), &["check", "tests/fixtures/cli/no-such-folder"]);
    assert_eq!(code, 2, "{text}");
    insta::assert_snapshot!("check_missing_path", text);
}

#[test]
fn shipped_sources_check_clean() {
    // With no paths, check takes graphs/, worlds/ and experiments/ of the current folder.
    let (code, text) = fcmsim(root(), &["check"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains(" 0 errors, 0 warnings"), "{text}");
    let (code, text) = fcmsim(root(), &["check", "--deny", "warnings", "graphs", "worlds"]);
    assert_eq!(code, 0, "{text}");
}

// ---------------------------------------------------------------------------------------------
// lints, fmt

#[test]
fn lints_lists_every_code_with_its_doc() {
    let (code, text) = fcmsim(root(), &["lints"]);
    assert_eq!(code, 0, "{text}");
    for lint in fcmsim::check::lint_docs() {
        assert!(
            text.contains(&format!("## {} ({})", lint.code, lint.severity)),
            "{}",
            lint.code
        );
        // The doc's own sections are nested one level below the lint's heading.
        let nested = lint.doc.trim().replace("\n## ", "\n### ");
        let nested = nested
            .strip_prefix("## ")
            .map_or(nested.clone(), |r| format!("### {r}"));
        assert!(text.contains(&nested), "doc of {}", lint.code);
    }
    insta::assert_snapshot!("lints", text);

    let out = fcmsim_output(root(), &["lints", "--format", "json"]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    let codes: Vec<String> = stdout
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            assert!(!v["doc"].as_str().unwrap().is_empty(), "{l}");
            v["code"].as_str().unwrap().to_string()
        })
        .collect();
    let expected: Vec<String> = fcmsim::check::lint_docs()
        .iter()
        .map(|l| l.code.to_string())
        .collect();
    assert_eq!(codes, expected);
}

#[test]
fn fmt_check_fails_then_fmt_fixes() {
    let dir = scratch("fmt");
    let messy = std::fs::read_to_string(root().join("tests/fixtures/cli/messy.fcm")).unwrap();
    std::fs::write(dir.join("messy.fcm"), &messy).unwrap();

    let (code, check) = fcmsim(&dir, &["fmt", "--check", "messy.fcm"]);
    assert_eq!(code, 1, "{check}");
    assert_eq!(
        std::fs::read_to_string(dir.join("messy.fcm")).unwrap(),
        messy,
        "--check must not write"
    );
    let (code, fixed) = fcmsim(&dir, &["fmt", "messy.fcm"]);
    assert_eq!(code, 0, "{fixed}");
    let formatted = std::fs::read_to_string(dir.join("messy.fcm")).unwrap();
    assert_ne!(formatted, messy);
    let (code, again) = fcmsim(&dir, &["fmt", "--check", "messy.fcm"]);
    assert_eq!(code, 0, "formatting is idempotent: {again}");
    // The formatted file still checks clean.
    let (code, checked) = fcmsim(&dir, &["check", "messy.fcm"]);
    assert_eq!(code, 0, "{checked}");

    insta::assert_snapshot!("fmt_check", check);
    insta::assert_snapshot!("fmt_fix", fixed);
    insta::assert_snapshot!("fmt_formatted", formatted);
}

#[test]
fn fmt_reports_a_syntax_error() {
    let dir = scratch("fmt-broken");
    let broken = "graph g {\n    a -> : 0.5\n}\n";
    std::fs::write(dir.join("broken.fcm"), broken).unwrap();
    let (code, text) = fcmsim(&dir, &["fmt", "broken.fcm"]);
    assert_eq!(code, 1, "{text}");
    assert_eq!(
        std::fs::read_to_string(dir.join("broken.fcm")).unwrap(),
        broken
    );
    insta::assert_snapshot!("fmt_syntax_error", text);
}

#[test]
fn check_skips_run_outputs() {
    // `fcmsim run` writes to out/NAME by default; its experiment.ron copy names sources
    // relative to the experiments folder, so checking `.` must not pick it up.
    let dir = scratch("check-out");
    std::fs::create_dir_all(dir.join("out/demo")).unwrap();
    std::fs::write(
        dir.join("out/demo/experiment.ron"),
        "Experiment(name: \"demo\")\n",
    )
    .unwrap();
    let good =
        std::fs::read_to_string(root().join("tests/fixtures/cli/warn/warning-only.fcm")).unwrap();
    std::fs::write(dir.join("good.fcm"), good).unwrap();
    let (code, text) = fcmsim(&dir, &["check", "."]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("checked 1 file: 0 errors, 1 warning"),
        "{text}"
    );
}

#[test]
fn shipped_sources_are_formatted() {
    let (code, text) = fcmsim(root(), &["fmt", "--check", "graphs", "worlds"]);
    assert_eq!(code, 0, "{text}");
}

// ---------------------------------------------------------------------------------------------
// plan, graph

#[test]
fn plan_of_semantic_search() {
    let args = [
        "plan",
        "graphs/semantic_search.fcm",
        "--graph",
        "semantic_search",
    ];
    let (code, text) = fcmsim(root(), &args);
    assert_eq!(code, 0, "{text}");
    insta::assert_snapshot!("plan_semantic_search", text);
}

#[test]
fn graph_of_semantic_search_is_dot() {
    let args = [
        "graph",
        "graphs/semantic_search.fcm",
        "--graph",
        "semantic_search",
    ];
    let (code, text) = fcmsim(root(), &args);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("digraph \"semantic_search\" {"), "{text}");
    insta::assert_snapshot!("graph_semantic_search", text);
}

#[test]
fn plan_of_an_unknown_graph_fails() {
    let args = ["plan", "graphs/semantic_search.fcm", "--graph", "semantic"];
    let (code, text) = fcmsim(root(), &args);
    assert_ne!(code, 0, "{text}");
    insta::assert_snapshot!("plan_unknown_graph", text);
}

// ---------------------------------------------------------------------------------------------
// sim, render

const SIM: &[&str] = &[
    "sim",
    "graphs/semantic_search.fcm",
    "worlds/four_rooms.world",
    "--graph",
    "semantic_search",
    "--layout",
    "one_to_one",
    "--knowledge",
    "one_to_one",
    "--robots",
    "2",
    "--seed",
    "7",
    "--max-time",
    "40",
    "--set",
    "sim.proximity_noise=0.05",
];

#[test]
fn sim_table_with_a_fixed_seed() {
    let (code, text) = fcmsim(root(), SIM);
    // A trial that reaches its time cap is a result: exit 0 (this one is capped).
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("time cap reached"), "{text}");
    let (code2, again) = fcmsim(root(), SIM);
    assert_eq!((code, &text), (code2, &again), "sim is deterministic");
    insta::assert_snapshot!("sim_table", text);

    let mut json = SIM.to_vec();
    json.extend(["--format", "json"]);
    let out = fcmsim_output(root(), &json);
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("sim --format json prints JSON");
    assert_eq!(v["censored"], true, "{text}");
    assert_eq!(out.status.code(), Some(0));
    insta::assert_snapshot!("sim_json", serde_json::to_string_pretty(&v).unwrap());
}

#[test]
fn sim_trace_then_render_draws_paths() {
    let dir = scratch("trace");
    let trace = dir.join("trace.csv");
    let svg = dir.join("world.svg");
    let mut args = SIM.to_vec();
    let trace_arg = trace.display().to_string();
    args.extend(["--trace", &trace_arg, "--trace-belief"]);
    let out = fcmsim_output(root(), &args);
    assert!(
        out.status.code() == Some(0),
        "{}",
        describe(&out, Some(&dir))
    );
    let rows = std::fs::read_to_string(&trace).unwrap();
    let mut lines = rows.lines();
    let header = lines.next().unwrap();
    insta::assert_snapshot!("trace_header", header.replace(',', "\n"));
    let columns: Vec<&str> = header.split(',').collect();
    // Two robots, one row each per tick, at most 40 s at 10 ticks per second; names, not
    // indices, in the behaviour and room columns.
    let col = |name: &str| columns.iter().position(|c| *c == name).unwrap();
    let mut per_tick: std::collections::BTreeMap<u64, Vec<u32>> = Default::default();
    let behaviours = [
        "escape",
        "back_off",
        "detailed_search",
        "go_to_next_room",
        "",
    ];
    let rooms = ["R1", "R2", "R3", "R4", ""];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), columns.len(), "{l}");
        let tick: u64 = f[0].parse().unwrap();
        let robot: u32 = f[2].parse().unwrap();
        assert!(behaviours.contains(&f[col("behaviour")]), "{l}");
        assert!(rooms.contains(&f[col("room")]), "{l}");
        assert!(rooms.contains(&f[col("estimate")]), "{l}");
        assert!(["0", "1"].contains(&f[col("found")]), "{l}");
        let belief: f64 = (1..=4)
            .map(|k| f[col(&format!("belief.R{k}"))].parse::<f64>().unwrap())
            .sum();
        assert!((belief - 1.0).abs() < 1e-3, "the belief sums to 1: {l}");
        per_tick.entry(tick).or_default().push(robot);
    }
    let last = *per_tick.keys().next_back().unwrap();
    assert!((1..=400).contains(&last), "last tick {last}");
    assert_eq!(per_tick.len() as u64, last + 1, "every tick is traced");
    assert!(
        per_tick.values().all(|r| r == &[0, 1]),
        "both robots each tick"
    );
    // The side-car records what ran; the scene is the placed world.
    let side = std::fs::read_to_string(dir.join("trace.csv.json")).unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(&side).unwrap();
    let rooms: Vec<&str> = meta["scene"]["rooms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert_eq!(rooms, ["R1", "R2", "R3", "R4"]);
    assert_eq!(meta["scene"]["starts"].as_array().unwrap().len(), 2);
    assert_eq!(meta["fcmsim"], env!("CARGO_PKG_VERSION"));
    meta["fcmsim"] = "[version]".into();
    meta["scene"] = "[scene]".into();
    insta::assert_json_snapshot!("trace_sidecar", meta);

    let svg_arg = svg.display().to_string();
    let render = ["render", "--trace", &trace_arg, "-o", &svg_arg];
    let out = fcmsim_output(root(), &render);
    let text = describe(&out, Some(&dir));
    assert_eq!(out.status.code(), Some(0), "{text}");
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg"), "{drawing}");
    assert!(drawing.trim_end().ends_with("</svg>"));
    assert_eq!(drawing.matches("<path").count(), 2, "one path per robot");
    assert!(drawing.contains(">robot 1</text>"), "a legend");
    insta::assert_snapshot!("render_trace", text);

    // A page from the trace on disk: self-contained (no src= or href= to anything).
    let page = dir.join("trace.html");
    let page_arg = page.display().to_string();
    let out = fcmsim_output(root(), &["replay", &trace_arg, "-o", &page_arg]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, Some(&dir)));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("DecompressionStream") && html.contains("\"fcmsim-trace\""));
    assert!(
        !html.contains(" src=") && !html.contains("href="),
        "nothing fetched"
    );
}

#[test]
fn replay_and_render_refuse_what_is_not_a_trace() {
    let dir = scratch("not-a-trace");
    let csv = dir.join("trials.csv");
    std::fs::write(&csv, "condition,trial,seed,robot\nprior,0,1,0\n").unwrap();
    let csv_arg = csv.display().to_string();
    let out_arg = dir.join("x.svg").display().to_string();
    let (code, text) = fcmsim(root(), &["render", "--trace", &csv_arg, "-o", &out_arg]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("is not an fcmsim trace"), "{text}");
    assert!(!dir.join("x.svg").exists());
    let (code, text) = fcmsim(root(), &["replay", &csv_arg, "-o", &out_arg]);
    assert_eq!(code, 2, "{text}");
    // A side-car of something else is refused too.
    std::fs::write(dir.join("trials.csv.json"), "{\"seed\": 1}").unwrap();
    let (code, text) = fcmsim(root(), &["replay", &csv_arg, "-o", &out_arg]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("not an fcmsim trace side-car"), "{text}");
}

#[test]
fn render_without_trace_and_bad_usage() {
    let dir = scratch("render");
    let svg = dir.join("plain.svg");
    let svg_arg = svg.display().to_string();
    let out = fcmsim_output(
        root(),
        &["render", "worlds/four_rooms.world", "-o", &svg_arg],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, Some(&dir)));
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg"));
    assert_eq!(drawing.matches("<path").count(), 0);

    // No output file: clap's usage error, exit 2.
    let (code, text) = fcmsim(root(), &["render", "worlds/four_rooms.world"]);
    assert_eq!(code, 2, "{text}");
    let (code, text) = fcmsim(
        root(),
        &["sim", "graphs/semantic_search.fcm", "worlds/nope.world"],
    );
    assert_eq!(code, 2, "{text}");
    insta::assert_snapshot!("sim_missing_world", text);
}

#[test]
fn sim_argument_errors_name_the_argument_not_a_source_line() {
    let base = [
        "sim",
        "graphs/semantic_search.fcm",
        "worlds/four_rooms.world",
        "--graph",
        "semantic_search",
    ];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        fcmsim(root(), &args)
    };
    let (code, text) = run(&["--knowledge", "nope", "--robots", "3"]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("error[unknown-name]: no knowledge table named `nope`"),
        "{text}"
    );
    assert!(text.contains("help: known: `one_to_one`"), "{text}");
    // No source excerpt: nothing in the graph file is to blame.
    assert!(!text.contains("semantic_search.fcm:1:1"), "{text}");
    let (code, text) = run(&["--knowledge", "one_to_on"]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("did you mean `one_to_one`?"), "{text}");
    let (code, text) = run(&["--robots", "9000"]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("error[overcrowded]: 9000 robots do not fit"),
        "{text}"
    );
    assert!(!text.contains("╭─"), "{text}");
}

// ---------------------------------------------------------------------------------------------
// bench

#[test]
fn bench_measures_any_graph_and_world() {
    let out = fcmsim_output(
        root(),
        &[
            "bench",
            "--graph",
            "graphs/semantic_search.fcm",
            "--graph-name",
            "semantic_search",
            "--world",
            "worlds/four_rooms.world",
            "--knowledge",
            "one_to_one",
            "--set",
            "sim.proximity_noise=0.05",
            "--robots",
            "3",
            "--seconds",
            "5",
            "--format",
            "json",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, None));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["robots"], 3);
    assert_eq!(v["ticks"], 50);
    assert!(v["ns_per_robot_tick"].as_f64().unwrap() > 0.0);
    // The thread's CPU time of the same loop: positive, and never more than its wall time
    // (one thread; a little slack for the two clocks' reads).
    if cfg!(unix) {
        let (cpu, wall) = (v["cpu_s"].as_f64().unwrap(), v["wall_s"].as_f64().unwrap());
        assert!(
            cpu > 0.0 && cpu <= wall * 1.05 + 1e-4,
            "cpu {cpu} s, wall {wall} s"
        );
        assert!(v["cpu_ns_per_robot_tick"].as_f64().unwrap() > 0.0);
    }
    let workload = v["workload"].as_str().unwrap();
    assert!(
        workload.contains("semantic_search") && workload.contains("sim.proximity_noise=0.05"),
        "{workload}"
    );
}

#[test]
fn bench_learning_swarm_preset_runs_e4s_controller() {
    let out = fcmsim_output(
        root(),
        &[
            "bench",
            "--preset",
            "learning-swarm",
            "--robots",
            "2",
            "--seconds",
            "3",
            "--format",
            "json",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, None));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(v["workload"].as_str().unwrap().contains("learning_search"));
    assert_eq!(v["ticks"], 30);
}

#[test]
fn bench_diagnoses_bad_input_like_sim() {
    let (code, text) = fcmsim(
        root(),
        &[
            "bench",
            "--graph",
            "graphs/semantic_search.fcm",
            "--graph-name",
            "semantic_search",
            "--world",
            "worlds/four_rooms.world",
            "--knowledge",
            "one_to_oen",
        ],
    );
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("no knowledge table named `one_to_oen`"),
        "{text}"
    );
    let (code, text) = fcmsim(
        root(),
        &[
            "bench",
            "--graph",
            "graphs/semantic_search.fcm",
            "--graph-name",
            "semantic_search",
            "--world",
            "worlds/four_rooms.world",
            "--set",
            "sim.proximity_nosie=0.1",
        ],
    );
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("sim.proximity_noise"),
        "a did-you-mean: {text}"
    );
    let (code, text) = fcmsim(root(), &["bench", "--graph", "graphs/semantic_search.fcm"]);
    assert_eq!(code, 2, "--graph without --world is a usage error: {text}");
}
