//! `trials.csv` and `meetings.csv`: writing a trial's rows and the canonical files (in the
//! measure table's column order), and reading them back (through the `csv` crate), validated
//! against the experiment they claim to belong to, with the recovery of an interrupted append.
//!
//! NOTE: every field must be exactly what fcmsim writes (the value re-rendered gives the same
//! text), every row must belong to the experiment (a known condition, a trial index below the
//! trial count and of this folder's shard, the seed derived from the experiment seed, a robot
//! of the swarm, a time within the cap), and each trial's rows must be one contiguous block
//! with every robot once. Anything else is an error naming its line: `report` rewrites these
//! files canonically, so a row accepted here is a row that changes results. The one thing
//! recovered is what an interrupted append leaves at the end of a file: a torn last line and
//! the incomplete trial (or orphaned meetings) before it; each is dropped and described in
//! [`Recovered::dropped`].

use std::borrow::Cow;
use std::collections::BTreeMap;

use crate::experiment::measure::{
    BEHAVIOUR_COLUMNS, COLUMNS, Field, Key, LEGACY_HEADER, MEETING_COLUMNS, Scope, header,
    side_header,
};
use crate::experiment::results::{
    MeetingKind, MeetingResult, RobotResult, TrialResult, ticks_text,
};
use crate::experiment::runner::{Shard, parse_seed, seed_text, trial_seed};
use crate::experiment::schema::Experiment;
use crate::math::TICKS_PER_SECOND;

/// Why a results file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CsvError {
    #[error("line {line}: {problem}")]
    Bad { line: u64, problem: RowError },
    #[error("line 1: the file does not start with the header `{0}`")]
    Header(String),
    #[error("the file is empty (not even its header line was written)")]
    Empty,
}

/// What is wrong with one line of a results file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RowError {
    /// The `csv` crate's own message (bad quoting, invalid UTF-8).
    #[error("{0}")]
    Csv(String),
    #[error("expected {expected} fields, found {found}")]
    FieldCount { expected: usize, found: usize },
    #[error("`{text}` is not a valid {what} (a whole number from 0 to {max})")]
    NotWhole {
        text: String,
        what: &'static str,
        max: &'static str,
    },
    #[error("`{0}` is not a flag (0 or 1)")]
    NotFlag(String),
    #[error("`{text}` is not a {what} in seconds with one decimal (such as 12.3)")]
    NotSeconds { text: String, what: &'static str },
    #[error("`{text}` is too large a {what}")]
    TooLarge { text: String, what: &'static str },
    #[error("`{0}` is not a distance (metres, finite, not negative, three decimals)")]
    NotDistance(String),
    #[error("`{0}` in the behaviour time is not `behaviour=seconds`")]
    NotBehaviourPair(String),
    #[error("`{0}` in the behaviour time is not a behaviour name")]
    NotBehaviourInTime(String),
    #[error("condition `{condition}` is not one of the experiment's ({names})")]
    UnknownCondition { condition: String, names: String },
    #[error(
        "trial {trial} of `{condition}`, but the run has {trials} trials per condition (0 to {})",
        .trials.saturating_sub(1)
    )]
    TrialOutOfRange {
        trial: u32,
        condition: String,
        trials: u32,
    },
    #[error(
        "trial {trial} of `{condition}` belongs to shard {k}/{n}, not to this folder's shard {own}/{n}"
    )]
    OtherShard {
        trial: u32,
        condition: String,
        k: u64,
        n: u32,
        own: u32,
    },
    #[error("`{0}` is not a seed as fcmsim writes it (`x` and 16 hexadecimal digits)")]
    NotSeed(String),
    #[error(
        "seed {text} is not the seed of `{condition}` trial {trial} (the experiment seed {experiment_seed} gives {want})"
    )]
    WrongSeed {
        text: String,
        condition: String,
        trial: u32,
        experiment_seed: u64,
        want: String,
    },
    #[error("found is {found} but the search time is `{search}`")]
    FoundDisagrees { found: u8, search: String },
    #[error("trial time {time} s is beyond the condition's cap of {cap} s")]
    BeyondCap { time: String, cap: String },
    #[error("{event} {time} s is after the trial's end at {end} s")]
    EventAfterEnd {
        event: &'static str,
        time: String,
        end: String,
    },
    #[error("`{condition}` trial {trial} appears twice (first at line {first})")]
    TrialTwice {
        condition: String,
        trial: u32,
        first: u64,
    },
    #[error("the {column} differs from the trial's first row (line {first})")]
    TrialColumnDiffers { column: &'static str, first: u64 },
    #[error(
        "robot {robot} is not in the swarm of `{condition}` ({robots} robot{}, ids 0 to {})",
        if *.robots == 1 { "" } else { "s" },
        .robots.saturating_sub(1)
    )]
    RobotOutsideSwarm {
        robot: u32,
        condition: String,
        robots: u32,
    },
    #[error("robot {robot} of `{condition}` trial {trial} appears twice (first at line {first})")]
    RobotTwice {
        robot: u32,
        condition: String,
        trial: u32,
        first: u64,
    },
    #[error(
        "robot {robot} of `{condition}` trial {trial} follows robot {}: robot {next}'s row is missing",
        *.next as i64 - 1
    )]
    RobotMissing {
        robot: u32,
        condition: String,
        trial: u32,
        next: u32,
    },
    #[error(
        "`{condition}` trial {trial} has {rows} of its {robots} robots' rows (from this line), and other rows follow"
    )]
    TrialIncomplete {
        condition: String,
        trial: u32,
        rows: usize,
        robots: u32,
    },
    #[error("rank {written} of robot {robot} is not its rank by search time ({rank})")]
    WrongRank {
        written: u32,
        robot: usize,
        rank: u32,
    },
    #[error(
        "{what} of `{condition}` trial {trial} continue here after other trials' (they start at line {first})"
    )]
    RowsResume {
        what: &'static str,
        condition: String,
        trial: u32,
        first: u64,
    },
    #[error("{what} of `{condition}` trial {trial}, a trial that trials.csv does not hold")]
    RowsOfNoTrial {
        what: &'static str,
        condition: String,
        trial: u32,
    },
    #[error("`{0}` is not a meeting kind (`robot` or `target`)")]
    NotMeetingKind(String),
    #[error("robot {robot} is not in the swarm of `{condition}` ({robots} robots)")]
    NoSuchRobot {
        robot: u32,
        condition: String,
        robots: u32,
    },
    #[error("a meeting at {time} s, after its trial's end at {end} s")]
    MeetingAfterEnd { time: String, end: String },
    #[error("`{0}` is not a behaviour name")]
    NotBehaviour(String),
    #[error("{time} s of `{name}`, more than the trial's {end} s")]
    BehaviourBeyondTrial {
        time: String,
        name: String,
        end: String,
    },
    #[error(
        "robot {robot} of `{condition}` trial {trial} follows robot {last}: rows are in robot order"
    )]
    RobotsOutOfOrder {
        robot: u32,
        condition: String,
        trial: u32,
        last: u32,
    },
    #[error("`{name}` appears twice for robot {robot} of `{condition}` trial {trial}")]
    BehaviourTwice {
        name: String,
        robot: u32,
        condition: String,
        trial: u32,
    },
}

