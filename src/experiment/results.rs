//! Trial results: one robot's outcome, a meeting, a trial (each robot one row of `trials.csv`).
//!
//! Writing and reading them back, validated, is [`crate::experiment::csvio`].
//!
//! NOTE: the CSV is the single source of truth of a run: `fcmsim report` rebuilds everything
//! from it, `--resume` reads it to skip finished trials, and `fcmsim merge` unions shards of it.
//! Times are written from whole ticks (`ticks / 10` printed exactly), so the text is a pure
//! function of the results and identical across machines.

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
}
