//! `fcmsim sim --watch`: re-check and re-run on every save, and (with `--html`) serve the
//! page on localhost, where it reloads itself after each run.
//!
//! Saves are seen by polling modification times and sizes every [`POLL`]: no platform
//! notification API, so it behaves the same everywhere (and on network file systems), and a
//! few `stat` calls per poll cost nothing next to a trial. The page server is `tiny_http`
//! on 127.0.0.1; it serves the page at `/` and the run's number at `/version`, which the page
//! polls (see `assets/viewer.html`): a new number makes it reload.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

use crate::cli::base::{CmdResult, Failure};
use crate::cli::sim::{RunOutput, SimArgs};

/// How often the watched files are looked at.
const POLL: Duration = Duration::from_millis(250);

/// What the server hands out: the run's number and its page.
type Served = Arc<Mutex<(u64, String)>>;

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
    let url = match server.server_addr() {
        tiny_http::ListenAddr::IP(a) => format!("http://{a}/"),
        #[allow(unreachable_patterns)]
        _ => "http://127.0.0.1/".into(),
    };
    std::thread::spawn(move || {
        for request in server.incoming_requests() {
            let (version, page) = {
                let s = served.lock().unwrap_or_else(|e| e.into_inner());
                (s.0, s.1.clone())
            };
            let (body, kind) = match request.url() {
                "/version" => (version.to_string(), "text/plain"),
                _ => (page, "text/html; charset=utf-8"),
            };
            let header =
                tiny_http::Header::from_bytes("Content-Type", kind).expect("a valid static header");
            let no_cache = tiny_http::Header::from_bytes("Cache-Control", "no-store")
                .expect("a valid static header");
            let response = tiny_http::Response::from_string(body)
                .with_header(header)
                .with_header(no_cache);
            // A browser that went away mid-response is not our concern.
            let _ = request.respond(response);
        }
    });
    Ok(url)
}

/// Runs `args` now and after every change to the files it read, until interrupted.
pub fn watch(args: &SimArgs) -> CmdResult {
    let served: Served = Arc::new(Mutex::new((0, String::new())));
    let url = if args.html.is_some() {
        Some(serve(args.port, served.clone())?)
    } else {
        None
    };
    let mut version: u64 = 0;
    // Files seen in any run: a run stopped by an error in an import still watches it.
    let mut watched: Vec<PathBuf> = Vec::new();
    loop {
        version += 1;
        let mut out = RunOutput::default();
        if let Some(u) = &url {
            eprintln!("[watch] run {version}; page at {u} (reloads itself)");
        } else {
            eprintln!("[watch] run {version}");
        }
        match args.run_once(url.as_ref().map(|_| version), &mut out) {
            Ok(_) => {}
            Err(f) => eprintln!("error: {}", f.message),
        }
        if let Some(page) = out.page.take() {
            *served.lock().unwrap_or_else(|e| e.into_inner()) = (version, page);
        }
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