/// A condition name as one CSV field: quoted when it holds a comma or a quote (the `csv`
/// crate's rules), as is otherwise.
pub fn field(name: &str) -> Cow<'_, str> {
    if !name.contains([',', '"', '\n', '\r']) && name.trim() == name {
        return Cow::Borrowed(name);
    }
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary)
        .from_writer(Vec::new());
    // NOTE: writing one string field to a Vec cannot fail.
    let _ = w.write_record([name]);
    let bytes = w.into_inner().unwrap_or_default();
    let text = String::from_utf8_lossy(&bytes);
    Cow::Owned(text.trim_end_matches('\n').to_string())
}

/// Why a condition name cannot be a field of one CSV line that reads back as itself, if it
/// cannot: a line break would split a row over lines (and an interrupted append would no
/// longer be recognisable), other control characters and surrounding blanks do not survive
/// every reader.
pub fn name_problem(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("a condition name cannot be empty".into());
    }
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Some(format!(
            "a condition name cannot hold the control character {c:?}: trials.csv holds one row per line"
        ));
    }
    if name.trim() != name {
        return Some("a condition name cannot start or end with a blank".into());
    }
    let row = format!("{},0\n", field(name));
    let back = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(row.as_bytes())
        .records()
        .next()
        .and_then(Result::ok);
    match back {
        Some(r) if r.get(0) == Some(name) && r.len() == 2 => None,
        _ => Some(format!(
            "the condition name {name:?} does not read back from trials.csv as itself"
        )),
    }
}

/// What a results file held, after recovery.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recovered {
    pub trials: BTreeMap<(String, u32), TrialResult>,
    /// What an interrupted append had left and was dropped, one sentence each.
    pub dropped: Vec<String>,
    /// `trials.csv` is in the format before `behaviour_time.csv` ([`LEGACY_HEADER`]: behaviour
    /// times packed in one column, seeds in decimal).
    pub legacy: bool,
}

/// What rows may belong to: the experiment (with the seed and trial count of the run) and the
/// folder's shard.
#[derive(Debug, Clone, Copy)]
pub struct Expect<'a> {
    pub experiment: &'a Experiment,
    pub shard: Option<Shard>,
}

impl Expect<'_> {
    /// Checks that `condition` trial `trial` belongs here; returns the condition's index.
    fn trial(&self, condition: &str, trial: u32) -> Result<usize, RowError> {
        let exp = self.experiment;
        let Some(c) = exp.condition(condition) else {
            let names: Vec<&str> = exp.conditions.iter().map(|c| c.name.as_str()).collect();
            return Err(RowError::UnknownCondition {
                condition: condition.to_string(),
                names: names.join(", "),
            });
        };
        if trial >= exp.trials {
            return Err(RowError::TrialOutOfRange {
                trial,
                condition: condition.to_string(),
                trials: exp.trials,
            });
        }
        if let Some(s) = self.shard {
            let i = c as u64 * exp.trials as u64 + trial as u64;
            let k = i % s.n as u64 + 1;
            if k != s.k as u64 {
                return Err(RowError::OtherShard {
                    trial,
                    condition: condition.to_string(),
                    k,
                    n: s.n,
                    own: s.k,
                });
            }
        }
        Ok(c)
    }
}

/// The text split into its complete lines and a torn last line (no newline), if any.
fn split_torn(text: &str) -> (&str, &str) {
    match text.rfind('\n') {
        Some(i) => (&text[..=i], &text[i + 1..]),
        None => ("", text),
    }
}

