//! Loading the sources of a command: graphs with their imports, worlds, knowledge tables and
//! experiment files, each read from disk once and parsed once, with every diagnostic in one
//! source map.
//!
//! `check`, `plan`, `graph`, `sim`, `render`, `run`, `report`, `merge` and `bench` load
//! through here: nothing else in `cli` calls the checker or parses an experiment
//! (`tests/it/tidy.rs`; `fmt` parses each file it formats, which is formatting, not loading). An
//! experiment file is parsed first, as file 0 of its source map, and the checker loads the
//! sources it names into that same map ([`check::check_with`]), so its spans never need
//! re-parsing to point into the map the diagnostics are rendered from.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::check::{self, Checked};
use crate::cli::file_io;
use crate::cli::outcome::{Failure, Format};
use crate::diag::{Diagnostic, FileId, SourceMap, Span};
use crate::experiment::schema::{Anchors, Experiment, lower_experiment};
use crate::experiment::trial::{self, Prepared};
use crate::syntax::ast::ItemKind;

/// The checker's [`check::Loader`] for files on disk (relative to the current folder), which
/// reads each file once however many check sessions of one command ask for it (`fcmsim
/// check` checks the language files, then each experiment with the sources it names).
#[derive(Debug, Default)]
pub struct Reader {
    read: BTreeMap<PathBuf, String>,
}

impl check::Loader for Reader {
    fn read(&mut self, path: &Path) -> std::io::Result<String> {
        if let Some(text) = self.read.get(path) {
            return Ok(text.clone());
        }
        // Bytes that are not UTF-8, or a file over the size limit, are an `InvalidData` error
        // the checker reports as `not-utf8` or `limit-exceeded` in that file.
        let text = file_io::read_source(path)?;
        self.read.insert(path.to_path_buf(), text.clone());
        Ok(text)
    }
}

/// Sources built into the binary, by path.
struct Builtin<'a>(&'a [(&'a str, &'a str)]);

impl check::Loader for Builtin<'_> {
    fn read(&mut self, path: &Path) -> std::io::Result<String> {
        let name = file_io::display(path);
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| t.to_string())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, name))
    }
}

/// Checks `paths` (and their imports) through `reader` (a [`Reader`] of the disk, or the
/// language server's open buffers over it); prints nothing.
pub fn check(paths: &[PathBuf], reader: &mut dyn check::Loader) -> Checked {
    check::check(paths, reader)
}

/// Checks the sources built into the binary (`fcmsim bench`), `roots` among them.
pub fn builtin(sources: &[(&str, &str)], roots: &[PathBuf]) -> Checked {
    check::check(roots, &mut Builtin(sources))
}

/// Checks files given on the command line: each must exist; prints the diagnostics and
/// fails on errors.
pub fn checked_or_fail(paths: &[PathBuf]) -> Result<Checked, Failure> {
    for p in paths {
        if !p.is_file() {
            return Err(Failure::usage(format!("{}: no such file", p.display())));
        }
    }
    let checked = check(paths, &mut Reader::default());
    let counts = file_io::print_diagnostics(
        &checked.diagnostics,
        checked.sources(),
        Format::Human,
        false,
    );
    if counts.errors > 0 {
        return Err(Failure::failed(format!(
            "{} error(s) in the sources",
            counts.errors
        )));
    }
    Ok(checked)
}

/// Loads one file (and its imports), prints its diagnostics, and resolves the graph to show:
/// `graph`, or the only graph the file defines.
pub fn graph_or_fail(file: &Path, graph: Option<&str>) -> Result<check::GraphModel, Failure> {
    if !file.is_file() {
        return Err(Failure::usage(format!("{}: no such file", file.display())));
    }
    let checked = check(&[file.to_path_buf()], &mut Reader::default());
    let counts = file_io::print_diagnostics(
        &checked.diagnostics,
        checked.sources(),
        Format::Human,
        false,
    );
    let name = choose(
        "graph",
        "--graph",
        graph.map(String::from),
        own_items(&checked, file, graph_name),
        file,
    )?;
    if counts.errors > 0 {
        return Err(Failure::failed(format!(
            "{} has errors",
            file_io::display(file)
        )));
    }
    checked.graph(&name, &Default::default()).map_err(|d| {
        file_io::print_diagnostics(&d, checked.sources(), Format::Human, false);
        Failure::failed(format!("graph `{name}` has errors"))
    })
}

