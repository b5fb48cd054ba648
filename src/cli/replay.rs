//! Traces and the viewer on disk: `replay` (a trace to a viewer page), `params` (the simulator
//! parameters), and the trace outputs of `sim` (CSV with its side-car, viewer page).

use std::io::BufWriter;
use std::path::{Path, PathBuf};

use clap::Args;

use crate::cli::file_io;
use crate::cli::outcome::{CmdResult, Failure, Format, OK};
use crate::experiment::trace::{TickRows, TraceMeta};
use crate::report::trace_csv::{self, TraceWriter};
use crate::report::viewer::{self, Frames};

/// Where one recorded trial goes: a CSV trace, a viewer page, or both.
pub(super) struct Outputs {
    csv: Option<(PathBuf, TraceWriter<BufWriter<std::fs::File>>)>,
    pub frames: Option<Frames>,
}

impl Outputs {
    /// Opens the outputs for `meta` (the CSV file is created now, its side-car at the end).
    pub fn open(meta: &TraceMeta, csv: Option<&Path>, html: bool) -> Result<Outputs, Failure> {
        let csv = match csv {
            None => None,
            Some(path) => {
                let file = std::fs::File::create(path).map_err(|e| {
                    Failure::usage(format!("cannot create {}: {e}", file_io::display(path)))
                })?;
                Some((
                    path.to_path_buf(),
                    TraceWriter::new(BufWriter::new(file), meta),
                ))
            }
        };
        Ok(Outputs {
            csv,
            frames: html.then(|| Frames::new(meta)),
        })
    }

    pub fn push(&mut self, t: &TickRows) {
        if let Some((_, w)) = &mut self.csv {
            w.write(t);
        }
        if let Some(f) = &mut self.frames {
            f.push(t);
        }
    }

    /// Finishes the CSV and writes its side-car; `meta` has the outcome filled in.
    pub fn finish(&mut self, meta: &TraceMeta) -> Result<(), Failure> {
        if let Some((path, w)) = self.csv.take() {
            w.finish().map_err(|e| {
                Failure::usage(format!("cannot write {}: {e}", file_io::display(&path)))
            })?;
            write_sidecar(&path, meta)?;
        }
        if let Some(f) = &mut self.frames {
            f.finish();
        }
        Ok(())
    }
}

fn write_sidecar(path: &Path, meta: &TraceMeta) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(meta).map_err(|e| Failure::failed(e.to_string()))?;
    file_io::write(&trace_csv::sidecar(path), &(text + "\n"))
}

/// Reads the side-car of trace `path`; a file without one is not a trace.
pub(super) fn read_meta(path: &Path) -> Result<TraceMeta, Failure> {
    if !path.is_file() {
        return Err(Failure::usage(format!(
            "{}: no such file",
            file_io::display(path)
        )));
    }
    let side = trace_csv::sidecar(path);
    if !side.is_file() {
        return Err(Failure::usage(format!(
            "{} is not an fcmsim trace: it has no side-car {} (traces are written by `fcmsim sim --trace FILE`, which writes both)",
            file_io::display(path),
            file_io::display(&side)
        )));
    }
    let meta = trace_csv::parse_meta(&file_io::read(&side)?).map_err(|e| {
        Failure::usage(format!(
            "{} is not an fcmsim trace: {}: {e}",
            file_io::display(path),
            file_io::display(&side)
        ))
    })?;
    if let Some((what, name)) = odd_name(&meta) {
        return Err(Failure::usage(format!(
            "{} is not a trace fcmsim wrote: {} names {what} {name:?}, which is not a name the language allows (letters, digits and `_`, dotted paths)",
            file_io::display(path),
            file_io::display(&side)
        )));
    }
    Ok(meta)
}

/// Whether `s` is a name fcmsim writes: an identifier or a dotted path of them (`room.state`),
/// or `1`, the bias concept.
fn is_name(s: &str) -> bool {
    s == "1"
        || (!s.is_empty()
            && s.split('.').all(|part| {
                let mut c = part.chars();
                c.next()
                    .is_some_and(|first| first.is_ascii_alphabetic() || first == '_')
                    && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
            }))
}

/// Whether `s` is a behaviour's label as the checker writes it: a name, or for an unnamed
/// entry of a `select` names joined by ` + `, in parentheses, or `select`
/// (`check::resolve::behaviour::label`); every word is a [`is_name`], and nothing but words,
/// spaces, `+` and parentheses is in it.
fn is_behaviour_label(s: &str) -> bool {
    let sep = |c: char| c == ' ' || c == '+' || c == '(' || c == ')';
    !s.is_empty()
        && s.chars()
            .all(|c| sep(c) || c.is_ascii_alphanumeric() || c == '_' || c == '.')
        && s.split(sep).any(|w| !w.is_empty())
        && s.split(sep).filter(|w| !w.is_empty()).all(is_name)
}