fn torn_note(file: &str, complete: &str, torn: &str) -> String {
    let line = complete.matches('\n').count() + 1;
    let preview: String = torn.chars().take(40).collect();
    let more = if torn.chars().count() > 40 { "..." } else { "" };
    format!(
        "{file}: dropped a torn last line (line {line}, {} bytes without a newline, `{preview}{more}`), left by an interrupted write",
        torn.len()
    )
}

/// The records of `complete` (whole lines) after checking its header; each with its line.
fn records(
    complete: &str,
    header: &str,
    fields: usize,
) -> Result<Vec<(u64, csv::StringRecord)>, CsvError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(complete.as_bytes());
    let mut out = Vec::new();
    let mut first = true;
    for r in reader.records() {
        let r = r.map_err(|e| CsvError::Bad {
            line: e.position().map_or(0, |p| p.line()),
            problem: RowError::Csv(e.to_string()),
        })?;
        let line = r.position().map_or(0, |p| p.line());
        if first {
            first = false;
            let want: Vec<&str> = header.split(',').collect();
            if line != 1 || r.iter().collect::<Vec<_>>() != want {
                return Err(CsvError::Header(header.to_string()));
            }
            continue;
        }
        if r.len() != fields {
            return Err(CsvError::Bad {
                line,
                problem: RowError::FieldCount {
                    expected: fields,
                    found: r.len(),
                },
            });
        }
        out.push((line, r));
    }
    if first {
        return Err(CsvError::Header(header.to_string()));
    }
    Ok(out)
}

/// One field, parsed and required to be written exactly as fcmsim writes it.
fn exact<T: std::str::FromStr>(s: &str, render: impl Fn(&T) -> String) -> Option<T> {
    match s.parse::<T>() {
        Ok(v) if render(&v) == s => Some(v),
        _ => None,
    }
}

fn uint<T: std::str::FromStr + ToString>(s: &str, what: &'static str) -> Result<T, RowError> {
    exact(s, |v: &T| v.to_string()).ok_or_else(|| RowError::NotWhole {
        text: s.to_string(),
        what,
        max: max_of::<T>(),
    })
}

/// The largest value of `T` as text, for messages.
fn max_of<T>() -> &'static str {
    match std::mem::size_of::<T>() {
        1 => "255",
        4 => "4294967295",
        _ => "18446744073709551615",
    }
}

fn flag(s: &str) -> Result<bool, RowError> {
    match s {
        "0" => Ok(false),
        "1" => Ok(true),
        _ => Err(RowError::NotFlag(s.to_string())),
    }
}

/// A time in tenths of a second as fcmsim writes it (`123.4`), in ticks.
fn ticks(s: &str, what: &'static str) -> Result<u64, RowError> {
    let bad = || RowError::NotSeconds {
        text: s.to_string(),
        what,
    };
    let (whole, frac) = s.split_once('.').ok_or_else(bad)?;
    let whole: u64 = exact(whole, |v: &u64| v.to_string()).ok_or_else(bad)?;
    let frac: u64 = exact(frac, |v: &u64| v.to_string()).ok_or_else(bad)?;
    if frac >= TICKS_PER_SECOND as u64 {
        return Err(bad());
    }
    let t = whole
        .checked_mul(TICKS_PER_SECOND as u64)
        .and_then(|t| t.checked_add(frac))
        .ok_or_else(|| RowError::TooLarge {
            text: s.to_string(),
            what,
        })?;
    debug_assert_eq!(ticks_text(t), s);
    Ok(t)
}

fn optional_ticks(s: &str, what: &'static str) -> Result<Option<u64>, RowError> {
    if s.is_empty() {
        Ok(None)
    } else {
        ticks(s, what).map(Some)
    }
}

/// A distance in metres as fcmsim writes it (three decimals, finite, not negative).
fn distance(s: &str) -> Result<f64, RowError> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 && format!("{v:.3}") == s => Ok(v),
        _ => Err(RowError::NotDistance(s.to_string())),
    }
}

/// The `behaviour_time` field as fcmsim wrote it in [`LEGACY_HEADER`]'s format: `name=seconds`
/// pairs separated by `;`
/// (empty for a robot that never stepped). Names are the graph's top-level entries, which may
/// hold spaces and `+` (`walk + avoid`) but never `;`, `=` or a line break.
fn behaviour_time(s: &str) -> Result<Vec<(String, u64)>, RowError> {
    if s.is_empty() {
        return Ok(Vec::new());
    }
    s.split(';')
        .map(|pair| {
            let (name, secs) = pair
                .rsplit_once('=')
                .ok_or_else(|| RowError::NotBehaviourPair(pair.to_string()))?;
            if name.trim().is_empty() || name != name.trim() || name.contains(['=', '\n', '\r']) {
                return Err(RowError::NotBehaviourInTime(name.to_string()));
            }
            Ok((name.to_string(), ticks(secs, "behaviour time")?))
        })
        .collect()
}

