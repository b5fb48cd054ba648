//! File access for the commands: collecting sources from paths, reading, atomic writes, and
//! printing diagnostics.

use std::fs;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use crate::cli::outcome::{Failure, Format};
use crate::diag::{self, Diagnostic, RenderOptions, Severity, SourceMap, Span};

/// The kind of a source file, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `.fcm` or `.world`: the fcmsim language.
    Language,
    /// `.ron`: an experiment.
    Experiment,
}

pub fn kind_of(path: &Path) -> Option<Kind> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("fcm") | Some("world") => Some(Kind::Language),
        Some("ron") => Some(Kind::Experiment),
        _ => None,
    }
}

/// Expands files and folders into source files (folders recursively, sorted, by extension).
/// A path that does not exist is a usage error. Inside a folder, symbolic links are not
/// followed (a link back up, `a/loop -> ..`, would collect the same files again and again):
/// each one skipped is said in a note on stderr, as is an entry that cannot be read. A link
/// named on the command line is followed, as asked.
pub fn collect(paths: &[PathBuf]) -> Result<Vec<PathBuf>, Failure> {
    let (out, skipped) = collect_quietly(paths)?;
    for s in skipped {
        eprintln!("note: {s}");
    }
    Ok(out)
}

/// [`collect`]'s files, and the sentences of what it skipped, without printing.
pub fn collect_quietly(paths: &[PathBuf]) -> Result<(Vec<PathBuf>, Vec<String>), Failure> {
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out, &mut skipped)?;
        } else if p.is_file() {
            out.push(p.clone());
        } else {
            return Err(Failure::usage(format!(
                "{}: no such file or folder",
                p.display()
            )));
        }
    }
    out.sort();
    out.dedup();
    Ok((out, skipped))
}

/// Whether a folder below the root is left out: run outputs and snapshots are not sources.
fn left_out(e: &walkdir::DirEntry) -> bool {
    let name = e.file_name().to_str().unwrap_or("");
    // NOTE: `out` is where `fcmsim run` writes by default; its `experiment.ron` copies name
    // sources relative to the experiment folder and would not resolve from there.
    e.depth() > 0
        && e.file_type().is_dir()
        && (name.starts_with('.') || name == "results" || name == "target" || name == "out")
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>, skipped: &mut Vec<String>) -> Result<(), Failure> {
    let entries = walkdir::WalkDir::new(dir)
        .follow_links(false)
        .sort_by_file_name()
        .into_iter()
        .filter_entry(|e| !left_out(e));
    for e in entries {
        let e = match e {
            Ok(e) => e,
            Err(e) if e.depth() == 0 => {
                return Err(Failure::usage(format!(
                    "cannot read folder {}: {e}",
                    dir.display()
                )));
            }
            Err(e) => {
                let at = e.path().map_or_else(|| dir.display().to_string(), display);
                skipped.push(format!("skipped {at}: cannot read it ({e})"));
                continue;
            }
        };
        if e.depth() > 0 && e.path_is_symlink() {
            let to = fs::read_link(e.path()).map_or("?".into(), |t| display(&t));
            skipped.push(format!(
                "skipped {}: a symbolic link (to {to}); links inside a folder are not followed, name it on the command line to check it",
                display(e.path())
            ));
            continue;
        }
        if e.file_type().is_file() && kind_of(e.path()).is_some() {
            out.push(e.into_path());
        }
    }
    Ok(())
}

pub use crate::cli::outcome::display;

pub fn read(path: &Path) -> Result<String, Failure> {
    let text = fs::read(path).and_then(|bytes| {
        String::from_utf8(bytes).map_err(|e| {
            let offset = e.utf8_error().valid_up_to();
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("not UTF-8 text (first bad byte at byte offset {offset})"),
            )
        })
    });
    text.map_err(|e| Failure::usage(format!("cannot read {}: {e}", display(path))))
}

