//! Trial results and their one-row-per-robot CSV form (`trials.csv`).
//!
//! NOTE: the CSV is the single source of truth of a run: `fcmsim report` rebuilds everything
//! from it, `--resume` reads it to skip finished trials, and `fcmsim merge` unions shards of it.
//! Times are written from whole ticks (`ticks / 10` printed exactly), so the text is a pure
//! function of the results and identical across machines.

use std::collections::BTreeMap;

pub use crate::knowledge::landmarks::MeetingKind;
use crate::math::TICKS_PER_SECOND;

/// One robot's outcome in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotResult {
    pub robot: u32,
    /// Tick of the first ground reading on the target; `None` if never (censored).
    pub search_ticks: Option<u64>,
    /// Tick the robot first held knowledge; `None` if never.
    pub learning_ticks: Option<u64>,
    /// Times the robot entered another room (changes of its ground-truth room; a robot that
    /// steps onto gateway paint and back does not count).
    pub room_changes: u32,
    /// Metres travelled.
    pub distance: f64,
}

/// One NEAR/FAR meeting of a trial ([`crate::knowledge::landmarks::Meeting`]), with the
/// ground truth the controllers never see.
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingResult {
    /// The tick the two robots first met (the first of a run of consecutive ticks in conflict).
    pub tick: u64,
    pub far_robot: u32,
    pub near_robot: u32,
    /// The FAR robot's hop-count.
    pub hop: u8,
    /// `robot` (neither on the target: the dominance rule decides) or `target` (the NEAR robot
    /// is on the target; see [`crate::knowledge::landmarks::MeetingKind`]).
    pub kind: MeetingKind,
    /// True distance from each robot's centre to the target's centre at the end of that tick, m.
    pub far_distance: f64,
    pub near_distance: f64,
}

/// One trial's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    pub condition: String,
    pub trial: u32,
    pub seed: u64,
    /// Ticks the trial ran.
    pub ticks: u64,
    /// The trial hit its time cap before its stop rule held.
    pub censored: bool,
    pub robots: Vec<RobotResult>,
    /// NEAR/FAR meetings in the order they happened; `None` when the trial's controller has no
    /// landmark node (nothing to record), `Some(empty)` when it has one and nobody met.
    pub meetings: Option<Vec<MeetingResult>>,
}

/// The CSV header line (without newline).
pub const HEADER: &str = "condition,trial,seed,robot,rank,search_time,learning_time,found,trial_censored,trial_time,room_changes,distance";

/// Ticks as seconds, exactly (`123` -> `12.3`).
pub fn ticks_text(t: u64) -> String {
    let per = TICKS_PER_SECOND as u64;
    format!("{}.{}", t / per, t % per)
}

/// Ticks to seconds.
pub fn ticks_seconds(t: u64) -> f64 {
    t as f64 / TICKS_PER_SECOND as f64
}

impl TrialResult {
    /// Robots in rank order: by search time, robots that never found the target last, ties
    /// broken by robot index. Returns (rank starting at 1, robot).
    pub fn ranked(&self) -> Vec<(u32, &RobotResult)> {
        let mut order: Vec<&RobotResult> = self.robots.iter().collect();
        order.sort_by_key(|r| (r.search_ticks.unwrap_or(u64::MAX), r.robot));
        order
            .into_iter()
            .enumerate()
            .map(|(i, r)| (i as u32 + 1, r))
            .collect()
    }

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
            let opt = |t: Option<u64>| t.map(ticks_text).unwrap_or_default();
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{:.3}\n",
                self.condition,
                self.trial,
                self.seed,
                r.robot,
                rank_of.get(r.robot as usize).copied().unwrap_or(0),
                opt(r.search_ticks),
                opt(r.learning_ticks),
                r.search_ticks.is_some() as u8,
                self.censored as u8,
                ticks_text(self.ticks),
                r.room_changes,
                r.distance,
            ));
        }
        out
    }
}

