//! The readable trace: tidy CSV (one row per robot per tick, names not indices) written and
//! read with the `csv` crate, and its side-car `TRACE.json` ([`TraceMeta`]).
//!
//! Columns, in order (README "Traces" documents them for users):
//! `tick, time, robot, x, y, heading, left, right, behaviour, estimate, room, found, knows,
//! ps0..ps7, ground0..ground2, sees, sent, heard, sent_message, heard_messages, knowledge`,
//! then `concept.NAME` per traced concept and
//! `belief.STATE` per knowledge state when the belief is traced. Names are empty when there is
//! none (pandas and R read them as missing); flags are 0/1; `sees` is the object classes the
//! camera sees, space-separated.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::experiment::trace::{NONE, Row, Texts, TickRows, TraceMeta};
use crate::sim::frame::{GROUND_COUNT, PROXIMITY_COUNT};

/// The fixed columns, before the optional ones.
pub const FIXED_COLUMNS: &[&str] = &[
    "tick",
    "time",
    "robot",
    "x",
    "y",
    "heading",
    "left",
    "right",
    "behaviour",
    "estimate",
    "room",
    "found",
    "knows",
    "ps0",
    "ps1",
    "ps2",
    "ps3",
    "ps4",
    "ps5",
    "ps6",
    "ps7",
    "ground0",
    "ground1",
    "ground2",
    "sees",
    "sent",
    "heard",
    "sent_message",
    "heard_messages",
    "knowledge",
];

/// The side-car of trace `path`: `PATH.json` (`t.csv` -> `t.csv.json`).
pub fn sidecar(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Every column of a trace with `meta`'s optional columns.
pub fn header(meta: &TraceMeta) -> Vec<String> {
    let mut h: Vec<String> = FIXED_COLUMNS.iter().map(|s| s.to_string()).collect();
    h.extend(meta.concepts.iter().map(|c| format!("concept.{c}")));
    if meta.belief {
        h.extend(meta.states.iter().map(|s| format!("belief.{s}")));
    }
    h
}

/// Writes trace rows as CSV; the header goes first.
pub struct TraceWriter<W: Write> {
    out: csv::Writer<W>,
    meta: TraceMeta,
    record: Vec<String>,
    error: Option<csv::Error>,
}

fn name(names: &[String], i: u16) -> &str {
    if i == NONE {
        return "";
    }
    names.get(i as usize).map_or("", String::as_str)
}

impl<W: Write> TraceWriter<W> {
    pub fn new(out: W, meta: &TraceMeta) -> TraceWriter<W> {
        let mut out = csv::Writer::from_writer(out);
        let error = out.write_record(header(meta)).err();
        TraceWriter {
            out,
            meta: meta.clone(),
            record: Vec::new(),
            error,
        }
    }

    /// Writes one tick's rows (the first error is kept for [`TraceWriter::finish`]).
    pub fn write(&mut self, t: &TickRows) {
        if self.error.is_some() {
            return;
        }
        let nc = self.meta.concepts.len();
        let nb = if self.meta.belief {
            self.meta.states.len()
        } else {
            0
        };
        let rooms: Vec<String> = self
            .meta
            .scene
            .rooms
            .iter()
            .map(|r| r.name.clone())
            .collect();
        let tps = self.meta.ticks_per_second as f64;
        for (r, row) in t.rows.iter().enumerate() {
            let rec = &mut self.record;
            rec.clear();
            rec.push(row.tick.to_string());
            rec.push(format!("{:.1}", row.tick as f64 / tps));
            rec.push(row.robot.to_string());
            for v in [row.x, row.y, row.heading, row.left, row.right] {
                rec.push(format!("{v:.4}"));
            }
            rec.push(name(&self.meta.behaviours, row.behaviour).into());
            rec.push(name(&self.meta.states, row.estimate).into());
            rec.push(name(&rooms, row.room).into());
            rec.push(u8::from(row.found).to_string());
            rec.push(u8::from(row.knows).to_string());
            for v in row.ir.iter().chain(row.ground.iter()) {
                rec.push(format!("{v:.4}"));
            }
            let sees: Vec<&str> = (0..32)
                .filter(|b| row.sees >> b & 1 == 1)
                .filter_map(|b| self.meta.scene.blobs.get(b).map(|x| x.name.as_str()))
                .collect();
            rec.push(sees.join(" "));
            rec.push(u8::from(row.sent).to_string());
            rec.push(row.heard.to_string());
            let text = t.texts.get(r).cloned().unwrap_or_default();
            rec.push(text.sent);
            rec.push(text.heard);
            rec.push(text.knowledge);
            for v in &t.concepts[r * nc..(r + 1) * nc] {
                rec.push(format!("{v:.5}"));
            }
            for v in &t.belief[r * nb..(r + 1) * nb] {
                rec.push(format!("{v:.5}"));
            }
            if let Err(e) = self.out.write_record(&*rec) {
                self.error = Some(e);
                return;
            }
        }
    }

    /// Flushes; the first write error, if any.
    pub fn finish(mut self) -> Result<(), csv::Error> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.out.flush().map_err(csv::Error::from)
    }
}

