//! Small built-in swarm controllers for tests and benchmarks (real ones come from plans).

use rand::RngExt;

use crate::math::Real;
use crate::rng::Rng;
use crate::sim::frame::{ActuatorFrame, Controller, Payload, SensorFrame};
use crate::sim::params::EPUCK_MAX_WHEEL_SPEED;

/// The study's reactive layer: straight walk, obstacle avoidance (front sensors slow the
/// wheel on the other side) and collision avoidance (both sides blocked: left 0, right full).
#[derive(Clone, Debug)]
pub struct Braitenberg {
    /// Cruise speed of both wheels, m/s. Default 0.2.
    pub speed: Real,
    /// Edge weight from a front sensor to the opposite wheel, m/s per reading. Default -0.5.
    pub weight: Real,
    /// Summed reading of a side's two front sensors above which that side counts as
    /// blocked for collision avoidance. Default 0.5.
    pub corner: Real,
    /// Broadcast a 4-byte message (the tick) every tick, to exercise the radio. Default off.
    pub chatter: bool,
}

impl Default for Braitenberg {
    fn default() -> Braitenberg {
        Braitenberg {
            speed: EPUCK_MAX_WHEEL_SPEED,
            weight: -0.5,
            corner: 0.5,
            chatter: false,
        }
    }
}

impl Controller for Braitenberg {
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame) {
        let msg = Payload::from_slice(&(sensors.tick as u32).to_le_bytes());
        for r in 0..sensors.robots {
            let p = sensors.proximity(r);
            let left_side = p[0] + p[1];
            let right_side = p[6] + p[7];
            let (l, rr) = if left_side > self.corner && right_side > self.corner {
                (0.0, self.speed)
            } else {
                (
                    self.speed + self.weight * right_side,
                    self.speed + self.weight * left_side,
                )
            };
            out.left[r] = l;
            out.right[r] = rr;
            out.broadcast[r] = if self.chatter { msg } else { None };
            out.knows[r] = false;
            out.behaviour[r] = u16::MAX;
            out.estimate[r] = u16::MAX;
        }
    }
}

/// Every robot draws new wheel speeds, uniform in [-max, max], every `hold` ticks.
#[derive(Clone, Debug)]
pub struct RandomWheels {
    rng: Rng,
    hold: u32,
    max: Real,
    left: Vec<Real>,
    right: Vec<Real>,
}

impl RandomWheels {
    /// A controller for `robots` robots drawing from `rng` (robot order, left then right).
    pub fn new(robots: usize, hold: u32, max: Real, rng: Rng) -> RandomWheels {
        RandomWheels {
            rng,
            hold: hold.max(1),
            max,
            left: vec![0.0; robots],
            right: vec![0.0; robots],
        }
    }
}

impl Controller for RandomWheels {
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame) {
        if sensors.tick.is_multiple_of(self.hold as u64) {
            for r in 0..self.left.len() {
                self.left[r] = self.max * (2.0 * self.rng.random::<Real>() - 1.0);
                self.right[r] = self.max * (2.0 * self.rng.random::<Real>() - 1.0);
            }
        }
        out.left.copy_from_slice(&self.left);
        out.right.copy_from_slice(&self.right);
        out.broadcast.fill(None);
        out.knows.fill(false);
    }
}

/// Fixed commands per robot (tests): wheels, an optional broadcast, and `knows` from a tick.
#[derive(Clone, Debug, Default)]
pub struct Scripted {
    pub left: Vec<Real>,
    pub right: Vec<Real>,
    pub broadcast: Vec<Option<Payload>>,
    /// Robot `r` reports `knows` from tick `knows_from[r]` on (`None`: never).
    pub knows_from: Vec<Option<u64>>,
}

impl Scripted {
    /// All `robots` robots drive with (`left`, `right`), send nothing, know nothing.
    pub fn uniform(robots: usize, left: Real, right: Real) -> Scripted {
        Scripted {
            left: vec![left; robots],
            right: vec![right; robots],
            broadcast: vec![None; robots],
            knows_from: vec![None; robots],
        }
    }
}

impl Controller for Scripted {
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame) {
        out.left.copy_from_slice(&self.left);
        out.right.copy_from_slice(&self.right);
        out.broadcast.copy_from_slice(&self.broadcast);
        for (k, f) in out.knows.iter_mut().zip(&self.knows_from) {
            *k = f.is_some_and(|t| sensors.tick >= t);
        }
    }
}