/// The complete rows of a CSV text after its `header`, each as (line number, `fields` fields):
/// blank lines are skipped, and a final line without newline (an interrupted write) ends the
/// rows. An empty text has no rows; a text with another first line is [`CsvError::Header`].
fn rows<'a>(
    text: &'a str,
    header: &str,
    fields: usize,
) -> Result<impl Iterator<Item = Result<(usize, Vec<&'a str>), CsvError>>, CsvError> {
    let mut lines = text.split_inclusive('\n');
    if let Some(h) = lines.next()
        && h.trim_end() != header
    {
        return Err(CsvError::Header);
    }
    Ok(lines
        .enumerate()
        .take_while(|(_, raw)| raw.ends_with('\n'))
        .map(|(i, raw)| (i + 2, raw.trim_end()))
        .filter(|(_, row)| !row.is_empty())
        .map(move |(line, row)| {
            let f: Vec<&str> = row.split(',').collect();
            if f.len() == fields {
                Ok((line, f))
            } else {
                Err(CsvError::Bad {
                    line,
                    message: format!("expected {fields} fields, found {}", f.len()),
                })
            }
        }))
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
                self.condition,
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

/// Reads `meetings.csv` text: each trial's meetings, in file order. A final line without
/// newline (an interrupted write) is dropped; which trials count as finished is for
/// `trials.csv` to say.
pub fn parse_meetings_csv(
    text: &str,
) -> Result<BTreeMap<(String, u32), Vec<MeetingResult>>, CsvError> {
    let mut out: BTreeMap<(String, u32), Vec<MeetingResult>> = BTreeMap::new();
    for row in rows(text, MEETINGS_HEADER, 9)? {
        let (line, f) = row?;
        let bad = |s: &str, what: &str| CsvError::Bad {
            line,
            message: format!("`{s}` is not a valid {what}"),
        };
        let int = |s: &str, what: &str| s.parse::<u32>().map_err(|_| bad(s, what));
        let real = |s: &str| s.parse::<f64>().map_err(|_| bad(s, "distance"));
        let meeting = MeetingResult {
            tick: parse_ticks(f[2], line)?.ok_or_else(|| bad(f[2], "time"))?,
            kind: match f[3] {
                "robot" => MeetingKind::Robot,
                "target" => MeetingKind::Target,
                other => return Err(bad(other, "meeting kind (`robot` or `target`)")),
            },
            far_robot: int(f[4], "robot")?,
            near_robot: int(f[5], "robot")?,
            hop: f[6].parse().map_err(|_| bad(f[6], "hop-count"))?,
            far_distance: real(f[7])?,
            near_distance: real(f[8])?,
        };
        out.entry((f[0].to_string(), int(f[1], "trial")?))
            .or_default()
            .push(meeting);
    }
    Ok(out)
}

/// Attaches `meetings` (from [`parse_meetings_csv`]) to `trials`: every trial gets its own
/// list, empty when it had none. Meetings of trials not in `trials` are dropped.
pub fn attach_meetings(
    trials: &mut BTreeMap<(String, u32), TrialResult>,
    mut meetings: BTreeMap<(String, u32), Vec<MeetingResult>>,
) {
    for (key, t) in trials.iter_mut() {
        t.meetings = Some(meetings.remove(key).unwrap_or_default());
    }
}

/// The canonical `meetings.csv` text, in the order of [`canonical_csv`].
pub fn canonical_meetings_csv<'a>(
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
) -> String {
    canonical(MEETINGS_HEADER, order, trials, TrialResult::meetings_csv)
}

/// Why a `trials.csv` could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CsvError {
    #[error("line {line}: {message}")]
    Bad { line: usize, message: String },
    #[error("the file does not start with the trials.csv header")]
    Header,
}

fn parse_ticks(s: &str, line: usize) -> Result<Option<u64>, CsvError> {
    if s.is_empty() {
        return Ok(None);
    }
    let bad = || CsvError::Bad {
        line,
        message: format!("`{s}` is not a time in tenths of a second"),
    };
    let (whole, frac) = s.split_once('.').ok_or_else(bad)?;
    let whole: u64 = whole.parse().map_err(|_| bad())?;
    let frac: u64 = frac.parse().map_err(|_| bad())?;
    if frac >= TICKS_PER_SECOND as u64 {
        return Err(bad());
    }
    Ok(Some(whole * TICKS_PER_SECOND as u64 + frac))
}

/// Reads `trials.csv` text. Rows of a trial that is not complete (fewer rows than robots, as
/// after an interruption mid-write) and a final line without newline are dropped: `expected`
/// gives each condition's swarm size. Returns trials keyed by (condition, trial).
pub fn parse_csv(
    text: &str,
    expected: &BTreeMap<String, u32>,
) -> Result<BTreeMap<(String, u32), TrialResult>, CsvError> {
    let mut trials: BTreeMap<(String, u32), TrialResult> = BTreeMap::new();
    for row in rows(text, HEADER, 12)? {
        let (line, f) = row?;
        let num = |s: &str, what: &str| -> Result<u64, CsvError> {
            s.parse().map_err(|_| CsvError::Bad {
                line,
                message: format!("`{s}` is not a valid {what}"),
            })
        };
        let key = (f[0].to_string(), num(f[1], "trial")? as u32);
        let robot = RobotResult {
            robot: num(f[3], "robot")? as u32,
            search_ticks: parse_ticks(f[5], line)?,
            learning_ticks: parse_ticks(f[6], line)?,
            room_changes: num(f[10], "room change count")? as u32,
            distance: f[11].parse().map_err(|_| CsvError::Bad {
                line,
                message: format!("`{}` is not a distance", f[11]),
            })?,
        };
        let seed = num(f[2], "seed")?;
        let censored = num(f[8], "flag")? != 0;
        let ticks = parse_ticks(f[9], line)?.unwrap_or(0);
        let entry = trials.entry(key.clone()).or_insert_with(|| TrialResult {
            condition: key.0.clone(),
            trial: key.1,
            seed,
            ticks,
            censored,
            robots: Vec::new(),
            meetings: None,
        });
        if entry.robots.iter().any(|r| r.robot == robot.robot) {
            continue; // a trial written twice (a resumed shard): keep the first copy
        }
        entry.robots.push(robot);
    }
    trials.retain(|(c, _), t| {
        expected
            .get(c)
            .is_some_and(|&n| t.robots.len() == n as usize)
    });
    for t in trials.values_mut() {
        t.robots.sort_by_key(|r| r.robot);
    }
    Ok(trials)
}