/// Reads one column's value into `into`, exactly as its [`Field`] writes it; `noun` names
/// it in the message.
fn read_field<T>(
    field: &Field<T>,
    s: &str,
    noun: &'static str,
    into: &mut T,
) -> Result<(), RowError> {
    match field {
        Field::Event { set, .. } => set(into, optional_ticks(s, noun)?),
        Field::Ticks { set, .. } => set(into, ticks(s, noun)?),
        Field::Count { set, .. } => set(into, uint(s, noun)?),
        Field::Metres { set, .. } => set(into, distance(s)?),
        Field::Flag { set, .. } => set(into, flag(s)?),
    }
    Ok(())
}

/// A trial being read: its first line and the ranks as written.
struct Block {
    line: u64,
    robots: u32,
    trial: TrialResult,
    ranks: Vec<(u64, u32)>,
}

impl Block {
    fn complete(&self) -> bool {
        self.trial.robots.len() == self.robots as usize
    }
}

/// Reads `trials.csv` text (`file` names it in messages), validated against `expect`. An
/// interrupted append's torn last line and incomplete last trial are dropped and described.
pub fn read_trials(text: &str, file: &str, expect: Expect) -> Result<Recovered, CsvError> {
    if text.is_empty() {
        return Err(CsvError::Empty);
    }
    let (complete, torn) = split_torn(text);
    let legacy = complete.lines().next() == Some(LEGACY_HEADER);
    let mut out = Recovered {
        legacy,
        ..Recovered::default()
    };
    let mut first_line: BTreeMap<(String, u32), u64> = BTreeMap::new();
    let mut open: Option<Block> = None;
    let rows = if legacy {
        records(complete, LEGACY_HEADER, COLUMNS.len() + 1)?
    } else {
        records(complete, header(), COLUMNS.len())?
    };
    for (line, r) in rows {
        let bad = |problem: RowError| CsvError::Bad { line, problem };
        // The row's trial (its key and per-trial columns) and robot, column by column in file
        // order, each as the measure table says.
        let mut row = TrialResult::default();
        let mut robot = RobotResult::default();
        let (mut c, mut rank, mut found) = (0, 0, false);
        for (col, s) in COLUMNS.iter().zip(r.iter()) {
            match &col.scope {
                Scope::Key(Key::Condition) => row.condition = s.to_string(),
                Scope::Key(Key::Trial) => {
                    row.trial = uint(s, col.noun).map_err(bad)?;
                    c = expect.trial(&row.condition, row.trial).map_err(bad)?;
                }
                Scope::Key(Key::Seed) => {
                    row.seed = if legacy {
                        uint(s, col.noun).map_err(bad)?
                    } else {
                        match parse_seed(s) {
                            Ok(v) if seed_text(v) == s => v,
                            _ => return Err(bad(RowError::NotSeed(s.to_string()))),
                        }
                    };
                    let want = trial_seed(expect.experiment.seed, &row.condition, row.trial);
                    if row.seed != want {
                        return Err(bad(RowError::WrongSeed {
                            text: s.to_string(),
                            condition: row.condition.clone(),
                            trial: row.trial,
                            experiment_seed: expect.experiment.seed,
                            want: if legacy {
                                want.to_string()
                            } else {
                                seed_text(want)
                            },
                        }));
                    }
                }
                Scope::Key(Key::Robot) => robot.robot = uint(s, col.noun).map_err(bad)?,
                Scope::Key(Key::Rank) => rank = uint(s, col.noun).map_err(bad)?,
                Scope::Key(Key::Found) => found = flag(s).map_err(bad)?,
                Scope::Key(Key::TrialTime) => row.ticks = ticks(s, col.noun).map_err(bad)?,
                Scope::Trial(f) => read_field(f, s, col.noun, &mut row).map_err(bad)?,
                Scope::Robot(f) => read_field(f, s, col.noun, &mut robot).map_err(bad)?,
            }
        }
        if legacy {
            robot.behaviour_ticks =
                behaviour_time(r.get(COLUMNS.len()).unwrap_or("")).map_err(bad)?;
        }
        let cond = &expect.experiment.conditions[c];
        let (condition, trial, trial_ticks) = (row.condition.as_str(), row.trial, row.ticks);
        if found != robot.search_ticks.is_some() {
            return Err(bad(RowError::FoundDisagrees {
                found: found as u8,
                search: robot.search_ticks.map(ticks_text).unwrap_or_default(),
            }));
        }
        if trial_ticks > cond.max_ticks {
            return Err(bad(RowError::BeyondCap {
                time: ticks_text(trial_ticks),
                cap: ticks_text(cond.max_ticks),
            }));
        }
        // Events happen within their trial.
        for col in COLUMNS {
            if let Scope::Robot(Field::Event { get, .. }) = &col.scope
                && let Some(t) = get(&robot)
                && t > trial_ticks
            {
                return Err(bad(RowError::EventAfterEnd {
                    event: col.noun,
                    time: ticks_text(t),
                    end: ticks_text(trial_ticks),
                }));
            }
        }
        let key = (condition.to_string(), trial);
        // A new key closes the open trial; an open trial may only be incomplete at the end.
        if let Some(b) = &open
            && (b.trial.condition != key.0 || b.trial.trial != key.1 || b.complete())
        {
            let b = open.take().unwrap_or_else(|| unreachable!());
            close(b, &mut out, &mut first_line, false, file)?;
        }
        if let Some(&at) = first_line.get(&key) {
            return Err(bad(RowError::TrialTwice {
                condition: condition.to_string(),
                trial,
                first: at,
            }));
        }
        let block = open.get_or_insert_with(|| Block {
            line,
            robots: cond.robots,
            trial: row.clone(),
            ranks: Vec::new(),
        });
        // The trial's own columns are the same on each of its rows.
        if block.trial.ticks != trial_ticks {
            return Err(bad(RowError::TrialColumnDiffers {
                column: "trial time",
                first: block.line,
            }));
        }
        for col in COLUMNS {
            if let Scope::Trial(f) = &col.scope
                && f.text(&block.trial) != f.text(&row)
            {
                return Err(bad(RowError::TrialColumnDiffers {
                    column: col.noun,
                    first: block.line,
                }));
            }
        }
        let next = block.trial.robots.len() as u32;
        let id = robot.robot;
        if id != next {
            let condition = condition.to_string();
            let why = if id >= cond.robots {
                RowError::RobotOutsideSwarm {
                    robot: id,
                    condition,
                    robots: cond.robots,
                }
            } else if id < next {
                RowError::RobotTwice {
                    robot: id,
                    condition,
                    trial,
                    first: block.line + id as u64,
                }
            } else {
                RowError::RobotMissing {
                    robot: id,
                    condition,
                    trial,
                    next,
                }
            };
            return Err(bad(why));
        }
        block.ranks.push((line, rank));
        block.trial.robots.push(robot);
    }
    if let Some(b) = open {
        close(b, &mut out, &mut first_line, true, file)?;
    }
    if !torn.is_empty() {
        out.dropped.push(torn_note(file, complete, torn));
    }
    Ok(out)
}

