//! `fcmsim sim --watch`: re-check and re-run on every save, and (with `--html`) serve the
//! page on localhost, where it reloads itself after each run.
//!
//! Saves are seen by polling modification times and sizes every [`POLL`]: no platform
//! notification API, so it behaves the same everywhere (and on network file systems), and a
//! few `stat` calls per poll cost nothing next to a trial. The page server is `tiny_http`
//! on 127.0.0.1; it serves the page at `/` and the run's number at `/version`, which the page
//! polls (see `assets/viewer.html`): a new number makes it reload.
//!
//! `/status` says the same as JSON with, when the last save failed to check or run, the error
//! and its diagnostics (the page shows them over the old run). Each page after the first also
//! carries the previous run (same seed), drawn beside the new one with the first tick where
//! they diverge marked. Requests whose `Host` is not the served address are refused (403), so
//! a page on another site cannot read the run through DNS rebinding.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

use crate::cli::outcome::{CmdResult, Failure};
use crate::cli::sim::{RunOutput, SimArgs};

/// How often the watched files are looked at.
const POLL: Duration = Duration::from_millis(250);

/// What the server hands out: the run's number, its page, and the last save's error.
#[derive(Debug, Default)]
struct State {
    version: u64,
    page: String,
    error: Option<String>,
}
type Served = Arc<Mutex<State>>;

/// Whether a request's `Host` header names the served address: `127.0.0.1:PORT` or
/// `localhost:PORT`, nothing else.
pub(super) fn host_ok(host: Option<&str>, port: u16) -> bool {
    host.is_some_and(|h| {
        let h = h.trim().to_ascii_lowercase();
        h == format!("127.0.0.1:{port}") || h == format!("localhost:{port}")
    })
}

pub(super) fn header(name: &str, value: &str) -> tiny_http::Header {
    tiny_http::Header::from_bytes(name, value).expect("a valid static header")
}

/// Answers `request` with `body` unless its Host is foreign.
pub(super) fn respond(
    request: tiny_http::Request,
    port: u16,
    status: u16,
    body: String,
    kind: &str,
) {
    let host = request
        .headers()
        .iter()
        .find(|h| h.field.equiv("Host"))
        .map(|h| h.value.as_str().to_string());
    let response = if host_ok(host.as_deref(), port) {
        tiny_http::Response::from_string(body).with_status_code(status)
    } else {
        tiny_http::Response::from_string(format!(
            "refused: Host {} is not this server's address (127.0.0.1:{port})",
            host.as_deref().unwrap_or("(none)")
        ))
        .with_status_code(403)
    };
    let response = response
        .with_header(header("Content-Type", kind))
        .with_header(header("Cache-Control", "no-store"));
    // A browser that went away mid-response is not our concern.
    let _ = request.respond(response);
}

/// The address a server listens on, and its port.
pub(super) fn address(server: &tiny_http::Server) -> (String, u16) {
    match server.server_addr() {
        tiny_http::ListenAddr::IP(a) => (format!("http://{a}/"), a.port()),
        #[allow(unreachable_patterns)]
        _ => ("http://127.0.0.1/".into(), 0),
    }
}

/// Modification time and length of each file (None: missing).
fn stamps(files: &[PathBuf]) -> Vec<Option<(SystemTime, u64)>> {
    files
        .iter()
        .map(|p| {
            let m = std::fs::metadata(p).ok()?;
            Some((m.modified().ok()?, m.len()))
        })
        .collect()
}

fn serve(port: u16, served: Served) -> Result<String, Failure> {
    let server = tiny_http::Server::http(("127.0.0.1", port))
        .map_err(|e| Failure::usage(format!("--watch: cannot serve on 127.0.0.1:{port}: {e}")))?;
    let (url, port) = address(&server);
    std::thread::spawn(move || {
        for request in server.incoming_requests() {
            let (body, kind) = {
                let s = served.lock().unwrap_or_else(|e| e.into_inner());
                match request.url() {
                    "/version" => (s.version.to_string(), "text/plain"),
                    "/status" => (
                        serde_json::json!({"version": s.version, "error": s.error}).to_string(),
                        "application/json",
                    ),
                    _ => (s.page.clone(), "text/html; charset=utf-8"),
                }
            };
            respond(request, port, 200, body, kind);
        }
    });
    Ok(url)
}

/// The error of a failed run with the sources' diagnostics, as plain text for the page.
fn error_text(message: &str, roots: &[PathBuf]) -> String {
    let mut text = format!("error: {message}\n");
    if roots.iter().all(|p| p.is_file()) && !roots.is_empty() {
        let checked = crate::cli::load::check(roots, &mut crate::cli::load::Reader::default());
        for d in &checked.diagnostics {
            let options = crate::diag::RenderOptions {
                width: 100,
                color: false,
            };
            text.push('\n');
            text.push_str(&crate::diag::render(d, checked.sources(), options));
        }
    }
    text
}

/// Runs `args` now and after every change to the files it read, until interrupted.
pub fn watch(args: &SimArgs) -> CmdResult {
    let served: Served = Arc::new(Mutex::new(State::default()));
    let url = if args.html.is_some() {
        Some(serve(args.port, served.clone())?)
    } else {
        None
    };
    let mut version: u64 = 0;
    // Files seen in any run: a run stopped by an error in an import still watches it.
    let mut watched: Vec<PathBuf> = Vec::new();
    // The last run that made a page: drawn beside the next one.
    let mut previous = None;
    loop {
        version += 1;
        let mut out = RunOutput {
            frames: previous.take(),
            ..Default::default()
        };
        if let Some(u) = &url {
            eprintln!("[watch] run {version}; page at {u} (reloads itself)");
        } else {
            eprintln!("[watch] run {version}");
        }
        let error = match args.run_once(url.as_ref().map(|_| version), &mut out) {
            Ok(_) => None,
            Err(f) => {
                eprintln!("error: {}", f.message);
                Some(f.message)
            }
        };
        {
            let mut s = served.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(page) = out.page.take() {
                (s.version, s.page, s.error) = (version, page, None);
            } else if url.is_some() {
                let roots = args.roots();
                s.error = Some(error_text(
                    error.as_deref().unwrap_or("the run made no page"),
                    &roots,
                ));
            }
        }
        // A failed run leaves the last good one to compare the next with.
        previous = out.frames.take();
        for p in out.watched {
            if !watched.contains(&p) {
                watched.push(p);
            }
        }
        // NOTE: the stamps are taken before the message goes out, so a save made as soon as
        // the message is read (a script, the watch test on a loaded machine) is a change.
        let before = stamps(&watched);
        eprintln!(
            "[watch] waiting for a change to {} file{} (Ctrl-C to stop)",
            watched.len(),
            if watched.len() == 1 { "" } else { "s" }
        );
        loop {
            std::thread::sleep(POLL);
            if stamps(&watched) != before {
                break;
            }
        }
        // Editors save in steps (truncate, write, rename): let the save settle.
        std::thread::sleep(POLL);
    }
}