/// The canonical file text: header, then trials in the experiment's condition order and trial
/// order. Equal for any job count, shard split or interruption history.
pub fn canonical_csv<'a>(
    order: &[String],
    trials: impl IntoIterator<Item = &'a TrialResult>,
) -> String {
    canonical(HEADER, order, trials, TrialResult::to_csv)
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

    fn trial() -> TrialResult {
        TrialResult {
            condition: "prior".into(),
            trial: 3,
            seed: 42,
            ticks: 1234,
            censored: false,
            robots: vec![
                RobotResult {
                    robot: 0,
                    search_ticks: Some(1234),
                    learning_ticks: None,
                    room_changes: 2,
                    distance: 12.5,
                },
                RobotResult {
                    robot: 1,
                    search_ticks: Some(77),
                    learning_ticks: Some(50),
                    room_changes: 0,
                    distance: 1.0,
                },
            ],
            meetings: None,
        }
    }

    #[test]
    fn csv_round_trip_and_ranks() {
        let t = trial();
        let text = format!("{HEADER}\n{}", t.to_csv());
        assert!(
            text.contains("prior,3,42,1,1,7.7,5.0,1,0,123.4,0,1.000\n"),
            "{text}"
        );
        let expected = BTreeMap::from([("prior".to_string(), 2)]);
        let back = parse_csv(&text, &expected).unwrap();
        assert_eq!(back[&("prior".to_string(), 3)], t);
    }

    #[test]
    fn meetings_round_trip_and_torn_rows_are_dropped() {
        let mut t = trial();
        t.meetings = Some(vec![
            MeetingResult {
                tick: 1234,
                kind: MeetingKind::Robot,
                far_robot: 1,
                near_robot: 0,
                hop: 3,
                far_distance: 2.5,
                near_distance: 0.75,
            },
            MeetingResult {
                tick: 1300,
                kind: MeetingKind::Target,
                far_robot: 0,
                near_robot: 1,
                hop: 2,
                far_distance: 1.0,
                near_distance: 4.0,
            },
        ]);
        let other = TrialResult {
            trial: 4,
            meetings: Some(Vec::new()),
            ..trial()
        };
        let text = canonical_meetings_csv(&["prior".into()], [&other, &t]);
        assert_eq!(
            text,
            format!(
                "{MEETINGS_HEADER}\nprior,3,123.4,robot,1,0,3,2.500,0.750\nprior,3,130.0,target,0,1,2,1.000,4.000\n"
            )
        );
        let mut trials = BTreeMap::from([
            (("prior".to_string(), 3), trial()),
            (("prior".to_string(), 4), other.clone()),
        ]);
        attach_meetings(&mut trials, parse_meetings_csv(&text).unwrap());
        assert_eq!(trials[&("prior".to_string(), 3)], t);
        assert_eq!(trials[&("prior".to_string(), 4)], other);
        // A torn last row is dropped, the whole rows before it kept.
        let torn = &text[..text.len() - 5];
        let back = parse_meetings_csv(torn).unwrap();
        assert_eq!(back[&("prior".to_string(), 3)].len(), 1);
        assert!(matches!(
            parse_meetings_csv("condition,trial\n"),
            Err(CsvError::Header)
        ));
        assert!(matches!(
            parse_meetings_csv(&format!(
                "{MEETINGS_HEADER}\nprior,3,x,robot,1,0,3,2.5,0.7\n"
            )),
            Err(CsvError::Bad { line: 2, .. })
        ));
    }

    #[test]
    fn incomplete_trial_is_dropped() {
        let t = trial();
        let rows = t.to_csv();
        let first_row = rows.lines().next().unwrap();
        let text = format!("{HEADER}\n{first_row}\n");
        let expected = BTreeMap::from([("prior".to_string(), 2)]);
        assert!(parse_csv(&text, &expected).unwrap().is_empty());
        // A torn last line is ignored too.
        let torn = format!("{HEADER}\n{}{}", rows, &rows[..10]);
        assert_eq!(parse_csv(&torn, &expected).unwrap().len(), 1);
    }
}