/// Ends a trial's block: a complete one is checked (its ranks) and kept; an incomplete one is
/// dropped if it is the file's last (`at_end`, an interrupted append) and an error otherwise.
fn close(
    b: Block,
    out: &mut Recovered,
    first_line: &mut BTreeMap<(String, u32), u64>,
    at_end: bool,
    file: &str,
) -> Result<(), CsvError> {
    let key = (b.trial.condition.clone(), b.trial.trial);
    if !b.complete() {
        if at_end {
            out.dropped.push(format!(
                "{file}: dropped `{}` trial {} (lines {} to {}): {} of its {} robots' rows were written before the run was interrupted",
                key.0,
                key.1,
                b.line,
                b.line + b.trial.robots.len() as u64 - 1,
                b.trial.robots.len(),
                b.robots
            ));
            return Ok(());
        }
        return Err(CsvError::Bad {
            line: b.line,
            problem: RowError::TrialIncomplete {
                condition: key.0,
                trial: key.1,
                rows: b.trial.robots.len(),
                robots: b.robots,
            },
        });
    }
    // Ranks as written must be the ranks the results give (they are derived, and `report`
    // recomputes them; a different one is a changed file).
    let mut rank_of = vec![0u32; b.trial.robots.len()];
    for (rank, r) in b.trial.ranked() {
        rank_of[r.robot as usize] = rank;
    }
    for (robot, &(line, written)) in b.ranks.iter().enumerate() {
        if rank_of[robot] != written {
            return Err(CsvError::Bad {
                line,
                problem: RowError::WrongRank {
                    written,
                    robot,
                    rank: rank_of[robot],
                },
            });
        }
    }
    first_line.insert(key.clone(), b.line);
    out.trials.insert(key, b.trial);
    Ok(())
}

/// The rows of a file beside `trials.csv` (`meetings.csv`, `behaviour_time.csv`), each parsed
/// by `parse` (its fields, the condition's index, the trial if `trials.csv` holds it), grouped
/// by trial: each trial's rows must be one contiguous block. The rows of a trial that
/// `recovered` does not hold are dropped and described when they are the file's last block
/// (written before an interrupted trial's rows of `trials.csv`), an error otherwise; so is a
/// torn last line.
#[allow(clippy::too_many_arguments)]
fn side_rows<T>(
    text: &str,
    file: &str,
    what: &'static str,
    columns: &[crate::experiment::measure::SideColumn],
    expect: Expect,
    recovered: &mut Recovered,
    mut parse: impl FnMut(&[&str], usize, Option<&TrialResult>, u64) -> Result<T, RowError>,
) -> Result<BTreeMap<(String, u32), Vec<T>>, CsvError> {
    if text.is_empty() {
        return Err(CsvError::Empty);
    }
    let (complete, torn) = split_torn(text);
    let mut found: BTreeMap<(String, u32), (u64, Vec<T>)> = BTreeMap::new();
    let mut last: Option<(String, u32)> = None;
    for (line, r) in records(complete, &side_header(columns), columns.len())? {
        let bad = |problem: RowError| CsvError::Bad { line, problem };
        let f: Vec<&str> = r.iter().collect();
        let trial: u32 = uint(f[1], "trial index").map_err(bad)?;
        let c = expect.trial(f[0], trial).map_err(bad)?;
        let key = (f[0].to_string(), trial);
        if last.as_ref() != Some(&key)
            && let Some((at, _)) = found.get(&key)
        {
            return Err(bad(RowError::RowsResume {
                what,
                condition: f[0].to_string(),
                trial,
                first: *at,
            }));
        }
        let row = parse(&f, c, recovered.trials.get(&key), line).map_err(bad)?;
        found
            .entry(key.clone())
            .or_insert((line, Vec::new()))
            .1
            .push(row);
        last = Some(key);
    }
    let mut out = BTreeMap::new();
    for (key, (line, rows)) in found {
        if !recovered.trials.contains_key(&key) {
            if last.as_ref() == Some(&key) {
                recovered.dropped.push(format!(
                    "{file}: dropped the {what} of `{}` trial {} (from line {line}): the run was interrupted before the trial's rows of trials.csv were written",
                    key.0, key.1
                ));
                continue;
            }
            return Err(CsvError::Bad {
                line,
                problem: RowError::RowsOfNoTrial {
                    what,
                    condition: key.0,
                    trial: key.1,
                },
            });
        }
        out.insert(key, rows);
    }
    if !torn.is_empty() {
        recovered.dropped.push(torn_note(file, complete, torn));
    }
    Ok(out)
}

