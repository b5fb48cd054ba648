//! Trial results and their one-row-per-robot CSV form (`trials.csv`).
//!
//! Reading them back, validated, is [`crate::experiment::csvio`].
//!
//! NOTE: the CSV is the single source of truth of a run: `fcmsim report` rebuilds everything
//! from it, `--resume` reads it to skip finished trials, and `fcmsim merge` unions shards of it.
//! Times are written from whole ticks (`ticks / 10` printed exactly), so the text is a pure
//! function of the results and identical across machines.

use std::collections::BTreeMap;

use crate::experiment::csvio;
use crate::experiment::measure::{COLUMNS, Key, Scope};
pub use crate::knowledge::landmarks::MeetingKind;
use crate::math::TICKS_PER_SECOND;

/// One robot's outcome in one trial. Each field is a column of `trials.csv` through its row of
/// the measure table ([`crate::experiment::measure::COLUMNS`]).
#[derive(Debug, Clone, Default, PartialEq)]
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
    /// Most room changes within any 100 s of the trial (a robot shuttling across a gateway
    /// shows many; see `report::sanity`).
    pub max_room_changes_100s: u32,
    /// Longest stretch on gateway paint, ticks.
    pub longest_gateway_ticks: u64,
    /// Ticks each behaviour drove the wheels, in the graph's behaviour order, zeros left out;
    /// `none` for ticks without a behaviour.
    pub behaviour_ticks: Vec<(String, u64)>,
}

/// One NEAR/FAR meeting of a trial ([`crate::knowledge::landmarks::Meeting`]), with the
/// ground truth the controllers never see.
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingResult {
    /// The tick the two robots first met (the first of a run of consecutive ticks in conflict).
    pub tick: u64,
    pub far_robot: u32,
    pub near_robot: u32,
    /// The receiver's hop-count.
    pub hop: u8,
    /// `tie` (the dominance rule decides) or `equal` (same hop-count; see
    /// [`crate::knowledge::landmarks::MeetingKind`]).
    pub kind: MeetingKind,
    /// True distance from each robot's centre to the target's centre at the end of that tick, m.
    pub far_distance: f64,
    pub near_distance: f64,
}

/// One trial's outcome.
#[derive(Debug, Clone, Default, PartialEq)]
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
            for (i, c) in COLUMNS.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                let text = match &c.scope {
                    Scope::Key(Key::Condition) => csvio::field(&self.condition).into_owned(),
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
                csvio::field(&self.condition),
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
                    csvio::field(&self.condition),
                    self.trial,
                    r.robot,
                    csvio::field(b),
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
    let header =
        crate::experiment::measure::side_header(crate::experiment::measure::BEHAVIOUR_COLUMNS);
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
    canonical(
        crate::experiment::measure::header(),
        order,
        trials,
        TrialResult::to_csv,
    )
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
