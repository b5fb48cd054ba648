//! The measure table: every column of `trials.csv` as one row of [`COLUMNS`], in file order.
//!
//! A row names the column, its label and unit for tables and plots, how it is named in the
//! messages of the reader, where its value lives (a [`Field`] of the trial or of one robot,
//! with its getter and setter: the extractor), its [`Censoring`] rule, the [`Measure`] by
//! which experiments compare, correlate and plot it, and whether `fcmsim sim` prints it.
//! Everything that lists metrics reads this table: the writer (`TrialResult::to_csv`, the
//! header), the validating reader ([`crate::experiment::csvio`]), the samples of comparisons,
//! correlations, sweeps and plots (`report::summary`), their labels, and `fcmsim sim`'s table
//! of robots. A [`Field`]'s kind decides how its value is written (exactly, so that the file
//! is a pure function of the results), read back and turned into a number for statistics.
//!
//! Adding a per-robot metric: a field of [`RobotResult`], where the trial fills it
//! (`experiment::trial`), and a row here; `CONTRIBUTING.md` walks through it.

use std::sync::LazyLock;

use serde::Deserialize;

use crate::experiment::results::{RobotResult, TrialResult, ticks_seconds, ticks_text};

/// A measure experiments can compare, correlate, sweep and plot (`measure: SearchTime` in an
/// experiment file): a per-robot column of [`COLUMNS`] whose row names it, or the trial's
/// own time (`TrialTime`, the same for every robot of a trial, censored when the trial hit
/// its cap).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub enum Measure {
    SearchTime,
    LearningTime,
    /// Seconds until the stop rule held (appendix A's measure, "the searching time consumed
    /// by robots between the initial deployment of the swarm and the terminal of
    /// searching", A §6); every robot of a trial has the same value, so every rank does.
    TrialTime,
}

impl Measure {
    /// The row of [`COLUMNS`] that names this measure.
    pub fn column(self) -> &'static Column {
        COLUMNS
            .iter()
            .find(|c| c.measure == Some(self))
            .expect("every Measure names one row of COLUMNS (unit test)")
    }

    /// The column's name (`search_time`), as `summary.json` names the measure.
    pub fn name(self) -> &'static str {
        self.column().name
    }

    /// Human name with its unit, for tables and plots.
    pub fn label(self) -> &'static str {
        self.column().label
    }

    /// A robot's value (with whether it is censored) in a trial that ran `end` ticks and hit
    /// its cap when `capped`.
    pub fn value(self, robot: &RobotResult, end: u64, capped: bool) -> (f64, bool) {
        match &self.column().scope {
            Scope::Robot(f) => f.value(robot, end, self.column().censoring),
            Scope::Key(Key::TrialTime) => (ticks_seconds(end), capped),
            // NOTE: the unit test pins every measure to a per-robot column with a number, or
            // to the trial's time.
            _ => (f64::NAN, false),
        }
    }
}

/// How a value that was never observed (an event that did not happen) enters statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Censoring {
    /// At the end of its trial (the time cap when the trial hit it; earlier when the stop rule
    /// ended the trial first), counted as censored beside every figure. Conservative for the
    /// rank tests: it can only make a condition look slower.
    AtTrialEnd,
    /// Never: the value is always observed.
    Observed,
}

/// Where a column's value lives and how it is written: the getter and setter of a field of
/// `T` ([`TrialResult`] or [`RobotResult`]) and the field's kind.
pub enum Field<T: 'static> {
    /// The tick an event first happened, in seconds with one decimal; empty if it never did.
    Event {
        get: fn(&T) -> Option<u64>,
        set: fn(&mut T, Option<u64>),
    },
    /// A duration in ticks, in seconds with one decimal.
    Ticks {
        get: fn(&T) -> u64,
        set: fn(&mut T, u64),
    },
    /// A whole number.
    Count {
        get: fn(&T) -> u32,
        set: fn(&mut T, u32),
    },
    /// Metres, with three decimals.
    Metres {
        get: fn(&T) -> f64,
        set: fn(&mut T, f64),
    },
    /// `0` or `1`.
    Flag {
        get: fn(&T) -> bool,
        set: fn(&mut T, bool),
    },
}