/// Names of the items `pick` selects among those defined in the root file `path` (not in its
/// imports).
pub fn own_items(
    checked: &Checked,
    path: &Path,
    pick: impl Fn(&ItemKind) -> Option<String>,
) -> Vec<String> {
    let name = file_io::display(&check::session::normalise(path));
    let Some(file) = checked.sources().find(&name) else {
        return Vec::new();
    };
    checked
        .program
        .items(file)
        .iter()
        .filter_map(|i| pick(&i.kind))
        .collect()
}

/// The `what` (graph, world) to use: the one given (with the option `flag`), else the only
/// one `file` defines.
pub fn choose(
    what: &str,
    flag: &str,
    given: Option<String>,
    found: Vec<String>,
    file: &Path,
) -> Result<String, Failure> {
    if let Some(g) = given {
        return Ok(g);
    }
    match found.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(Failure::usage(format!(
            "{} defines no {what} (it may hold only other items, such as knowledge tables or \
             layouts): give a file that defines one, or name one that its imports define \
             with {flag}",
            file_io::display(file)
        ))),
        many => Err(Failure::usage(format!(
            "{} defines several {what}s ({}): choose one with {flag}",
            file_io::display(file),
            many.join(", ")
        ))),
    }
}

pub fn graph_name(k: &ItemKind) -> Option<String> {
    match k {
        ItemKind::Graph(g) => Some(g.name.name.clone()),
        _ => None,
    }
}

pub fn world_name(k: &ItemKind) -> Option<String> {
    match k {
        ItemKind::World(w) => Some(w.name.name.clone()),
        _ => None,
    }
}

/// An experiment file, read and parsed once, as file 0 of its source map.
#[derive(Debug, Clone)]
pub struct ExperimentFile {
    /// Where it is: its sources are relative to this file's folder.
    pub path: PathBuf,
    pub text: String,
    /// `None` when the file does not parse or validate; `diagnostics` say why.
    pub experiment: Option<Experiment>,
    /// When only override values are wrong: the experiment without them, which
    /// [`ExperimentFile::load`] still checks (sources, conditions) so that every mistake
    /// shows at once. Never run.
    draft: Option<Experiment>,
    /// Where each condition's settings are written, one per condition (errors they cause are
    /// reported there).
    pub anchors: Vec<Anchors>,
    pub diagnostics: Vec<Diagnostic>,
}

/// The id an experiment file has in its source map.
const EXPERIMENT_FILE: FileId = FileId(0);

impl ExperimentFile {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<ExperimentFile, Failure> {
        let text = file_io::read_source(path)
            .map_err(|e| Failure::usage(format!("cannot read {}: {e}", file_io::display(path))))?;
        Ok(ExperimentFile::parse(path, text))
    }

    /// Parses `text` as the experiment file at `path` (an editor's buffer of it).
    pub fn parse(path: &Path, text: String) -> ExperimentFile {
        let lowered = lower_experiment(EXPERIMENT_FILE, &text);
        ExperimentFile {
            path: path.to_path_buf(),
            text,
            experiment: lowered.experiment,
            draft: lowered.draft,
            anchors: lowered.anchors,
            diagnostics: lowered.diagnostics,
        }
    }

    /// The same parse, for the file at `path` with the same text (a run folder's copy of the
    /// experiment file found again where it was run from): only the name changes.
    pub fn at(self, path: &Path) -> ExperimentFile {
        ExperimentFile {
            path: path.to_path_buf(),
            ..self
        }
    }

    /// A source map holding only this file, as [`EXPERIMENT_FILE`].
    pub fn sources(&self) -> SourceMap {
        let mut map = SourceMap::new();
        let id = map.add(file_io::display(&self.path), self.text.as_str());
        debug_assert_eq!(id, EXPERIMENT_FILE);
        map
    }

