//! Measures of how a controller moves the e-puck, as issue 28 compared fcmsim with ARGoS 3:
//! how it leaves a wall (exit angle, stand-off) and how often it changes rooms. Used by the
//! motion tests, `examples/walker.rs` and the ARGoS cross-check (`scripts/argos-crosscheck/`).

use crate::math::Real;
use crate::sim::engine::Sim;
use crate::sim::frame::Controller;
use crate::sim::params::SimParams;
use crate::sim::testing::Scene;

/// One approach to a straight wall: the heading the robot leaves with and how close it came.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallExit {
    /// Angle between the wall and the heading once the robot is `LEAVE` m clear of it again,
    /// degrees (positive: away from the wall).
    pub exit_deg: Real,
    /// Smallest gap between the body's surface and the wall during the approach, m.
    pub standoff: Real,
    /// Ticks from the start until the robot was clear again.
    pub ticks: u64,
}

/// How far from the wall (body surface) a robot counts as having left it, m.
pub const LEAVE: Real = 0.3;

/// A robot `start` m from the wall (body surface), heading toward it at `approach_deg`
/// degrees (0: along the wall, 90: head on), in an empty 8 x 3 m arena whose bottom edge is
/// the wall, driven by `c` (one robot) with `params`. `None` when it has not left the wall
/// within 120 s (stuck, or turned back along the wall).
pub fn wall_exit(
    params: SimParams,
    approach_deg: Real,
    start: Real,
    c: &mut impl Controller,
) -> Option<WallExit> {
    let r = params.robot_radius;
    let a = approach_deg.to_radians();
    let mut sim = Scene::new(8.0, 3.0).robot(0.5, start + r, -a).sim(params);
    let mut standoff = Real::INFINITY;
    let mut near = false;
    while sim.tick() < 1200 {
        sim.step(c);
        let gap = sim.positions()[0].y - r;
        standoff = standoff.min(gap);
        near |= gap < 0.1;
        if near && gap > LEAVE {
            let d = sim.directions()[0];
            return Some(WallExit {
                exit_deg: crate::math::atan2(d.y, d.x.abs()).to_degrees(),
                standoff,
                ticks: sim.tick(),
            });
        }
    }
    None
}

/// Room changes of every robot of `sim` over `ticks` more ticks driven by `c`, whatever the
/// robots find (no stop rule): the sum over robots.
pub fn room_changes(sim: &mut Sim, c: &mut impl Controller, ticks: u64) -> u64 {
    let before: u64 = changes(sim);
    let end = sim.tick() + ticks;
    while sim.tick() < end {
        sim.step(c);
    }
    changes(sim) - before
}

fn changes(sim: &Sim) -> u64 {
    sim.metrics()
        .iter()
        .map(|m| m.rooms.len().saturating_sub(1) as u64)
        .sum()
}
