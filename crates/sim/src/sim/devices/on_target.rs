//! `on_target`: 1 while a ground sensor is over the target disk (from `ground`'s pass).

use super::{Class, DeviceRow, Here, Index, Reading, Sense, Sensed, Unit, flags};
use crate::math::Real;
use crate::rng::Rng;

pub const ROW: DeviceRow = DeviceRow {
    name: "on_target",
    class: Class::Sensor,
    index: Index::None,
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "1 while any ground sensor is over the target disk",
};

pub struct OnTarget;

impl Sense for OnTarget {
    type Column = Vec<bool>;
    type Rows<'a> = &'a mut [bool];
    type Scratch = ();

    fn column(robots: usize) -> Vec<bool> {
        vec![false; robots]
    }

    #[inline(always)]
    fn rows(column: &mut Vec<bool>, robots: usize) -> &mut [bool] {
        &mut column[..robots]
    }

    #[inline(always)]
    fn sense(
        here: &Here,
        out: &mut Sensed,
        _noise: &mut Rng,
        _scratch: &mut (),
        rows: &mut &mut [bool],
    ) {
        rows[here.r] = out.on_target;
    }
}

impl Reading for OnTarget {
    #[inline(always)]
    fn read(column: &Vec<bool>, r: usize, _: u8, _: Real, _: Real) -> Real {
        column[r] as u8 as Real
    }

    #[inline(always)]
    fn read_swarm(column: &Vec<bool>, _: u8, _: Real, _: Real, out: &mut [Real]) {
        flags(column, out);
    }
}
