//! Per-robot measures of a trial: search and learning time, gateway crossings, distance, rooms.

use crate::sim::spec::RoomId;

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
    /// Tick rate used for the second conversions, 1/s.
    pub ticks_per_second: u32,
}

impl RobotMetrics {
    /// Empty metrics.
    pub fn new(ticks_per_second: u32) -> RobotMetrics {
        RobotMetrics {
            search_tick: None,
            learn_tick: None,
            gateway_crossings: 0,
            distance: 0.0,
            rooms: Vec::with_capacity(8),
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
    /// The room the robot was in at `tick` (its last recorded room at or before `tick`).
    pub fn room_at_tick(&self, tick: u64) -> Option<RoomId> {
        let i = self.rooms.partition_point(|&(t, _)| u64::from(t) <= tick);
        i.checked_sub(1).map(|i| self.rooms[i].1)
    }
}