/// Reads `meetings.csv` text (`file` names it) and attaches each trial's meetings to
/// `recovered`'s trials (every trial gets a list, empty when it had none). The meetings of a
/// trial not in `recovered` are dropped and described when they are the file's last block
/// (written before an interrupted trial's rows), an error otherwise.
pub fn read_meetings(
    text: &str,
    file: &str,
    expect: Expect,
    recovered: &mut Recovered,
) -> Result<(), CsvError> {
    let mut found = side_rows(
        text,
        file,
        "meetings",
        MEETING_COLUMNS,
        expect,
        recovered,
        |f, c, trial, _| {
            let robots = expect.experiment.conditions[c].robots;
            let tick = ticks(f[2], "meeting time")?;
            let kind = match f[3] {
                "robot" => MeetingKind::Robot,
                "target" => MeetingKind::Target,
                other => return Err(RowError::NotMeetingKind(other.to_string())),
            };
            let far_robot: u32 = uint(f[4], "robot id")?;
            let near_robot: u32 = uint(f[5], "robot id")?;
            for r in [far_robot, near_robot] {
                if r >= robots {
                    return Err(RowError::NoSuchRobot {
                        robot: r,
                        condition: f[0].to_string(),
                        robots,
                    });
                }
            }
            let hop: u8 = uint(f[6], "hop-count")?;
            let far_distance = distance(f[7])?;
            let near_distance = distance(f[8])?;
            if let Some(t) = trial
                && tick > t.ticks
            {
                return Err(RowError::MeetingAfterEnd {
                    time: f[2].to_string(),
                    end: ticks_text(t.ticks),
                });
            }
            Ok(MeetingResult {
                tick,
                far_robot,
                near_robot,
                hop,
                kind,
                far_distance,
                near_distance,
            })
        },
    )?;
    for (key, t) in recovered.trials.iter_mut() {
        t.meetings = Some(found.remove(key).unwrap_or_default());
    }
    Ok(())
}

/// Reads `behaviour_time.csv` text (`file` names it) into the robots of `recovered`'s trials:
/// each robot's rows in its graph's order, each behaviour once, within the trial's time.
/// Rows of a trial not in `recovered` are dropped as [`read_meetings`] drops meetings.
pub fn read_behaviours(
    text: &str,
    file: &str,
    expect: Expect,
    recovered: &mut Recovered,
) -> Result<(), CsvError> {
    let found = side_rows(
        text,
        file,
        "behaviour times",
        BEHAVIOUR_COLUMNS,
        expect,
        recovered,
        |f, c, trial, line| {
            let robots = expect.experiment.conditions[c].robots;
            let robot: u32 = uint(f[2], "robot id")?;
            if robot >= robots {
                return Err(RowError::NoSuchRobot {
                    robot,
                    condition: f[0].to_string(),
                    robots,
                });
            }
            let name = f[3];
            if name.is_empty() || name.trim() != name {
                return Err(RowError::NotBehaviour(name.to_string()));
            }
            let t = ticks(f[4], "behaviour time")?;
            if let Some(trial) = trial
                && t > trial.ticks
            {
                return Err(RowError::BehaviourBeyondTrial {
                    time: f[4].to_string(),
                    name: name.to_string(),
                    end: ticks_text(trial.ticks),
                });
            }
            Ok((line, robot, name.to_string(), t))
        },
    )?;
    for (key, rows) in found {
        let Some(t) = recovered.trials.get_mut(&key) else {
            continue;
        };
        let mut last_robot = 0;
        for (line, robot, name, ticks) in rows {
            if robot < last_robot {
                return Err(CsvError::Bad {
                    line,
                    problem: RowError::RobotsOutOfOrder {
                        robot,
                        condition: key.0.clone(),
                        trial: key.1,
                        last: last_robot,
                    },
                });
            }
            last_robot = robot;
            let r = &mut t.robots[robot as usize];
            if r.behaviour_ticks.iter().any(|(b, _)| *b == name) {
                return Err(CsvError::Bad {
                    line,
                    problem: RowError::BehaviourTwice {
                        name,
                        robot,
                        condition: key.0.clone(),
                        trial: key.1,
                    },
                });
            }
            r.behaviour_ticks.push((name, ticks));
        }
    }
    Ok(())
}