impl<T> Field<T> {
    /// The value as `trials.csv` holds it.
    pub fn text(&self, x: &T) -> String {
        match self {
            Field::Event { get, .. } => get(x).map(ticks_text).unwrap_or_default(),
            Field::Ticks { get, .. } => ticks_text(get(x)),
            Field::Count { get, .. } => get(x).to_string(),
            Field::Metres { get, .. } => format!("{:.3}", get(x)),
            Field::Flag { get, .. } => (get(x) as u8).to_string(),
        }
    }

    /// The value as a number for statistics, with whether it is censored (`censoring`
    /// decides where an event that never happened enters), in a trial of `end` ticks.
    pub fn value(&self, x: &T, end: u64, censoring: Censoring) -> (f64, bool) {
        match self {
            Field::Event { get, .. } => match (get(x), censoring) {
                (Some(t), _) => (ticks_seconds(t), false),
                (None, Censoring::AtTrialEnd) => (ticks_seconds(end), true),
                (None, Censoring::Observed) => (f64::NAN, false),
            },
            Field::Ticks { get, .. } => (ticks_seconds(get(x)), false),
            Field::Count { get, .. } => (f64::from(get(x)), false),
            Field::Metres { get, .. } => (get(x), false),
            Field::Flag { get, .. } => (f64::from(u8::from(get(x))), false),
        }
    }

    /// The value for `fcmsim sim`'s table of robots (times in seconds, `-` for an event that
    /// never happened; metres with two decimals).
    pub fn console(&self, x: &T) -> String {
        match self {
            Field::Event { get, .. } => get(x).map(ticks_text).unwrap_or_else(|| "-".into()),
            Field::Metres { get, .. } => format!("{:.2}", get(x)),
            _ => self.text(x),
        }
    }

    /// The value for `fcmsim sim --format json` (times in seconds, `null` for an event that
    /// never happened).
    pub fn json(&self, x: &T) -> serde_json::Value {
        match self {
            Field::Event { get, .. } => get(x).map(ticks_seconds).into(),
            Field::Ticks { get, .. } => ticks_seconds(get(x)).into(),
            Field::Count { get, .. } => get(x).into(),
            Field::Metres { get, .. } => get(x).into(),
            Field::Flag { get, .. } => get(x).into(),
        }
    }
}

/// The columns that identify a row, or that the reader derives and checks rather than reads
/// (`rank`, `found`), or that bound every other (`trial_time`, the trial's end): written and
/// read by hand in `results` and `csvio`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    Condition,
    Trial,
    Seed,
    Robot,
    /// The robot's rank by search time in its trial ([`TrialResult::ranked`]).
    Rank,
    /// Whether the robot found the target: whether `search_time` is set.
    Found,
    /// Ticks the trial ran: the end events are censored at, within the condition's cap.
    TrialTime,
}

/// Where a column's value comes from.
pub enum Scope {
    Key(Key),
    /// One value per trial, repeated on each of its robots' rows.
    Trial(Field<TrialResult>),
    /// One value per robot.
    Robot(Field<RobotResult>),
}

/// One column of `trials.csv`.
pub struct Column {
    /// The header's name.
    pub name: &'static str,
    /// Human name with its unit, for tables and plots.
    pub label: &'static str,
    /// Unit symbol (`s`, `m`), empty for counts and flags.
    pub unit: &'static str,
    /// How the reader's messages name it (`room change count`).
    pub noun: &'static str,
    /// What a value means, for the data dictionary (`datapackage.json`).
    pub meaning: &'static str,
    pub scope: Scope,
    pub censoring: Censoring,
    /// The name experiments compare, correlate and plot it by, if they can.
    pub measure: Option<Measure>,
    /// Whether `fcmsim sim` prints it in its table of robots.
    pub console: bool,
}

