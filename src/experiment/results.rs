//! Trial results and their one-row-per-robot CSV form (`trials.csv`).
//!
//! NOTE: the CSV is the single source of truth of a run: `fcmsim report` rebuilds everything
//! from it, `--resume` reads it to skip finished trials, and `fcmsim merge` unions shards of it.
//! Times are written from whole ticks (`ticks / 10` printed exactly), so the text is a pure
//! function of the results and identical across machines.

use std::collections::BTreeMap;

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
    let mut lines = text.split_inclusive('\n');
    match lines.next() {
        Some(h) if h.trim_end() == HEADER => {}
        None => return Ok(BTreeMap::new()),
        Some(_) => return Err(CsvError::Header),
    }
    let mut trials: BTreeMap<(String, u32), TrialResult> = BTreeMap::new();
    for (i, raw) in lines.enumerate() {
        let line = i + 2;
        if !raw.ends_with('\n') {
            break; // an interrupted write
        }
        let row = raw.trim_end();
        if row.is_empty() {
            continue;
        }
        let f: Vec<&str> = row.split(',').collect();
        if f.len() != 12 {
            return Err(CsvError::Bad {
                line,
                message: format!("expected 12 fields, found {}", f.len()),
            });
        }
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
    let mut out = String::from(HEADER);
    out.push('\n');
    for t in all {
        out.push_str(&t.to_csv());
    }
    out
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