/// The first name in `meta` that is not [`is_name`] (a behaviour: [`is_behaviour_label`]): a side-car edited by hand (or crafted
/// to put markup into the page) is refused rather than shown.
fn odd_name(meta: &TraceMeta) -> Option<(&'static str, &str)> {
    if let Some(b) = meta.behaviours.iter().find(|b| !is_behaviour_label(b)) {
        return Some(("a behaviour", b));
    }
    let lists: [(&'static str, Vec<&str>); 5] = [
        ("a state", meta.states.iter().map(String::as_str).collect()),
        (
            "a concept",
            meta.concepts.iter().map(String::as_str).collect(),
        ),
        (
            "an observation",
            meta.observations.iter().map(String::as_str).collect(),
        ),
        (
            "a room",
            meta.scene.rooms.iter().map(|r| r.name.as_str()).collect(),
        ),
        (
            "an object class",
            meta.scene.blobs.iter().map(|b| b.name.as_str()).collect(),
        ),
    ];
    lists
        .into_iter()
        .find_map(|(what, names)| names.into_iter().find(|n| !is_name(n)).map(|n| (what, n)))
}

/// Reads trace `path` (with its side-car), handing each tick to `sink`.
pub(super) fn read_trace(
    path: &Path,
    sink: &mut dyn FnMut(&TickRows),
) -> Result<TraceMeta, Failure> {
    let meta = read_meta(path)?;
    let file = std::fs::File::open(path)
        .map_err(|e| Failure::usage(format!("cannot read {}: {e}", file_io::display(path))))?;
    trace_csv::read(std::io::BufReader::new(file), &meta, sink).map_err(|e| {
        Failure::usage(format!(
            "{}: {e}; not a trace this version of fcmsim wrote",
            file_io::display(path)
        ))
    })?;
    Ok(meta)
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A trace written by `fcmsim sim --trace FILE` (its side-car FILE.json must be beside it).
    trace: PathBuf,
    /// The HTML page to write.
    #[arg(short, long)]
    output: PathBuf,
}

impl ReplayArgs {
    pub fn run(self) -> CmdResult {
        let meta = read_meta(&self.trace)?;
        let mut frames = Frames::new(&meta);
        read_trace(&self.trace, &mut |t| frames.push(t))?;
        frames.finish();
        let page = viewer::html(&meta, Some(&frames), None);
        file_io::write(&self.output, &page)?;
        eprintln!(
            "wrote {} ({} frames of {} robots, {} KiB)",
            file_io::display(&self.output),
            frames.len(),
            meta.robots,
            page.len() / 1024
        );
        Ok(OK)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_are_identifiers_or_dotted_paths() {
        for ok in ["R1", "room.state", "1", "_x", "ps0", "a.b.c"] {
            assert!(super::is_name(ok), "{ok}");
        }
        for bad in [
            "",
            "R1\" onmouseover=\"alert(1)",
            "<b>",
            "a..b",
            ".a",
            "2x",
            "a b",
            "a-b",
        ] {
            assert!(!super::is_name(bad), "{bad}");
        }
    }

    #[test]
    fn behaviour_labels_are_names_or_unnamed_select_entries() {
        for ok in [
            "walk",
            "walk + avoid",
            "(walk + avoid) + turn",
            "select",
            "a.b + c",
        ] {
            assert!(super::is_behaviour_label(ok), "{ok}");
        }
        for bad in [
            "",
            " + ",
            "()",
            "walk + <b>",
            "a\" onload=\"x",
            "walk - avoid",
            "2x + a",
        ] {
            assert!(!super::is_behaviour_label(bad), "{bad}");
        }
    }
}

#[derive(Debug, Args)]
pub struct ParamsArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

impl ParamsArgs {
    pub fn run(self) -> CmdResult {
        use crate::sim::params::{PARAMS, all_params};
        let values = all_params(&crate::sim::SimParams::default());
        match self.format {
            Format::Json => {
                let list: Vec<_> = PARAMS
                    .iter()
                    .zip(&values)
                    .map(|(p, (_, v))| {
                        serde_json::json!({"name": p.name, "unit": p.unit, "default": v,
                            "range": p.range, "meaning": p.meaning, "settable": p.settable})
                    })
                    .collect();
                println!("{}", serde_json::Value::Array(list));
            }
            Format::Human => {
                let mut s = String::from(
                    "Simulator parameters (defaults shared by `fcmsim sim` and experiments; set with `--set sim.NAME=VALUE` or an experiment's overrides):\n\n",
                );
                s += &format!(
                    "{:<26} {:<12} {:>8}  {:<24} meaning\n",
                    "name", "unit", "default", "valid"
                );
                for (p, (_, v)) in PARAMS.iter().zip(&values) {
                    let name = if p.settable {
                        format!("sim.{}", p.name)
                    } else {
                        format!("{} (fixed)", p.name)
                    };
                    s += &format!(
                        "{name:<26} {:<12} {:>8}  {:<24} {}\n",
                        p.unit,
                        if p.unit == crate::sim::params::CHOICE_UNIT {
                            crate::sim::motion::Motion::NAMES[*v as usize].to_string()
                        } else {
                            format!("{}", *v as f32)
                        },
                        p.range,
                        p.meaning
                    );
                }
                print!("{s}");
            }
        }
        Ok(OK)
    }
}
