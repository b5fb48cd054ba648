//! Per-robot measures of a trial: search and learning time, gateway crossings, distance, rooms,
//! and the sanity measures reports check for traps (time on gateway paint, behaviour time).

use crate::sim::world_spec::RoomId;

/// What the simulator measured for one robot. Times are in ticks; the `*_seconds` helpers
/// convert with the trial's tick rate.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotMetrics {
    /// First tick a ground sensor read the target disk.
    pub search_tick: Option<u64>,
    /// First tick the controller reported `knows` for this robot.
    pub learn_tick: Option<u64>,
    /// Times the robot entered gateway paint (a rising edge of `on_gateway`; a robot that
    /// starts on paint does not count that as a crossing).
    pub gateway_crossings: u32,
    /// Path length of the true (post-collision) motion, m.
    pub distance: f64,
    /// Room changes `(tick, room)`: the first entry is the starting room; ticks spent
    /// outside every room (inside a thick wall's doorway) are not recorded. Ticks are
    /// stored in 32 bits (8 bytes an entry; 13 years at 10 ticks per second), as the
    /// history is the only per-robot memory that grows with the trial.
    pub rooms: Vec<(u32, RoomId)>,
    /// Longest run of consecutive ticks with a ground sensor over gateway paint.
    pub longest_gateway_ticks: u32,
    /// The current run of consecutive ticks over gateway paint.
    pub gateway_run: u32,
    /// Ticks each behaviour drove the wheels: `behaviour_ticks[b]` for behaviour index `b`
    /// below [`BEHAVIOUR_SLOTS`]` - 1`; the last slot counts ticks with no behaviour or one of a
    /// higher index.
    pub behaviour_ticks: [u32; BEHAVIOUR_SLOTS],
    /// Tick rate used for the second conversions, 1/s.
    pub ticks_per_second: u32,
}

/// Behaviours counted one by one in [`RobotMetrics::behaviour_ticks`] (the last slot is for
/// "none or other"). Fixed, so counting allocates nothing; graphs have a handful of behaviours.
pub const BEHAVIOUR_SLOTS: usize = 16;

impl RobotMetrics {
    /// Empty metrics.
    pub fn new(ticks_per_second: u32) -> RobotMetrics {
        RobotMetrics {
            search_tick: None,
            learn_tick: None,
            gateway_crossings: 0,
            distance: 0.0,
            rooms: Vec::with_capacity(8),
            longest_gateway_ticks: 0,
            gateway_run: 0,
            behaviour_ticks: [0; BEHAVIOUR_SLOTS],
            ticks_per_second,
        }
    }
    /// Search time, s.
    pub fn search_seconds(&self) -> Option<f64> {
        self.search_tick
            .map(|t| t as f64 / self.ticks_per_second as f64)
    }
    /// Learning time, s.
    pub fn learn_seconds(&self) -> Option<f64> {
        self.learn_tick
            .map(|t| t as f64 / self.ticks_per_second as f64)
    }
    /// The most room changes within any window of `window` ticks (a trapped robot that
    /// shuttles across a gateway strip shows as many changes in a short window).
    pub fn max_room_changes_within(&self, window: u64) -> u32 {
        // Entry 0 is the starting room, not a change.
        let changes = self.rooms.get(1..).unwrap_or(&[]);
        let mut best = 0;
        let mut lo = 0;
        for hi in 0..changes.len() {
            while u64::from(changes[hi].0) - u64::from(changes[lo].0) >= window {
                lo += 1;
            }
            best = best.max(hi - lo + 1);
        }
        best as u32
    }
    /// Records which behaviour drove the wheels this tick (`u16::MAX`: none).
    #[inline]
    pub fn count_behaviour(&mut self, behaviour: u16) {
        let slot = usize::from(behaviour).min(BEHAVIOUR_SLOTS - 1);
        self.behaviour_ticks[slot] += 1;
    }
    /// The room the robot was in at `tick` (its last recorded room at or before `tick`).
    pub fn room_at_tick(&self, tick: u64) -> Option<RoomId> {
        let i = self.rooms.partition_point(|&(t, _)| u64::from(t) <= tick);
        i.checked_sub(1).map(|i| self.rooms[i].1)
    }
}