/// Why a file is not a readable trace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    #[error("{0}")]
    Sidecar(SidecarError),
    #[error("line {line}: {problem}")]
    Row { line: u64, problem: TraceRowError },
}

/// Why a side-car does not describe a trace this version reads.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SidecarError {
    #[error("not JSON: {0}")]
    NotJson(String),
    #[error("not an fcmsim trace side-car (no \"format\": \"fcmsim-trace\")")]
    NotTrace,
    #[error("trace format version {found:?}; this fcmsim reads version {reads}")]
    Version { found: Option<u64>, reads: u32 },
    /// serde's message for a field it could not read.
    #[error("{0}")]
    Field(String),
}

/// What is wrong with one line of a trace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceRowError {
    /// The `csv` crate's own message (bad quoting, invalid UTF-8).
    #[error("{0}")]
    Csv(String),
    #[error(
        "the columns are not those its side-car describes (column {column}: `{found}`, expected `{expected}`)"
    )]
    Columns {
        column: usize,
        found: String,
        expected: String,
    },
    /// The value of the named column does not parse.
    #[error("bad {0}")]
    Value(String),
    #[error(
        "expected robot {robot} of tick {tick}, found robot {found_robot} of tick {found_tick}"
    )]
    OutOfOrder {
        robot: usize,
        tick: u64,
        found_robot: u32,
        found_tick: u64,
    },
    #[error("the last tick has {rows} of {robots} robots (a truncated trace?)")]
    Truncated { rows: usize, robots: usize },
}

/// Parses a side-car and checks that it describes a trace this version reads.
pub fn parse_meta(text: &str) -> Result<TraceMeta, TraceError> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| TraceError::Sidecar(SidecarError::NotJson(e.to_string())))?;
    if v.get("format").and_then(|f| f.as_str()) != Some(crate::experiment::trace::FORMAT) {
        return Err(TraceError::Sidecar(SidecarError::NotTrace));
    }
    let version = v.get("format_version").and_then(|f| f.as_u64());
    if version != Some(crate::experiment::trace::FORMAT_VERSION as u64) {
        return Err(TraceError::Sidecar(SidecarError::Version {
            found: version,
            reads: crate::experiment::trace::FORMAT_VERSION,
        }));
    }
    serde_json::from_value(v).map_err(|e| TraceError::Sidecar(SidecarError::Field(e.to_string())))
}