const fn key(name: &'static str, noun: &'static str, k: Key, meaning: &'static str) -> Column {
    Column {
        name,
        label: noun,
        unit: "",
        noun,
        meaning,
        scope: Scope::Key(k),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    }
}

/// Every column of `trials.csv`, in file order.
pub static COLUMNS: &[Column] = &[
    key(
        "condition",
        "condition",
        Key::Condition,
        "the condition's name, as the experiment file writes it",
    ),
    key(
        "trial",
        "trial index",
        Key::Trial,
        "the trial's index within its condition, from 0",
    ),
    key(
        "seed",
        "seed",
        Key::Seed,
        "the trial's seed: `x` and 16 hexadecimal digits, text so that every reader keeps all 64 bits; `fcmsim sim --seed` takes it as written",
    ),
    key(
        "robot",
        "robot id",
        Key::Robot,
        "the robot's id within its swarm, from 0",
    ),
    key(
        "rank",
        "rank",
        Key::Rank,
        "the robot's rank by search time in its trial, from 1 (robots that never found the target last, ties by robot id)",
    ),
    Column {
        name: "search_time",
        label: "search time (s)",
        unit: "s",
        noun: "search time",
        meaning: "seconds from the trial's start until the robot's ground sensor first read the target; empty if it never did (then `found` is 0)",
        scope: Scope::Robot(Field::Event {
            get: |r| r.search_ticks,
            set: |r, v| r.search_ticks = v,
        }),
        censoring: Censoring::AtTrialEnd,
        measure: Some(Measure::SearchTime),
        console: true,
    },
    Column {
        name: "learning_time",
        label: "learning time (s)",
        unit: "s",
        noun: "learning time",
        meaning: "seconds from the trial's start until the robot first held knowledge of the target's room; empty if it never did",
        scope: Scope::Robot(Field::Event {
            get: |r| r.learning_ticks,
            set: |r, v| r.learning_ticks = v,
        }),
        censoring: Censoring::AtTrialEnd,
        measure: Some(Measure::LearningTime),
        console: true,
    },
    key(
        "found",
        "found flag",
        Key::Found,
        "1 if the robot found the target (then `search_time` is set), else 0",
    ),
    Column {
        name: "trial_censored",
        label: "trial censored",
        unit: "",
        noun: "censored flag",
        meaning: "1 if the trial reached its time cap before its stop rule held, else 0",
        scope: Scope::Trial(Field::Flag {
            get: |t| t.censored,
            set: |t, v| t.censored = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    },
    Column {
        measure: Some(Measure::TrialTime),
        label: "trial time (s)",
        unit: "s",
        ..key(
            "trial_time",
            "trial time",
            Key::TrialTime,
            "seconds the trial ran, at most the condition's cap; the time events that never happened are censored at",
        )
    },
    Column {
        name: "room_changes",
        label: "room changes",
        unit: "",
        noun: "room change count",
        meaning: "times the robot entered another room (ground truth; stepping onto a gateway's paint and back does not count)",
        scope: Scope::Robot(Field::Count {
            get: |r| r.room_changes,
            set: |r, v| r.room_changes = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: true,
    },
    Column {
        name: "distance",
        label: "distance (m)",
        unit: "m",
        noun: "distance",
        meaning: "metres the robot travelled",
        scope: Scope::Robot(Field::Metres {
            get: |r| r.distance,
            set: |r, v| r.distance = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: true,
    },
    Column {
        name: "max_room_changes_100s",
        label: "most room changes within 100 s",
        unit: "",
        noun: "room change count within 100 s",
        meaning: "the most room changes within any 100 s of the trial (many mean a robot shuttling across a gateway)",
        scope: Scope::Robot(Field::Count {
            get: |r| r.max_room_changes_100s,
            set: |r, v| r.max_room_changes_100s = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    },
    Column {
        name: "longest_on_gateway",
        label: "longest stretch on a gateway (s)",
        unit: "s",
        noun: "time on a gateway",
        meaning: "seconds of the robot's longest stretch on gateway paint",
        scope: Scope::Robot(Field::Ticks {
            get: |r| r.longest_gateway_ticks,
            set: |r, v| r.longest_gateway_ticks = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    },
];

static HEADER: LazyLock<String> =
    LazyLock::new(|| COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>().join(","));

/// The `trials.csv` header line (without newline): the columns' names.
pub fn header() -> &'static str {
    HEADER.as_str()
}

/// The header of `trials.csv` as fcmsim wrote it before behaviour times had a file of their
/// own (the committed runs of `experiments/results/`): the same columns and a last
/// `behaviour_time` packing `name=seconds` pairs separated by `;`, with seeds in decimal.
/// The reader still reads it ([`crate::experiment::csvio`]); `report` rewrites such a
/// folder in the current format.
pub const LEGACY_HEADER: &str = "condition,trial,seed,robot,rank,search_time,learning_time,found,trial_censored,trial_time,room_changes,distance,max_room_changes_100s,longest_on_gateway,behaviour_time";

/// A column's type in the data dictionary (a Frictionless Table Schema type and its format).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    Text,
    /// A whole number, not negative.
    Count,
    /// Seconds with one decimal, or metres with three.
    Number,
    /// `0` or `1`.
    Flag,
    /// A seed as [`crate::experiment::runner::seed_text`] writes it.
    Seed,
}

impl Type {
    /// The Table Schema field (without name and description) of this type.
    fn schema(self) -> serde_json::Value {
        use serde_json::json;
        match self {
            Type::Text => json!({"type": "string"}),
            Type::Count => json!({"type": "integer", "constraints": {"minimum": 0}}),
            Type::Number => json!({"type": "number"}),
            Type::Flag => {
                json!({"type": "boolean", "trueValues": ["1"], "falseValues": ["0"]})
            }
            Type::Seed => json!({
                "type": "string",
                "constraints": {"pattern": "x[0-9a-f]{16}"}
            }),
        }
    }
}

impl Column {
    /// The column's type in the data dictionary.
    pub fn kind(&self) -> Type {
        match &self.scope {
            Scope::Key(Key::Condition) => Type::Text,
            Scope::Key(Key::Seed) => Type::Seed,
            Scope::Key(Key::Found) => Type::Flag,
            Scope::Key(Key::TrialTime) => Type::Number,
            Scope::Key(Key::Trial | Key::Robot | Key::Rank) => Type::Count,
            Scope::Trial(f) => f.kind(),
            Scope::Robot(f) => f.kind(),
        }
    }
}

impl<T> Field<T> {
    /// The field's type in the data dictionary.
    pub fn kind(&self) -> Type {
        match self {
            Field::Event { .. } | Field::Ticks { .. } | Field::Metres { .. } => Type::Number,
            Field::Count { .. } => Type::Count,
            Field::Flag { .. } => Type::Flag,
        }
    }
}

/// A column of a file beside `trials.csv` (`behaviour_time.csv`, `meetings.csv`): its name,
/// type, unit and meaning. The file's header is these names, in order.
pub struct SideColumn {
    pub name: &'static str,
    pub kind: Type,
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn side(
    name: &'static str,
    kind: Type,
    unit: &'static str,
    meaning: &'static str,
) -> SideColumn {
    SideColumn {
        name,
        kind,
        unit,
        meaning,
    }
}

/// The file of behaviour times: one row per robot and behaviour that drove its wheels.
pub const BEHAVIOUR_FILE: &str = "behaviour_time.csv";

/// The columns of [`BEHAVIOUR_FILE`], in file order.
pub static BEHAVIOUR_COLUMNS: &[SideColumn] = &[
    side(
        "condition",
        Type::Text,
        "",
        "the condition's name, as in trials.csv",
    ),
    side(
        "trial",
        Type::Count,
        "",
        "the trial's index within its condition, as in trials.csv",
    ),
    side(
        "robot",
        Type::Count,
        "",
        "the robot's id within its swarm, as in trials.csv",
    ),
    side(
        "behaviour",
        Type::Text,
        "",
        "a behaviour of the robot's graph (`none`: ticks no behaviour drove the wheels); a behaviour that never drove them has no row (0 s)",
    ),
    side(
        "seconds",
        Type::Number,
        "s",
        "seconds the behaviour drove the robot's wheels in the trial; a robot's rows add up to its trial's time",
    ),
];

/// The file of NEAR/FAR meetings (experiments whose controllers have a landmark node).
pub const MEETINGS_FILE: &str = "meetings.csv";

/// The columns of [`MEETINGS_FILE`], in file order.
pub static MEETING_COLUMNS: &[SideColumn] = &[
    side(
        "condition",
        Type::Text,
        "",
        "the condition's name, as in trials.csv",
    ),
    side(
        "trial",
        Type::Count,
        "",
        "the trial's index within its condition, as in trials.csv",
    ),
    side(
        "time",
        Type::Number,
        "s",
        "seconds from the trial's start to the meeting's first tick",
    ),
    side(
        "kind",
        Type::Text,
        "",
        "`robot` (neither robot on the target: the dominance rule decides) or `target` (the NEAR robot is on the target)",
    ),
    side(
        "far_robot",
        Type::Count,
        "",
        "the id of the robot with the far description",
    ),
    side(
        "near_robot",
        Type::Count,
        "",
        "the id of the robot with the near description",
    ),
    side("hop", Type::Count, "", "the receiver's hop-count"),
    side(
        "far_distance",
        Type::Number,
        "m",
        "metres from the FAR robot's centre to the target's centre (ground truth)",
    ),
    side(
        "near_distance",
        Type::Number,
        "m",
        "metres from the NEAR robot's centre to the target's centre (ground truth)",
    ),
];

/// A side file's header line (without newline).
pub fn side_header(columns: &[SideColumn]) -> String {
    columns.iter().map(|c| c.name).collect::<Vec<_>>().join(",")
}

/// The data dictionary of a run folder (`datapackage.json`): a Frictionless Data Tabular Data
/// Package listing each of `files` (file names of the folder) with its columns' types, units
/// and meanings, all from the tables above, so it lists exactly the columns written.
pub fn datapackage(experiment: &str, files: &[&str]) -> serde_json::Value {
    use serde_json::json;
    let field = |name: &str, kind: Type, unit: &str, meaning: &str| {
        let mut f = kind.schema();
        f["name"] = json!(name);
        f["description"] = json!(meaning);
        if !unit.is_empty() {
            // NOTE: Table Schema has no unit property; `unit` is ours, as the spec allows.
            f["unit"] = json!(unit);
        }
        f
    };
    let table = |file: &str, title: &str, fields: Vec<serde_json::Value>, key: &[&str]| {
        json!({
            "name": file.trim_end_matches(".csv").replace('_', "-"),
            "path": file,
            "title": title,
            "profile": "tabular-data-resource",
            "format": "csv",
            "mediatype": "text/csv",
            "encoding": "utf-8",
            "schema": {
                "fields": fields,
                "missingValues": [""],
                "primaryKey": key,
            },
        })
    };
    let sides = |cols: &[SideColumn]| {
        cols.iter()
            .map(|c| field(c.name, c.kind, c.unit, c.meaning))
            .collect::<Vec<_>>()
    };
    let mut resources = Vec::new();
    for &file in files {
        resources.push(match file {
            "trials.csv" => table(
                file,
                "one row per robot per finished trial",
                COLUMNS
                    .iter()
                    .map(|c| field(c.name, c.kind(), c.unit, c.meaning))
                    .collect(),
                &["condition", "trial", "robot"],
            ),
            BEHAVIOUR_FILE => table(
                file,
                "seconds each behaviour drove each robot's wheels, one row per robot and behaviour",
                sides(BEHAVIOUR_COLUMNS),
                &["condition", "trial", "robot", "behaviour"],
            ),
            MEETINGS_FILE => table(
                file,
                "one row per NEAR/FAR meeting, in the order they happened",
                sides(MEETING_COLUMNS),
                &[],
            ),
            other => json!({"name": other.replace(['.', '_'], "-"), "path": other}),
        });
    }
    let name: String = experiment
        .to_lowercase()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-._".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect();
    json!({
        "profile": "tabular-data-package",
        "name": name,
        "title": experiment,
        "description": "A run of fcmsim: trials.csv holds one row per robot per finished trial; the other tables share its condition, trial and robot columns. Seeds are text (x and 16 hexadecimal digits).",
        "resources": resources,
    })
}

/// The per-robot columns `fcmsim sim` prints, in order.
pub fn console_columns() -> impl Iterator<Item = (&'static Column, &'static Field<RobotResult>)> {
    COLUMNS
        .iter()
        .filter(|c| c.console)
        .filter_map(|c| match &c.scope {
            Scope::Robot(f) => Some((c, f)),
            _ => None,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_the_one_runs_have_written() {
        // NOTE: runs start `trials.csv` with this line; changing it is a new format, and the
        // reader must keep reading the one before (as it reads LEGACY_HEADER's).
        assert_eq!(
            header(),
            "condition,trial,seed,robot,rank,search_time,learning_time,found,trial_censored,trial_time,room_changes,distance,max_room_changes_100s,longest_on_gateway"
        );
        assert_eq!(LEGACY_HEADER, format!("{},behaviour_time", header()));
    }

    #[test]
    fn every_measure_names_one_per_robot_column_with_a_number() {
        // An exhaustive list: a new `Measure` fails to compile here until it is added.
        let all = |m: Measure| match m {
            Measure::SearchTime | Measure::LearningTime | Measure::TrialTime => m,
        };
        for m in [
            Measure::SearchTime,
            Measure::LearningTime,
            Measure::TrialTime,
        ]
        .map(all)
        {
            let named: Vec<&str> = COLUMNS
                .iter()
                .filter(|c| c.measure == Some(m))
                .map(|c| c.name)
                .collect();
            assert_eq!(named.len(), 1, "{m:?} names {named:?}");
            assert!(
                matches!(
                    m.column().scope,
                    Scope::Robot(
                        Field::Event { .. }
                            | Field::Ticks { .. }
                            | Field::Count { .. }
                            | Field::Metres { .. }
                    ) | Scope::Key(Key::TrialTime)
                ),
                "{m:?}"
            );
        }
        assert_eq!(Measure::SearchTime.label(), "search time (s)");
        assert_eq!(Measure::LearningTime.name(), "learning_time");
    }

    #[test]
    fn events_are_censored_at_the_trial_end_and_nothing_else_is() {
        for c in COLUMNS {
            let event = matches!(
                c.scope,
                Scope::Robot(Field::Event { .. }) | Scope::Trial(Field::Event { .. })
            );
            assert_eq!(
                c.censoring == Censoring::AtTrialEnd,
                event,
                "`{}`: an event (and only an event) may never happen",
                c.name
            );
            assert!(
                c.unit.is_empty() || c.label.ends_with(&format!("({})", c.unit)),
                "`{}`",
                c.name
            );
        }
        let r = RobotResult {
            search_ticks: None,
            learning_ticks: Some(25),
            ..RobotResult::default()
        };
        assert_eq!(Measure::SearchTime.value(&r, 90, false), (9.0, true));
        assert_eq!(Measure::LearningTime.value(&r, 90, false), (2.5, false));
        assert_eq!(Measure::TrialTime.value(&r, 90, true), (9.0, true));
    }
}
