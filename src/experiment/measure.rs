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
/// experiment file): a per-robot column of [`COLUMNS`] whose row names it.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub enum Measure {
    SearchTime,
    LearningTime,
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

    /// A robot's value (with whether it is censored) in a trial that ran `end` ticks.
    pub fn value(self, robot: &RobotResult, end: u64) -> (f64, bool) {
        match &self.column().scope {
            Scope::Robot(f) => f.value(robot, end, self.column().censoring),
            // NOTE: the unit test pins every measure to a per-robot column with a number.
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
    /// Ticks per behaviour: `name=seconds` pairs separated by `;` (no number for statistics).
    Behaviours {
        get: fn(&T) -> &[(String, u64)],
        set: fn(&mut T, Vec<(String, u64)>),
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
            Field::Behaviours { get, .. } => {
                let parts: Vec<String> = get(x)
                    .iter()
                    .map(|(b, t)| format!("{b}={}", ticks_text(*t)))
                    .collect();
                parts.join(";")
            }
        }
    }

    /// The value as a number for statistics, with whether it is censored (`censoring`
    /// decides where an event that never happened enters), in a trial of `end` ticks; NaN
    /// for behaviour times, which have no one number.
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
            Field::Behaviours { .. } => (f64::NAN, false),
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
            Field::Behaviours { get, .. } => get(x)
                .iter()
                .map(|(b, t)| (b.clone(), ticks_seconds(*t).into()))
                .collect::<serde_json::Map<_, _>>()
                .into(),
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
    pub scope: Scope,
    pub censoring: Censoring,
    /// The name experiments compare, correlate and plot it by, if they can.
    pub measure: Option<Measure>,
    /// Whether `fcmsim sim` prints it in its table of robots.
    pub console: bool,
}

const fn key(name: &'static str, noun: &'static str, k: Key) -> Column {
    Column {
        name,
        label: noun,
        unit: "",
        noun,
        scope: Scope::Key(k),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    }
}

/// Every column of `trials.csv`, in file order.
pub static COLUMNS: &[Column] = &[
    key("condition", "condition", Key::Condition),
    key("trial", "trial index", Key::Trial),
    key("seed", "seed", Key::Seed),
    key("robot", "robot id", Key::Robot),
    key("rank", "rank", Key::Rank),
    Column {
        name: "search_time",
        label: "search time (s)",
        unit: "s",
        noun: "search time",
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
        scope: Scope::Robot(Field::Event {
            get: |r| r.learning_ticks,
            set: |r, v| r.learning_ticks = v,
        }),
        censoring: Censoring::AtTrialEnd,
        measure: Some(Measure::LearningTime),
        console: true,
    },
    key("found", "found flag", Key::Found),
    Column {
        name: "trial_censored",
        label: "trial censored",
        unit: "",
        noun: "censored flag",
        scope: Scope::Trial(Field::Flag {
            get: |t| t.censored,
            set: |t, v| t.censored = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    },
    key("trial_time", "trial time", Key::TrialTime),
    Column {
        name: "room_changes",
        label: "room changes",
        unit: "",
        noun: "room change count",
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
        scope: Scope::Robot(Field::Ticks {
            get: |r| r.longest_gateway_ticks,
            set: |r, v| r.longest_gateway_ticks = v,
        }),
        censoring: Censoring::Observed,
        measure: None,
        console: false,
    },
    Column {
        name: "behaviour_time",
        label: "behaviour time (s)",
        unit: "s",
        noun: "behaviour time",
        scope: Scope::Robot(Field::Behaviours {
            get: |r| &r.behaviour_ticks,
            set: |r, v| r.behaviour_ticks = v,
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
        // NOTE: committed `trials.csv` files start with this line; changing it is a new format.
        assert_eq!(
            header(),
            "condition,trial,seed,robot,rank,search_time,learning_time,found,trial_censored,trial_time,room_changes,distance,max_room_changes_100s,longest_on_gateway,behaviour_time"
        );
    }

    #[test]
    fn every_measure_names_one_per_robot_column_with_a_number() {
        // An exhaustive list: a new `Measure` fails to compile here until it is added.
        let all = |m: Measure| match m {
            Measure::SearchTime | Measure::LearningTime => m,
        };
        for m in [Measure::SearchTime, Measure::LearningTime].map(all) {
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
                    )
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
        assert_eq!(Measure::SearchTime.value(&r, 90), (9.0, true));
        assert_eq!(Measure::LearningTime.value(&r, 90), (2.5, false));
    }
}