/// Reads a trace's rows, checks the header against `meta`, and hands each tick's rows to
/// `sink` (robot order, as written).
pub fn read(
    input: impl Read,
    meta: &TraceMeta,
    sink: &mut dyn FnMut(&TickRows),
) -> Result<(), TraceError> {
    let mut rd = csv::Reader::from_reader(input);
    let expected = header(meta);
    let got: Vec<String> = rd
        .headers()
        .map_err(|e| TraceError::Row {
            line: 1,
            problem: TraceRowError::Csv(e.to_string()),
        })?
        .iter()
        .map(str::to_string)
        .collect();
    if got != expected {
        let first = got
            .iter()
            .zip(&expected)
            .position(|(a, b)| a != b)
            .unwrap_or(got.len().min(expected.len()));
        return Err(TraceError::Row {
            line: 1,
            problem: TraceRowError::Columns {
                column: first + 1,
                found: got.get(first).map_or("(none)", String::as_str).to_string(),
                expected: expected
                    .get(first)
                    .map_or("(none)", String::as_str)
                    .to_string(),
            },
        });
    }
    let n = meta.robots as usize;
    let nc = meta.concepts.len();
    let nb = if meta.belief { meta.states.len() } else { 0 };
    let index = |names: &[String], s: &str| -> Option<u16> {
        if s.is_empty() {
            return Some(NONE);
        }
        names.iter().position(|x| x == s).map(|i| i as u16)
    };
    let rooms: Vec<String> = meta.scene.rooms.iter().map(|r| r.name.clone()).collect();
    let blobs: Vec<String> = meta.scene.blobs.iter().map(|b| b.name.clone()).collect();
    let mut rows: Vec<Row> = Vec::with_capacity(n);
    let mut concepts = Vec::with_capacity(n * nc);
    let mut belief = Vec::with_capacity(n * nb);
    let mut texts: Vec<Texts> = Vec::with_capacity(n);
    let mut rec = csv::StringRecord::new();
    let mut line = 1;
    loop {
        let more = rd.read_record(&mut rec).map_err(|e| TraceError::Row {
            line: line + 1,
            problem: TraceRowError::Csv(e.to_string()),
        })?;
        if !more {
            break;
        }
        line = rec.position().map_or(line + 1, |p| p.line());
        let bad = |what: &str| TraceError::Row {
            line,
            problem: TraceRowError::Value(what.to_string()),
        };
        let num = |i: usize| -> Result<f32, TraceError> {
            rec[i].parse::<f32>().map_err(|_| bad(FIXED_COLUMNS[i]))
        };
        let flag = |i: usize| -> Result<bool, TraceError> {
            match &rec[i] {
                "0" => Ok(false),
                "1" => Ok(true),
                _ => Err(bad(FIXED_COLUMNS[i])),
            }
        };
        let mut row = Row {
            tick: rec[0].parse().map_err(|_| bad("tick"))?,
            robot: rec[2].parse().map_err(|_| bad("robot"))?,
            x: num(3)?,
            y: num(4)?,
            heading: num(5)?,
            left: num(6)?,
            right: num(7)?,
            behaviour: index(&meta.behaviours, &rec[8]).ok_or_else(|| bad("behaviour"))?,
            estimate: index(&meta.states, &rec[9]).ok_or_else(|| bad("estimate"))?,
            room: index(&rooms, &rec[10]).ok_or_else(|| bad("room"))?,
            found: flag(11)?,
            knows: flag(12)?,
            sent: flag(25)?,
            heard: rec[26].parse().map_err(|_| bad("heard"))?,
            ..Row::default()
        };
        for i in 0..PROXIMITY_COUNT {
            row.ir[i] = num(13 + i)?;
        }
        for i in 0..GROUND_COUNT {
            row.ground[i] = num(21 + i)?;
        }
        for s in rec[24].split_whitespace() {
            let b = blobs
                .iter()
                .position(|x| x == s)
                .ok_or_else(|| bad("sees"))?;
            if b < 32 {
                row.sees |= 1 << b;
            }
        }
        if row.robot as usize != rows.len() || (!rows.is_empty() && row.tick != rows[0].tick) {
            return Err(TraceError::Row {
                line,
                problem: TraceRowError::OutOfOrder {
                    robot: rows.len(),
                    tick: rows.first().map_or(row.tick, |r: &Row| r.tick),
                    found_robot: row.robot,
                    found_tick: row.tick,
                },
            });
        }
        let base = FIXED_COLUMNS.len();
        for k in 0..nc + nb {
            let v: f32 = rec[base + k]
                .parse()
                .map_err(|_| bad(&expected[base + k]))?;
            if k < nc {
                concepts.push(v);
            } else {
                belief.push(v);
            }
        }
        rows.push(row);
        texts.push(Texts {
            sent: rec[27].to_string(),
            heard: rec[28].to_string(),
            knowledge: rec[29].to_string(),
        });
        if rows.len() == n {
            sink(&TickRows {
                rows: &rows,
                concepts: &concepts,
                belief: &belief,
                texts: &texts,
            });
            rows.clear();
            concepts.clear();
            belief.clear();
            texts.clear();
        }
    }
    if !rows.is_empty() {
        return Err(TraceError::Row {
            line,
            problem: TraceRowError::Truncated {
                rows: rows.len(),
                robots: n,
            },
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta() -> TraceMeta {
        let spec = crate::sim::testing::four_rooms_spec();
        let mut rng = crate::rng::derive(1, &[]);
        let world = crate::sim::World::build(&spec, 2, &mut rng).unwrap();
        TraceMeta {
            format: crate::experiment::trace::FORMAT.into(),
            format_version: crate::experiment::trace::FORMAT_VERSION,
            fcmsim: "test".into(),
            sources: vec![],
            graph: "g".into(),
            world: "w".into(),
            layout: None,
            knowledge: None,
            seed: 1,
            robots: 2,
            stop: "all found".into(),
            max_ticks: 0,
            ticks_per_second: 10,
            params: Default::default(),
            overrides: Default::default(),
            behaviours: vec!["walk".into(), "turn".into()],
            states: vec!["R1".into(), "R2".into()],
            concepts: vec!["a".into()],
            belief: true,
            observations: vec![],
            scene: crate::experiment::trace::Scene::of(&world, 0.035),
            ticks: 0,
            completed: false,
        }
    }

    #[test]
    fn rows_round_trip_through_the_csv() {
        let m = meta();
        let rows: Vec<Row> = (0..2)
            .map(|r| Row {
                tick: 3,
                robot: r,
                x: 1.25,
                y: 2.5,
                behaviour: if r == 0 { 1 } else { NONE },
                estimate: 0,
                room: 2,
                found: r == 1,
                sees: 0b101,
                heard: 2,
                ..Row::default()
            })
            .collect();
        let mut w = TraceWriter::new(Vec::new(), &m);
        let (concepts, belief) = ([0.5, -1.0], [0.25, 0.75, 1.0, 0.0]);
        let texts = [
            Texts {
                sent: "estimate R3 (0.82)".into(),
                heard: "robot 1: learned O1 | robot 2: estimate R1 (0.50)".into(),
                knowledge: "learned O1, O3".into(),
            },
            Texts::default(),
        ];
        w.write(&TickRows {
            rows: &rows,
            concepts: &concepts,
            belief: &belief,
            texts: &texts,
        });
        let bytes = w.out.into_inner().unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        let line: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(line[8], "turn");
        assert_eq!(line[10], "R3");
        assert_eq!(line[24], "O1 O3", "{text}");
        let mut back = Vec::new();
        read(&bytes[..], &m, &mut |t| {
            back.extend_from_slice(t.rows);
            assert_eq!(t.concepts, concepts);
            assert_eq!(t.belief, belief);
            assert_eq!(t.texts, texts, "texts with `,` and `|` round-trip");
        })
        .unwrap();
        assert_eq!(back, rows);
        // A missing column is named.
        let cut = text.replacen("heard,", "", 1);
        let e = read(cut.as_bytes(), &m, &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("column 27"), "{e}");
    }
}
