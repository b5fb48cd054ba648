//! Language commands: `check`, `fmt`, `lints`, `plan`, `graph`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::check;
use crate::cli::file_io::{self, Kind};
use crate::cli::load;
use crate::cli::outcome::{CmdResult, FAILED, Failure, Format, OK};
use crate::diag::{Diagnostic, SourceMap};

/// What `--deny` can promote to errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Deny {
    Warnings,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Files or folders to check (default: graphs, worlds and experiments of this folder).
    paths: Vec<PathBuf>,
    /// Output format: human (on stderr) or json (one object per line on stdout).
    #[arg(long, value_enum, default_value_t)]
    format: Format,
    /// Treat warnings as errors.
    #[arg(long, value_enum)]
    deny: Vec<Deny>,
}

/// The default paths of `check` and `fmt`: whichever of graphs, worlds, experiments exist.
fn default_paths() -> Vec<PathBuf> {
    ["graphs", "worlds", "experiments"]
        .iter()
        .map(PathBuf::from)
        .filter(|p| p.is_dir())
        .collect()
}

/// Diagnostics with the source map they point into.
pub struct Report {
    pub sources: SourceMap,
    pub diagnostics: Vec<Diagnostic>,
}

/// Checks language files, then each experiment file with the sources it names. Diagnostics of
/// a source file reported once are not repeated for the experiments that use it.
pub fn check_all(paths: &[PathBuf]) -> Result<Vec<Report>, Failure> {
    let all = file_io::collect(paths)?;
    let language: Vec<PathBuf> = all
        .iter()
        .filter(|p| file_io::kind_of(p) == Some(Kind::Language))
        .cloned()
        .collect();
    let experiments: Vec<PathBuf> = all
        .iter()
        .filter(|p| file_io::kind_of(p) == Some(Kind::Experiment))
        .cloned()
        .collect();
    let mut reports = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    let key = |d: &Diagnostic, s: &SourceMap| {
        (
            s.get(d.primary.span.file).name.clone(),
            d.primary.span.start,
            d.primary.span.end,
            d.code,
            d.message.clone(),
        )
    };
    // One reader for every session: a source that experiments share is read once.
    let mut reader = load::Reader::default();
    if !language.is_empty() {
        let checked = load::check(&language, &mut reader);
        for d in &checked.diagnostics {
            seen.insert(key(d, checked.sources()));
        }
        reports.push(Report {
            diagnostics: checked.diagnostics.clone(),
            sources: checked.program.sources,
        });
    }
    for path in experiments {
        let load = load::experiment(&path, &mut reader)?;
        let diagnostics = load
            .diagnostics
            .into_iter()
            .filter(|d| seen.insert(key(d, &load.sources)))
            .collect();
        reports.push(Report {
            sources: load.sources,
            diagnostics,
        });
    }
    Ok(reports)
}

impl CheckArgs {
    pub fn run(self) -> CmdResult {
        let paths = if self.paths.is_empty() {
            default_paths()
        } else {
            self.paths
        };
        if paths.is_empty() {
            return Err(Failure::usage(
                "nothing to check: give files or folders, or run where graphs/, worlds/ or experiments/ are",
            ));
        }
        let reports = check_all(&paths)?;
        let deny = self.deny.contains(&Deny::Warnings);
        let mut counts = file_io::Counts::default();
        let mut names = std::collections::BTreeSet::new();
        for r in &reports {
            let c = file_io::print_diagnostics(&r.diagnostics, &r.sources, self.format, deny);
            counts.errors += c.errors;
            counts.warnings += c.warnings;
            names.extend(r.sources.files().map(|(_, f)| f.name.clone()));
        }
        if self.format == Format::Human {
            let files = names.len();
            eprintln!(
                "checked {files} file{}: {} error{}, {} warning{}",
                if files == 1 { "" } else { "s" },
                counts.errors,
                if counts.errors == 1 { "" } else { "s" },
                counts.warnings,
                if counts.warnings == 1 { "" } else { "s" },
            );
        }
        Ok(if counts.errors > 0 { FAILED } else { OK })
    }
}

#[derive(Debug, Args)]
pub struct FmtArgs {
    /// Files or folders to format (default: graphs and worlds of this folder).
    paths: Vec<PathBuf>,
    /// Do not write; exit 1 if any file is not formatted.
    #[arg(long)]
    check: bool,
}

impl FmtArgs {
    pub fn run(self) -> CmdResult {
        let paths = if self.paths.is_empty() {
            default_paths()
        } else {
            self.paths
        };
        let all = file_io::collect(&paths)?;
        let mut sources = SourceMap::new();
        let mut unformatted = Vec::new();
        let mut broken = 0;
        for path in all
            .iter()
            .filter(|p| file_io::kind_of(p) == Some(Kind::Language))
        {
            let text = file_io::read_source(path).map_err(|e| {
                Failure::usage(format!("cannot read {}: {e}", file_io::display(path)))
            })?;
            let file = sources.add(file_io::display(path), text.as_str());
            match crate::syntax::parse(file, &text) {
                Err(d) => {
                    broken += 1;
                    file_io::print_diagnostics(&[d], &sources, Format::Human, false);
                }
                Ok(ast) => {
                    let formatted = crate::syntax::format(&ast, &text);
                    if formatted != text {
                        if self.check {
                            unformatted.push(file_io::display(path));
                        } else {
                            file_io::write(path, &formatted)?;
                            eprintln!("formatted {}", file_io::display(path));
                        }
                    }
                }
            }
        }
        for f in &unformatted {
            eprintln!("not formatted: {f}");
        }
        if broken > 0 {
            return Ok(FAILED);
        }
        Ok(if unformatted.is_empty() { OK } else { FAILED })
    }
}

#[derive(Debug, Args)]
pub struct LintsArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

impl LintsArgs {
    pub fn run(self) -> CmdResult {
        let docs = check::lint_docs();
        match self.format {
            Format::Json => {
                for l in docs {
                    println!(
                        "{}",
                        serde_json::json!({"code": l.code, "severity": l.severity.to_string(), "doc": l.doc.trim()})
                    );
                }
            }
            Format::Human => {
                for l in docs {
                    // The docs' own sections (`## What it does`, ...) sit one level below the lint.
                    let doc: Vec<String> = l
                        .doc
                        .trim()
                        .lines()
                        .map(|line| {
                            if line.starts_with("## ") {
                                format!("#{line}")
                            } else {
                                line.to_string()
                            }
                        })
                        .collect();
                    println!("## {} ({})\n\n{}\n", l.code, l.severity, doc.join("\n"));
                }
            }
        }
        Ok(OK)
    }
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The .fcm file.
    file: PathBuf,
    /// The graph to show, when the file has several.
    #[arg(long)]
    graph: Option<String>,
}

impl PlanArgs {
    pub fn run(self) -> CmdResult {
        let model = load::graph_or_fail(&self.file, self.graph.as_deref())?;
        let plan = crate::compile::compile(&model).map_err(|e| {
            Failure::failed(format!("graph `{}` does not compile: {e}", model.name))
        })?;
        print!("{}", crate::compile::display::render_plan(&plan));
        Ok(OK)
    }
}

#[derive(Debug, Args)]
pub struct GraphArgs {
    /// The .fcm file.
    file: PathBuf,
    /// The graph to draw, when the file has several.
    #[arg(long)]
    graph: Option<String>,
}

impl GraphArgs {
    pub fn run(self) -> CmdResult {
        let model = load::graph_or_fail(&self.file, self.graph.as_deref())?;
        print!("{}", crate::compile::dot::to_dot(&model));
        Ok(OK)
    }
}