/// Reads a language or experiment source: at most [`diag::MAX_SOURCE_BYTES`] (+ 1, to tell),
/// decoded by [`diag::decode_source`]; a file that is not UTF-8 or too large is an
/// `InvalidData` error carrying the [`diag::SourceError`], which `check` reports at its byte.
pub fn read_source(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    fs::File::open(path)?
        .take(diag::MAX_SOURCE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)?;
    diag::decode_source(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// Writes a file atomically (a uniquely named temporary file, flushed to disk, then renamed;
/// see [`crate::cli::safe_write`]), creating parent folders.
pub fn write(path: &Path, text: &str) -> Result<(), Failure> {
    crate::cli::safe_write::Disk::real()
        .write(path, text)
        .map_err(|e| Failure::usage(format!("cannot write {}: {e}", display(path))))
}

/// Whether stderr is a terminal (for colours and progress bars).
pub fn stderr_is_terminal() -> bool {
    std::io::stderr().is_terminal()
}

/// Counts of printed diagnostics.
#[derive(Debug, Default, Clone, Copy)]
pub struct Counts {
    pub errors: usize,
    pub warnings: usize,
}

/// Prints diagnostics (human on stderr, JSON lines on stdout); `deny_warnings` counts
/// warnings as errors (and prints them as errors).
/// Prints the diagnostics of setting up a trial from command-line arguments. Those that
/// point at `anchor` (the empty span setup uses when no source is to blame: an unknown
/// `--knowledge`, more robots than fit) are about the arguments, so they are printed as one
/// line and a help line without a source excerpt; the others as usual.
pub fn print_setup_diagnostics(diags: &[Diagnostic], sources: &SourceMap, anchor: Span) {
    let (about_args, in_sources): (Vec<Diagnostic>, Vec<Diagnostic>) = diags
        .iter()
        .cloned()
        .partition(|d| d.primary.span == anchor && d.secondary.is_empty());
    for d in &about_args {
        let level = match d.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        eprintln!("{level}[{}]: {}", d.code, d.message);
        if let Some(help) = &d.help {
            eprintln!("  help: {help}");
        }
    }
    print_diagnostics(&in_sources, sources, Format::Human, false);
}

pub fn print_diagnostics(
    diags: &[Diagnostic],
    sources: &SourceMap,
    format: Format,
    deny_warnings: bool,
) -> Counts {
    let mut counts = Counts::default();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let color = stderr_is_terminal() && std::env::var_os("NO_COLOR").is_none();
    let diags: Vec<Diagnostic> = diags
        .iter()
        .map(|d| {
            let mut d = d.clone();
            if deny_warnings && d.severity == Severity::Warning {
                d.severity = Severity::Error;
            }
            d
        })
        .collect();
    let (shown, hidden) = crate::diag::shown_per_file(&diags);
    for (d, shown) in diags.iter().zip(shown) {
        match d.severity {
            Severity::Error => counts.errors += 1,
            Severity::Warning => counts.warnings += 1,
        }
        match format {
            Format::Human if !shown => {}
            Format::Human => eprint!(
                "{}",
                diag::render(d, sources, RenderOptions { width: 100, color })
            ),
            Format::Json => {
                let _ = writeln!(out, "{}", diag::to_json(d, sources));
            }
        }
    }
    if format == Format::Human {
        for (file, errors, warnings) in hidden {
            eprintln!("{}", diag::more_line(sources, file, errors, warnings));
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_folder_walk_follows_no_link_and_says_what_it_skipped() {
        let dir = std::env::temp_dir().join(format!("fcmsim-walk-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(dir.join("a/deep")).unwrap();
        fs::create_dir_all(dir.join("out/run")).unwrap();
        fs::write(dir.join("a/g.fcm"), "").unwrap();
        fs::write(dir.join("a/deep/w.world"), "").unwrap();
        fs::write(dir.join("a/notes.txt"), "").unwrap();
        fs::write(dir.join("out/run/experiment.ron"), "").unwrap();
        std::os::unix::fs::symlink("..", dir.join("a/loop")).unwrap();
        std::os::unix::fs::symlink("g.fcm", dir.join("a/link.fcm")).unwrap();
        let (files, skipped) = collect_quietly(std::slice::from_ref(&dir)).unwrap();
        assert_eq!(
            files,
            [dir.join("a/deep/w.world"), dir.join("a/g.fcm")],
            "{skipped:?}"
        );
        assert_eq!(skipped.len(), 2, "{skipped:?}");
        assert!(
            skipped
                .iter()
                .any(|s| s.contains("a/loop: a symbolic link (to ..)"))
        );
        assert!(
            skipped
                .iter()
                .any(|s| s.contains("a/link.fcm: a symbolic link"))
        );
        // A link named on the command line is followed.
        let (named, _) = collect_quietly(&[dir.join("a/link.fcm")]).unwrap();
        assert_eq!(named, [dir.join("a/link.fcm")]);
        fs::remove_dir_all(&dir).unwrap();
    }
}