/// An `experiment-invalid` error at every condition whose name cannot be written to
/// `trials.csv` and read back as itself ([`name_problem`]), so that `check` and `run` refuse
/// it before any trial runs.
pub fn name_diagnostics(exp: &Experiment) -> Vec<crate::diag::Diagnostic> {
    exp.conditions
        .iter()
        .filter_map(|c| {
            let why = name_problem(&c.name)?;
            Some(
                crate::diag::Diagnostic::error("experiment-invalid", c.span, why)
                    .with_label("this name")
                    .with_help(
                        "name the condition with letters, digits and punctuation on one line",
                    ),
            )
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Writing: the rows of a trial and the canonical files, in the measure table's column order.

impl TrialResult {
    /// The trial's rows of `trials.csv`, each ending in a newline, in robot order.
    pub fn to_csv(&self) -> String {
        let mut rank_of = vec![0u32; self.robots.len()];
        for (rank, r) in self.ranked() {
            if let Some(slot) = rank_of.get_mut(r.robot as usize) {
                *slot = rank;
            }
        }
        let mut out = String::new();
        let mut robots: Vec<&RobotResult> = self.robots.iter().collect();
        robots.sort_by_key(|r| r.robot);
        for r in robots {
            for (i, c) in COLUMNS.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                let text = match &c.scope {
                    Scope::Key(Key::Condition) => field(&self.condition).into_owned(),
                    Scope::Key(Key::Trial) => self.trial.to_string(),
                    Scope::Key(Key::Seed) => crate::experiment::runner::seed_text(self.seed),
                    Scope::Key(Key::Robot) => r.robot.to_string(),
                    Scope::Key(Key::Rank) => rank_of
                        .get(r.robot as usize)
                        .copied()
                        .unwrap_or(0)
                        .to_string(),
                    Scope::Key(Key::Found) => (r.search_ticks.is_some() as u8).to_string(),
                    Scope::Key(Key::TrialTime) => ticks_text(self.ticks),
                    Scope::Trial(f) => f.text(self),
                    Scope::Robot(f) => f.text(r),
                };
                out.push_str(&text);
            }
            out.push('\n');
        }
        out
    }
}

/// The `meetings.csv` header line (without newline).
pub const MEETINGS_HEADER: &str =
    "condition,trial,time,kind,far_robot,near_robot,hop,far_distance,near_distance";

impl TrialResult {
    /// The trial's rows of `meetings.csv`, each ending in a newline, in the order the meetings
    /// happened (empty without meetings).
    pub fn meetings_csv(&self) -> String {
        let mut out = String::new();
        for m in self.meetings.iter().flatten() {
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{:.3},{:.3}\n",
                field(&self.condition),
                self.trial,
                ticks_text(m.tick),
                m.kind.name(),
                m.far_robot,
                m.near_robot,
                m.hop,
                m.far_distance,
                m.near_distance,
            ));
        }
        out
    }
}

impl TrialResult {
    /// The trial's rows of `behaviour_time.csv` (robot by robot, each robot's behaviours in
    /// its graph's order), each ending in a newline.
    pub fn behaviours_csv(&self) -> String {
        let mut out = String::new();
        let mut robots: Vec<&RobotResult> = self.robots.iter().collect();
        robots.sort_by_key(|r| r.robot);
        for r in robots {
            for (b, t) in &r.behaviour_ticks {
                out.push_str(&format!(
                    "{},{},{},{},{}\n",
                    field(&self.condition),
                    self.trial,
                    r.robot,
                    field(b),
                    ticks_text(*t)
                ));
            }
        }
        out
    }
}

/// The canonical `behaviour_time.csv` text, in the order of [`canonical_csv`].
pub fn canonical_behaviours_csv<'a>(
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
) -> String {
    let header = side_header(BEHAVIOUR_COLUMNS);
    canonical(&header, order, trials, TrialResult::behaviours_csv)
}

/// The canonical `meetings.csv` text, in the order of [`canonical_csv`].
pub fn canonical_meetings_csv<'a>(
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
) -> String {
    canonical(MEETINGS_HEADER, order, trials, TrialResult::meetings_csv)
}

/// The canonical file text: header, then trials in the experiment's condition order and trial
/// order. Equal for any job count, shard split or interruption history.
pub fn canonical_csv<'a>(
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
) -> String {
    canonical(header(), order, trials, TrialResult::to_csv)
}

/// `header`, then each trial's `rows` in the order of [`in_order`].
fn canonical<'a>(
    header: &str,
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
    rows: impl Fn(&TrialResult) -> String,
) -> String {
    let mut out = String::from(header);
    out.push('\n');
    for t in in_order(order, trials) {
        out.push_str(&rows(t));
    }
    out
}

