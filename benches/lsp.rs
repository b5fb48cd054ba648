//! The language server's latency and memory (issue 24's goals), in process over
//! `lsp_server::Connection::memory()`, the server exactly as `fcmsim lsp` runs it:
//!
//! - change -> diagnostics published, p95 under 50 ms on each of `graphs/*.fcm` (with their
//!   imports), and under 200 ms on a generated 5,000-line graph. Each sample is one
//!   `didChange` (the whole text, one weight edited) to the `publishDiagnostics` of that
//!   version: the server's debounce (`cli::lsp::DEBOUNCE`) is part of every figure.
//! - memory: every file of `graphs/`, `worlds/` and `experiments/` open, checked and
//!   published, the process's resident set (`VmRSS`, and its peak `VmHWM`) under 100 MB.
//!
//! Run with `cargo bench --bench lsp` (prints a table; no assertion: a benchmark, not a
//! timed test).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lsp_server::{Connection, Message, Notification, Request, RequestId};
use serde_json::{Value, json};

const SAMPLES: usize = 60;

struct Client {
    conn: Connection,
    server: Option<std::thread::JoinHandle<Result<(), String>>>,
}

fn uri(p: &Path) -> String {
    format!("file://{}", p.display())
}

impl Client {
    fn start(root: &Path) -> Client {
        let (server, conn) = Connection::memory();
        let handle = std::thread::spawn(move || fcmsim::cli::lsp::serve(&server));
        let c = Client {
            conn,
            server: Some(handle),
        };
        c.send(Request::new(
            RequestId::from(1),
            "initialize".to_string(),
            json!({"processId": null, "rootUri": uri(root), "capabilities": {}}),
        ));
        c.until(|m| matches!(m, Message::Response(_)));
        c.notify("initialized", json!({}));
        c
    }
    fn send(&self, m: impl Into<Message>) {
        self.conn.sender.send(m.into()).expect("server alive");
    }
    fn notify(&self, method: &str, params: Value) {
        self.send(Notification::new(method.to_string(), params));
    }
    fn until(&self, pred: impl Fn(&Message) -> bool) -> Message {
        loop {
            let m = self
                .conn
                .receiver
                .recv_timeout(Duration::from_secs(60))
                .expect("the server answers");
            if pred(&m) {
                return m;
            }
        }
    }
    /// Waits for the diagnostics of `path` at `version`.
    fn published(&self, path: &Path, version: i32) -> Value {
        let u = uri(path);
        match self.until(|m| {
            matches!(m, Message::Notification(n) if n.method == "textDocument/publishDiagnostics"
                && n.params["uri"] == u.as_str() && n.params["version"] == version)
        }) {
            Message::Notification(n) => n.params,
            _ => unreachable!(),
        }
    }
    fn open(&self, path: &Path, text: &str) {
        self.notify(
            "textDocument/didOpen",
            json!({"textDocument": {"uri": uri(path), "languageId": "fcm", "version": 0, "text": text}}),
        );
    }
    fn stop(mut self) {
        self.send(Request::new(
            RequestId::from(2),
            "shutdown".to_string(),
            Value::Null,
        ));
        self.until(|m| matches!(m, Message::Response(_)));
        self.notify("exit", Value::Null);
        let _ = self.server.take().map(|h| h.join());
    }
}

/// Milliseconds from each change of `path` to its diagnostics, sorted.
fn latencies(c: &Client, path: &Path, text: &str) -> Vec<f64> {
    c.open(path, text);
    let first = c.published(path, 0);
    let errors = first["diagnostics"]
        .as_array()
        .map_or(0, |d| d.iter().filter(|d| d["severity"] == 1).count());
    assert_eq!(errors, 0, "{} should check clean: {first}", path.display());
    let mut out = Vec::new();
    for v in 1..=SAMPLES as i32 {
        // A new comment line at the end: a real recheck every time, the same diagnostics.
        let edited = format!("{text}\n# edit {v}\n");
        let start = Instant::now();
        c.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": uri(path), "version": v}, "contentChanges": [{"text": edited}]}),
        );
        c.published(path, v);
        out.push(start.elapsed().as_secs_f64() * 1e3);
    }
    out.sort_by(|a, b| a.total_cmp(b));
    out
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// A graph of 5,000 lines: sensors, a chain of concepts with edges, two wheels.
fn generated() -> String {
    let mut s = String::from("graph big {\n");
    s.push_str("    sensor s0 = proximity(0)\n");
    s.push_str("    actuator left_wheel = wheel(left)\n");
    s.push_str("    actuator right_wheel = wheel(right)\n");
    let n = 2497;
    for i in 0..n {
        s.push_str(&format!("    concept c{i}\n"));
    }
    s.push_str("    s0 -> c0 : 0.5\n");
    for i in 1..n {
        s.push_str(&format!("    c{} -> c{i} : 0.5\n", i - 1));
    }
    s.push_str(&format!("    c{} -> left_wheel : 0.1 m/s\n", n - 1));
    s.push_str("}\n");
    s
}

fn rss() -> (String, String) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .map(|l| l[name.len()..].trim().to_string())
            .unwrap_or_else(|| "?".to_string())
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    println!(
        "change -> diagnostics published ({SAMPLES} changes each, ms; debounce {:?} included)",
        fcmsim::cli::lsp::DEBOUNCE
    );
    println!(
        "{:<36} {:>8} {:>8} {:>8} {:>8}",
        "file", "lines", "p50", "p95", "max"
    );
    let c = Client::start(&root);
    let mut graphs: Vec<PathBuf> = std::fs::read_dir(root.join("graphs"))
        .expect("graphs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "fcm"))
        .collect();
    graphs.sort();
    for g in &graphs {
        let text = std::fs::read_to_string(g).expect("shipped graph");
        let l = latencies(&c, g, &text);
        println!(
            "{:<36} {:>8} {:>8.1} {:>8.1} {:>8.1}",
            g.strip_prefix(&root).unwrap_or(g).display(),
            text.lines().count(),
            pct(&l, 0.5),
            pct(&l, 0.95),
            pct(&l, 1.0)
        );
    }
    let big = generated();
    let big_path =
        std::env::temp_dir().join(format!("fcmsim-bench-{}/big.fcm", std::process::id()));
    let l = latencies(&c, &big_path, &big);
    println!(
        "{:<36} {:>8} {:>8.1} {:>8.1} {:>8.1}",
        "generated big.fcm",
        big.lines().count(),
        pct(&l, 0.5),
        pct(&l, 0.95),
        pct(&l, 1.0)
    );
    c.stop();

    // Memory: a fresh server holding every shipped file.
    let (before, _) = rss();
    let c = Client::start(&root);
    let mut opened = 0;
    for dir in ["graphs", "worlds", "experiments"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .expect("shipped folder")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.is_file())
            .filter(|p| {
                p.extension()
                    .is_some_and(|e| e == "fcm" || e == "world" || e == "ron")
            })
            .collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).expect("shipped file");
            c.open(&f, &text);
            c.published(&f, 0);
            opened += 1;
        }
    }
    let (now, peak) = rss();
    println!(
        "memory: {opened} files open and checked: VmRSS {now} (peak {peak}; before the server {before})"
    );
    c.stop();
}
