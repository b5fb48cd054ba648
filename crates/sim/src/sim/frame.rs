//! The contract between the simulator and a controller: what robots sense, what they command.
//!
//! Every tick the simulator fills one [`SensorFrame`] for the whole swarm, calls
//! [`Controller::step`] once, and applies the [`ActuatorFrame`] it wrote. Both frames are
//! structure-of-arrays buffers owned by the simulation loop and reused every tick: nothing
//! here allocates after the first tick.

use crate::math::Real;
use crate::sim::world_spec::BlobId;

/// Index of a robot in the swarm (0-based, stable for a trial).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RobotId(pub u32);

pub use crate::sim::devices::SensorFrame;
pub use crate::sim::devices::ground::GROUND_COUNT;
pub use crate::sim::devices::proximity::PROXIMITY_COUNT;

/// Largest range-and-bearing payload, in bytes.
pub const MAX_PAYLOAD: usize = 16;

/// One blob seen by the omnidirectional camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sighting {
    pub blob: BlobId,
    /// Bearing in the robot frame, radians, counter-clockwise, 0 = straight ahead.
    pub bearing: Real,
    /// Distance from the robot centre to the cylinder centre, metres.
    pub distance: Real,
}

/// A range-and-bearing message payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Payload {
    pub len: u8,
    pub bytes: [u8; MAX_PAYLOAD],
}

impl Payload {
    /// The empty payload.
    pub const EMPTY: Payload = Payload {
        len: 0,
        bytes: [0; MAX_PAYLOAD],
    };
    /// The used bytes.
    #[inline]
    pub fn as_slice(&self) -> &[u8] {
        &self.bytes[..self.len as usize]
    }
    /// A payload from `data`; `None` when it exceeds [`MAX_PAYLOAD`].
    #[inline]
    pub fn from_slice(data: &[u8]) -> Option<Payload> {
        if data.len() > MAX_PAYLOAD {
            return None;
        }
        let mut bytes = [0; MAX_PAYLOAD];
        bytes[..data.len()].copy_from_slice(data);
        Some(Payload {
            len: data.len() as u8,
            bytes,
        })
    }
}

/// A message received this tick (sent by `sender` on the previous tick).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Received {
    pub sender: RobotId,
    /// Distance between robot centres, metres (with range noise if enabled).
    pub range: Real,
    /// Bearing of the sender in the receiver's frame, radians.
    pub bearing: Real,
    pub payload: Payload,
}

/// Dead-reckoned pose from wheel encoders (with the robot's systematic odometry error).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Odometry {
    pub x: Real,
    pub y: Real,
    pub heading: Real,
}

// NOTE: the accessors are `#[inline]`: the plan evaluator, in the crate above the simulator
// floor, reads them per robot and tick, and across crates only an `#[inline]` function is
// sure to be inlinable.
impl SensorFrame {
    /// Robot `r`'s proximity readings.
    #[inline]
    pub fn proximity(&self, r: usize) -> &[Real] {
        &self.proximity[r * PROXIMITY_COUNT..(r + 1) * PROXIMITY_COUNT]
    }
    /// Robot `r`'s ground readings.
    #[inline]
    pub fn ground(&self, r: usize) -> &[Real] {
        &self.ground[r * GROUND_COUNT..(r + 1) * GROUND_COUNT]
    }
    /// Blobs robot `r` sees this tick.
    #[inline]
    pub fn sightings(&self, r: usize) -> &[Sighting] {
        self.camera.of(r)
    }
    /// Messages robot `r` received this tick.
    #[inline]
    pub fn inbox(&self, r: usize) -> &[Received] {
        self.messages.of(r)
    }
}

/// What every robot commands this tick. The controller overwrites every entry each tick.
#[derive(Clone, Debug, Default)]
pub struct ActuatorFrame {
    /// Left wheel linear speed, m/s (the simulator clamps to the e-puck's maximum).
    pub left: Vec<Real>,
    /// Right wheel linear speed, m/s.
    pub right: Vec<Real>,
    /// Message to broadcast this tick (delivered next tick); `None` sends nothing.
    pub broadcast: Vec<Option<Payload>>,
    /// Whether the robot holds knowledge (learned, received or prior); the simulator records
    /// the first tick this turns true as the robot's learning time.
    pub knows: Vec<bool>,
    /// For traces: index of the behaviour driving the wheels (`u16::MAX` = none).
    pub behaviour: Vec<u16>,
    /// For traces: the controller's estimated room or state (`u16::MAX` = none).
    pub estimate: Vec<u16>,
}

impl ActuatorFrame {
    /// A frame for `robots` robots: wheels stopped, nothing sent, no knowledge.
    pub fn new(robots: usize) -> ActuatorFrame {
        ActuatorFrame {
            left: vec![0.0; robots],
            right: vec![0.0; robots],
            broadcast: vec![None; robots],
            knows: vec![false; robots],
            behaviour: vec![u16::MAX; robots],
            estimate: vec![u16::MAX; robots],
        }
    }
}

/// A swarm controller: one call per tick steps every robot.
///
/// Implementations keep all per-robot state inside themselves (one buffer for the swarm)
/// and draw randomness only from the generator they were built with, in robot order, so
/// that a trial is a pure function of its seed.
pub trait Controller {
    /// Reads `sensors` (for every robot) and writes every entry of `out`.
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame);
}
