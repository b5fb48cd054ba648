//! `odometry`: the dead-reckoned pose from the wheel encoders, in the robot's start frame
//! (integrated by the simulator's motion step; unread, it stays at the start pose).

use super::{Class, DeviceRow, Here, Index, Items, Sense, Sensed, Unit};
use crate::math::Real;
use crate::rng::Rng;
use crate::sim::readings::Odometry as Pose;

pub const ROW: DeviceRow = DeviceRow {
    name: "odometry",
    class: Class::Stream,
    index: Index::None,
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "dead-reckoned pose; value: 0",
};

pub struct Odometry;

impl Sense for Odometry {
    type Column = Vec<Pose>;
    type Rows<'a> = &'a mut [Pose];
    type Scratch = ();

    fn column(robots: usize) -> Vec<Pose> {
        vec![Pose::default(); robots]
    }

    #[inline(always)]
    fn rows(column: &mut Vec<Pose>, robots: usize) -> &mut [Pose] {
        &mut column[..robots]
    }

    #[inline(always)]
    fn sense(
        here: &Here,
        _out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut (),
        rows: &mut &mut [Pose],
    ) {
        if here.reads.odometry {
            rows[here.r] = here.odometry[here.r];
        }
    }
}

/// A concept bound to odometry reads 0: a pose is no item.
impl Items for Vec<Pose> {
    #[inline(always)]
    fn items(&self, _: usize) -> Real {
        0.0
    }
    #[inline(always)]
    fn items_swarm(&self, out: &mut [Real]) {
        out.fill(0.0)
    }
}