/// Trials in the experiment's condition order (unknown conditions last, by name), then trial.
fn in_order<'a>(
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
) -> Vec<&'a TrialResult> {
    let index: BTreeMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut all: Vec<&TrialResult> = trials.into_iter().collect();
    all.sort_by_key(|t| {
        (
            index
                .get(t.condition.as_str())
                .copied()
                .unwrap_or(usize::MAX),
            t.condition.clone(),
            t.trial,
        )
    });
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;
    use crate::experiment::schema::parse_experiment;

    const EXP: &str = r#"Experiment(
    name: "demo", seed: 7, trials: 4, max_time: 300, stop: AllFound,
    sources: ["g.fcm"],
    defaults: (graph: "g", world: "w", knowledge: None, robots: 2),
    conditions: [(name: "pri,\"or\""), (name: "none", robots: 1)],
)"#;

    fn experiment() -> Experiment {
        let (exp, diags) = parse_experiment(FileId(0), EXP);
        assert!(diags.is_empty(), "{diags:?}");
        exp.unwrap()
    }

    fn trial(exp: &Experiment, condition: &str, index: u32) -> TrialResult {
        let robots = exp.conditions[exp.condition(condition).unwrap()].robots;
        TrialResult {
            condition: condition.into(),
            trial: index,
            seed: trial_seed(exp.seed, condition, index),
            ticks: 1234,
            censored: false,
            robots: (0..robots)
                .map(|r| RobotResult {
                    robot: r,
                    search_ticks: (r == 0).then_some(77),
                    learning_ticks: (r == 0).then_some(50),
                    room_changes: r,
                    distance: 1.25 + r as f64,
                    max_room_changes_100s: r,
                    longest_gateway_ticks: 3,
                    behaviour_ticks: vec![("walk".into(), 1200), ("none".into(), 34)],
                })
                .collect(),
            meetings: Some(if index == 1 {
                vec![MeetingResult {
                    tick: 100,
                    far_robot: 1,
                    near_robot: 0,
                    hop: 2,
                    kind: MeetingKind::Robot,
                    far_distance: 2.5,
                    near_distance: 0.75,
                }]
            } else {
                Vec::new()
            }),
        }
    }

    #[test]
    fn the_meetings_header_is_its_table_of_the_measure_module() {
        assert_eq!(side_header(MEETING_COLUMNS), MEETINGS_HEADER);
    }

    #[test]
    fn quoted_names_round_trip_with_their_meetings() {
        let exp = experiment();
        let expect = Expect {
            experiment: &exp,
            shard: None,
        };
        let order: Vec<String> = exp.conditions.iter().map(|c| c.name.clone()).collect();
        let trials: Vec<TrialResult> = vec![
            trial(&exp, "pri,\"or\"", 0),
            trial(&exp, "pri,\"or\"", 1),
            trial(&exp, "none", 3),
        ];
        let text = canonical_csv(&order, &trials);
        assert!(text.contains("\n\"pri,\"\"or\"\"\",0,"), "{text}");
        let meetings = canonical_meetings_csv(&order, &trials);
        let behaviours = canonical_behaviours_csv(&order, &trials);
        assert!(
            behaviours.starts_with(
                "condition,trial,robot,behaviour,seconds\n\"pri,\"\"or\"\"\",0,0,walk,120.0\n"
            ),
            "{behaviours}"
        );
        let mut back = read_trials(&text, "t", expect).unwrap();
        assert!(!back.legacy);
        read_meetings(&meetings, "m", expect, &mut back).unwrap();
        read_behaviours(&behaviours, "b", expect, &mut back).unwrap();
        assert!(back.dropped.is_empty());
        let want: BTreeMap<(String, u32), TrialResult> = trials
            .iter()
            .map(|t| ((t.condition.clone(), t.trial), t.clone()))
            .collect();
        assert_eq!(back.trials, want);

        // Meetings of a trial trials.csv lacks: dropped when last (an interrupted trial), an
        // error anywhere else; a torn last meeting line is dropped.
        let mut partial = read_trials(&canonical_csv(&order, &trials[..1]), "t", expect).unwrap();
        read_meetings(&meetings, "m", expect, &mut partial).unwrap();
        assert_eq!(partial.dropped.len(), 1, "{:?}", partial.dropped);
        assert!(partial.dropped[0].contains("meetings of `pri,\"or\"` trial 1"));
        let torn = &meetings[..meetings.len() - 4];
        let mut again = read_trials(&text, "t", expect).unwrap();
        read_meetings(torn, "m", expect, &mut again).unwrap();
        assert!(
            again.dropped[0].contains("torn last line (line 2"),
            "{:?}",
            again.dropped
        );
        let twice = format!("{meetings}{}", meetings.lines().nth(1).unwrap());
        let swapped = format!(
            "{MEETINGS_HEADER}\n{}\n\"pri,\"\"or\"\"\",0,1.0,robot,0,1,1,1.000,1.000\n{}\n",
            meetings.lines().nth(1).unwrap(),
            meetings.lines().nth(1).unwrap()
        );
        let mut full = read_trials(&text, "t", expect).unwrap();
        assert!(read_meetings(&twice, "m", expect, &mut full.clone()).is_ok());
        assert!(matches!(
            read_meetings(&swapped, "m", expect, &mut full),
            Err(CsvError::Bad { line: 4, .. })
        ));
    }

    #[test]
    fn shards_and_names_are_checked() {
        let exp = experiment();
        let order: Vec<String> = exp.conditions.iter().map(|c| c.name.clone()).collect();
        let text = canonical_csv(&order, &[trial(&exp, "none", 1)]);
        let shard = |k| Expect {
            experiment: &exp,
            shard: Some(Shard { k, n: 2 }),
        };
        // `none` trial 1 is job 5 of 8: shard 2 of 2.
        assert!(read_trials(&text, "t", shard(2)).is_ok());
        let e = read_trials(&text, "t", shard(1)).unwrap_err().to_string();
        assert!(
            e.contains("line 2: trial 1 of `none` belongs to shard 2/2"),
            "{e}"
        );
        assert_eq!(name_problem("pri,\"or\""), None);
        assert!(name_problem("a\nb").is_some());
        assert!(name_problem(" a").is_some());
        assert!(name_problem("").is_some());
    }
}
