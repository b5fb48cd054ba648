//! `fcmsim serve DIR`: a run folder in the browser. The index shows the run's report, its
//! plots, a plot of every trial and the sanity checks trial by trial; every dot and sanity
//! row links to `/replay?condition=C&trial=K`, answered with that trial's viewer page, re-run
//! from its seed on demand (as `fcmsim sim --from DIR` does; nothing is stored per trial).
//! Served on 127.0.0.1 only; a request whose `Host` is not that address is refused.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::cli::file_io;
use crate::cli::outcome::{CmdResult, Failure, OK};
use crate::cli::sim::{RunOutput, SimArgs};
use crate::cli::watch::{address, respond};
use crate::report::served;

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// A run folder written by `fcmsim run` (trials.csv, report.md, plots).
    dir: PathBuf,
    /// Port on 127.0.0.1 (default: any free port).
    #[arg(long, default_value_t = 0)]
    port: u16,
    /// The experiment file the run was made from (default: experiments/NAME.ron for the
    /// run's experiment NAME), needed to re-run its trials.
    #[arg(long)]
    experiment: Option<PathBuf>,
}

/// `%XX` and `+` decoded (a `%` not followed by two hex digits is kept).
fn decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (b[i], hex) {
            (b'+', _) => out.push(b' '),
            (b'%', Some(v)) => {
                out.push(v);
                i += 2;
            }
            (c, _) => out.push(c),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The value of `key` in the query of `url`.
fn query<'a>(url: &'a str, key: &str) -> Option<String> {
    let q: &'a str = url.split_once('?')?.1;
    q.split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| decode(v))
}

impl ServeArgs {
    fn plots(&self) -> Vec<String> {
        let mut list: Vec<String> = std::fs::read_dir(&self.dir)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.ends_with(".svg"))
                    .collect()
            })
            .unwrap_or_default();
        list.sort();
        list
    }

    fn index(&self) -> Result<String, Failure> {
        let csv = self.dir.join("trials.csv");
        let rows = served::trials(&file_io::read(&csv)?)
            .map_err(|e| Failure::usage(format!("{}: {e}", file_io::display(&csv))))?;
        let report = self.dir.join("report.md");
        let md = if report.is_file() {
            file_io::read(&report)?
        } else {
            format!(
                "No report.md in this folder: `fcmsim report {}` writes it.",
                file_io::display(&self.dir)
            )
        };
        Ok(served::index(
            &format!("fcmsim serve {}", file_io::display(&self.dir)),
            &md,
            &rows,
            &self.plots(),
        ))
    }

    /// The viewer page of one trial of the run, re-run now.
    fn replay(&self, condition: &str, trial: &str) -> Result<String, Failure> {
        let trial: u32 = trial.parse().map_err(|_| {
            Failure::usage(format!("trial `{trial}` is not a trial number (0, 1, ...)"))
        })?;
        let mut sim = SimArgs::replay_of(&self.dir, condition, trial, self.experiment.as_deref())?;
        sim.page_only = true;
        let mut out = RunOutput::default();
        sim.run_once(None, &mut out)?;
        out.page
            .ok_or_else(|| Failure::failed("the trial made no page"))
    }

    pub fn run(self) -> CmdResult {
        if !self.dir.join("trials.csv").is_file() {
            return Err(Failure::usage(format!(
                "{} is not a run folder: it has no trials.csv (`fcmsim run EXPERIMENT` writes one)",
                file_io::display(&self.dir)
            )));
        }
        // Fail now, not on the first request, when the folder cannot be read.
        self.index()?;
        let server = tiny_http::Server::http(("127.0.0.1", self.port)).map_err(|e| {
            Failure::usage(format!(
                "serve: cannot serve on 127.0.0.1:{}: {e}",
                self.port
            ))
        })?;
        let (url, port) = address(&server);
        eprintln!(
            "[serve] {} at {url} (Ctrl-C to stop)",
            file_io::display(&self.dir)
        );
        for request in server.incoming_requests() {
            let url = request.url().to_string();
            let path = url.split('?').next().unwrap_or("");
            let html = "text/html; charset=utf-8";
            let (status, body, kind) = match path {
                "/" | "/index.html" => match self.index() {
                    Ok(page) => (200, page, html),
                    Err(e) => (500, error_page(&e.message), html),
                },
                "/replay" => match (query(&url, "condition"), query(&url, "trial")) {
                    (Some(c), Some(t)) => {
                        eprintln!("[serve] replaying trial {t} of `{c}`");
                        match self.replay(&c, &t) {
                            Ok(page) => (200, page, html),
                            Err(e) => (500, error_page(&e.message), html),
                        }
                    }
                    _ => (
                        400,
                        error_page("a replay needs ?condition=NAME&trial=K"),
                        html,
                    ),
                },
                p if p.starts_with("/plot/") => {
                    let name = decode(&p["/plot/".len()..]);
                    // Only the folder's own plots, by name: no path reaches outside it.
                    if self.plots().contains(&name) {
                        match file_io::read(&self.dir.join(Path::new(&name))) {
                            Ok(svg) => (200, svg, "image/svg+xml"),
                            Err(e) => (500, error_page(&e.message), html),
                        }
                    } else {
                        (404, error_page("no such plot"), html)
                    }
                }
                _ => (404, error_page("not found"), html),
            };
            respond(request, port, status, body, kind);
        }
        Ok(OK)
    }
}

fn error_page(message: &str) -> String {
    format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>fcmsim serve: error</title></head><body><h1>fcmsim serve</h1><pre id=\"error\">{}</pre><p><a href=\"/\">back to the run</a></p></body></html>",
        served::escape(message)
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn queries_are_decoded() {
        let url = "/replay?condition=no%20sharing&trial=3&x=%zz";
        assert_eq!(
            super::query(url, "condition").as_deref(),
            Some("no sharing")
        );
        assert_eq!(super::query(url, "trial").as_deref(), Some("3"));
        assert_eq!(super::query(url, "x").as_deref(), Some("%zz"));
        assert_eq!(super::query(url, "y"), None);
        assert_eq!(super::decode("a+b%2"), "a b%2");
    }
}