    /// Checks the sources the experiment names (paths relative to the experiment file) into
    /// this file's source map and prepares every condition (graph compiled, world and
    /// knowledge resolved, overrides applied). Every problem becomes a diagnostic.
    pub fn load(self, reader: &mut dyn check::Loader) -> ExperimentLoad {
        let sources = self.sources();
        let ExperimentFile {
            path,
            text,
            experiment,
            draft,
            anchors,
            mut diagnostics,
        } = self;
        let valid = experiment.is_some();
        let Some(exp) = experiment.or(draft) else {
            return ExperimentLoad {
                sources,
                diagnostics,
                experiment: None,
                prepared: Vec::new(),
                text,
            };
        };
        let dir = path.parent().unwrap_or(Path::new(""));
        let roots: Vec<PathBuf> = exp
            .sources
            .iter()
            .map(|s| check::session::normalise(&dir.join(s)))
            .collect();
        // A source that does not exist is reported at its entry in `sources`, not as an empty
        // file of its own, so the message says which line of the experiment to fix.
        let missing: Vec<Diagnostic> = exp
            .sources
            .iter()
            .zip(&roots)
            .filter(|(_, root)| !root.is_file())
            .map(|(s, root)| {
                let needle = format!("\"{s}\"");
                let start = text.find(&needle).unwrap_or(0);
                let end = if start == 0 && !text.starts_with(&needle) {
                    text.find('\n').unwrap_or(text.len())
                } else {
                    start + needle.len()
                };
                Diagnostic::error(
                    "import-not-found",
                    Span::new(EXPERIMENT_FILE, start, end),
                    format!("source `{}` does not exist", file_io::display(root)),
                )
                .with_label("no such file")
                .with_help("source paths are relative to the experiment file")
            })
            .collect();
        if !missing.is_empty() {
            diagnostics.extend(missing);
            return ExperimentLoad {
                sources,
                diagnostics,
                experiment: None,
                prepared: Vec::new(),
                text,
            };
        }
        let checked = check::check_with(sources, &roots, reader);
        // The sources' diagnostics first, then the experiment file's own.
        let mut diags = checked.diagnostics.clone();
        diags.append(&mut diagnostics);
        diags.extend(crate::experiment::csvio::name_diagnostics(&exp));
        let mut prepared = Vec::new();
        if !checked.has_errors() {
            for (c, anchors) in exp.conditions.iter().zip(&anchors) {
                match trial::prepare_at(&checked, c, anchors) {
                    Ok(p) => prepared.push(p),
                    Err(e) => {
                        for mut d in e {
                            narrow(&mut d, &text, &exp, c.span);
                            // An error of `defaults` is reported once, for every condition.
                            trial::merge(&mut diags, d);
                        }
                    }
                }
            }
        }
        if !valid {
            // A draft: its conditions were checked for what else is wrong, never to be run.
            prepared.clear();
        }
        ExperimentLoad {
            sources: checked.program.sources,
            diagnostics: diags,
            experiment: valid.then_some(exp),
            prepared,
            text,
        }
    }
}

/// An experiment file loaded with the sources it names.
pub struct ExperimentLoad {
    /// The experiment file (file 0) and every source it loaded.
    pub sources: SourceMap,
    pub diagnostics: Vec<Diagnostic>,
    pub experiment: Option<Experiment>,
    /// One per condition, in order, when there are no errors.
    pub prepared: Vec<Prepared>,
    pub text: String,
}

/// Reads, parses and loads the experiment file `path` ([`ExperimentFile::load`]).
pub fn experiment(path: &Path, reader: &mut Reader) -> Result<ExperimentLoad, Failure> {
    Ok(ExperimentFile::read(path)?.load(reader))
}

/// Moves a diagnostic that `prepare` placed on a condition's name onto the value it is about:
/// the first name quoted in its message (`` `one_to_none` ``) that the file spells as a string,
/// preferably inside the condition's own entry, else before the conditions (in `defaults`).
fn narrow(d: &mut Diagnostic, text: &str, exp: &Experiment, at: Span) {
    if d.primary.span != at {
        return;
    }
    let start = at.start as usize;
    // The condition's entry ends where the next condition (in file order) is named.
    let end = exp
        .conditions
        .iter()
        .map(|c| c.span.start as usize)
        .filter(|&s| s > start)
        .min()
        .unwrap_or(text.len())
        .min(text.len());
    let first_condition = exp
        .conditions
        .iter()
        .map(|c| c.span.start as usize)
        .min()
        .unwrap_or(0)
        .min(text.len());
    let names: Vec<&str> = d.message.split('`').skip(1).step_by(2).collect();
    let find = |lo: usize, hi: usize| {
        names.iter().find_map(|n| {
            let needle = format!("\"{n}\"");
            text.get(lo..hi)?
                .find(&needle)
                .map(|i| (lo + i, lo + i + needle.len()))
        })
    };
    if let Some((s, e)) = find(start, end).or_else(|| find(0, first_condition)) {
        d.primary.span = Span::new(at.file, s, e);
        if d.primary.message.is_empty() {
            d.primary.message = format!(
                "in condition `{}`",
                text[start..at.end as usize].trim_matches('"')
            );
        }
    }
}
