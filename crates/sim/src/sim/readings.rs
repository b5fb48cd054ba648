//! What sensors deliver beyond numbers: sightings, messages and their payloads, dead-reckoned
//! poses, robot ids (below the frame and the device files, which both name them).

use crate::math::Real;
use crate::sim::world_spec::BlobId;

/// Index of a robot in the swarm (0-based, stable for a trial).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RobotId(pub u32);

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
